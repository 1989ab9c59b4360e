"""segment: the object of every capture, as a point cloud and an image mask (affordlearn/geometry/segment_folder.py)."""

from __future__ import annotations

from affordlearn.geometry.segment_folder import segment_folder as run
from affordlearn.stages._common import hydra_stage

main = hydra_stage("segment", run)
