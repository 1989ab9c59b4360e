"""extract: ingest -> segment -> features on one folder of captures (affordlearn/pipeline.py).

Each sub-stage hashes only its own config section into its key, so the artifacts are the same
ones `affordlearn ingest`, `affordlearn segment` and `affordlearn features` would make (and
reuse); ``shards=N`` / ``shard=i`` shard it (pipeline.py's docstring).
"""

from __future__ import annotations

from affordlearn.pipeline import extract as run
from affordlearn.stages._common import hydra_stage

main = hydra_stage("extract", run)
