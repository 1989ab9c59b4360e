"""ingest: discover, validate and index a folder of RGB-D captures (affordlearn/capture/ingest.py)."""

from __future__ import annotations

from affordlearn.capture.ingest import ingest as run
from affordlearn.stages._common import hydra_stage

main = hydra_stage("ingest", run)
