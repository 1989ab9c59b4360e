"""features: the paper's named feature vector of every segmented capture (affordlearn/features/featurise.py)."""

from __future__ import annotations

from affordlearn.features.featurise import featurise as run
from affordlearn.stages._common import hydra_stage

main = hydra_stage("features", run)
