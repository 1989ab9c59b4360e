"""extract: ingest -> segment -> features on one folder of captures, with one config.

Each sub-stage hashes only its own config section into its key, so the artifacts are the same
ones `affordlearn ingest`, `affordlearn segment` and `affordlearn features` would make (and
reuse), and each later stage is pinned to the artifact the previous one just produced.
"""

from __future__ import annotations

import copy
import logging
import time

from omegaconf import DictConfig, open_dict

from affordlearn import artifacts
from affordlearn.stages import features, ingest, segment
from affordlearn.stages._common import hydra_stage

log = logging.getLogger("affordlearn.extract")


def run(cfg: DictConfig) -> artifacts.Artifact:
    cfg = copy.deepcopy(cfg)
    for name, stage in (("ingest", ingest), ("segment", segment), ("features", features)):
        started = time.perf_counter()
        art = stage.run(cfg)
        log.info("extract: %s -> %s (%.1f s)", name, art.path, time.perf_counter() - started)
        with open_dict(cfg):
            cfg.inputs[name] = art.key  # the next stage reads exactly this artifact
    return art


main = hydra_stage("extract", run)
