"""What predict and transfer share: new captures featurised exactly as a train artifact's training
captures were (same segment and features config, the same codebooks and material model through
``features.reuse_models_from``), optionally moved to the training captures' moments (``align``),
and the mean vote of the artifact's split models on them.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation.protocol import lmca_vote_share
from affordlearn.evaluation.transfer import ALIGNMENTS, match_moments
from affordlearn.stages._common import CONF_DIR


def check_align(align: str, n_new: int | None = None) -> None:
    """``align`` is one of :data:`ALIGNMENTS`; ``moments`` needs at least two new captures to measure theirs."""
    if align not in ALIGNMENTS:
        raise AffordlearnError(f"align={align}: expected {' or '.join(ALIGNMENTS)}")
    if align == "moments" and n_new is not None and n_new < 2:
        raise AffordlearnError(f"align=moments: {n_new} new capture(s); their columns' mean and standard deviation "
                               "need at least 2 (align=none scores a single capture)")


def aligned(X_new: np.ndarray | None, X_reference: np.ndarray | None, align: str) -> np.ndarray | None:
    """The new captures' features as the models see them (``align``: none, or moments: :func:`match_moments`)."""
    if align == "none" or X_new is None or X_reference is None:
        return X_new
    return match_moments(X_new, X_reference)


def trained_features(cfg: DictConfig, train: artifacts.Artifact) -> artifacts.Artifact:
    """The features artifact the model was trained on; it must live under ``outputs_root``,
    where extract's ``features.reuse_models_from`` looks for it."""
    outputs_root = cfg.get("outputs_root", "outputs")
    features = artifacts.upstream(outputs_root, train, "features")
    return artifacts.load(outputs_root, "features", features.key)


def rig_overrides(cfg: DictConfig) -> dict:
    """The ``segment`` keys the command sets for the new captures' rig (null: the model's)."""
    keys = OmegaConf.to_container(cfg.segment, resolve=True) if "segment" in cfg else {}
    return {key: value for key, value in keys.items() if value is not None}


def extract_config(cfg: DictConfig, features: artifacts.Artifact) -> DictConfig:
    """The extract config that featurises new captures exactly as the training captures were."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    overrides = [f"outputs_root={cfg.get('outputs_root', 'outputs')}", f"n_jobs={int(cfg.n_jobs)}",
                 f"on_error={cfg.get('on_error', 'skip')}", "ingest.require_labels=false"]
    if GlobalHydra.instance().is_initialized():
        ext = compose(config_name="extract", overrides=overrides)
    else:
        with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
            ext = compose(config_name="extract", overrides=overrides)
    seg_key = features.manifest.get("inputs", {}).get("segment", {}).get("key")
    with open_dict(ext):
        ext.captures = str(Path(str(cfg.captures)).expanduser().resolve())
        if "ingest" in cfg:  # predict reads what ingest reads (ingest=<preset>, index_file, patterns)
            ext.ingest = copy.deepcopy(cfg.ingest)
            ext.ingest.require_labels = False
        ext.force = bool(cfg.get("force", False))
        if "seed" in features.config:
            ext.seed = int(features.config["seed"])
        if "features" in features.config:
            # the artifact's settings over today's defaults: a key added since it was made (such as
            # features.crop_shape) takes its default, which is what the older code did
            ext.features = OmegaConf.merge(ext.features, OmegaConf.create(features.config["features"]))
        if seg_key:
            seg = artifacts.load(cfg.get("outputs_root", "outputs"), "segment", seg_key)
            if "segment" in seg.config:  # over today's defaults, as features
                ext.segment = OmegaConf.merge(ext.segment, OmegaConf.create(seg.config["segment"]))
        ext.segment = OmegaConf.merge(ext.segment, rig_overrides(cfg))  # the new rig's own keys win
        ext.features.reuse_models_from = features.key
        ext.purpose = "predict"  # never the "latest" ingest/segment/features of a later stage
    return ext


def split_vote_shares(
    X_train: np.ndarray,
    X_new: np.ndarray,
    model: dict[str, np.ndarray],
    n_neighbors: int,
    balanced: bool = False,
    score: str = "vote",
) -> dict[int, np.ndarray]:
    """Split -> the kNN vote share of each new capture in that split's learnt space (trained splits only).

    ``balanced``: the votes weigh one over their class's training size
    (:func:`~affordlearn.evaluation.protocol.balanced_vote_share`); ``score="soft"``: the soft vote
    of every training capture instead (:func:`~affordlearn.evaluation.protocol.soft_vote_share`)."""
    shares = {}
    for s, st in enumerate(str(s) for s in model["status"]):
        L = model["L"][s]
        if st != "ok" or not np.all(np.isfinite(L)):
            continue
        train = model["train"][s]
        shares[s] = lmca_vote_share(X_train[train], model["y"][train], X_new, L,
                                    model["scaler_mean"][s], model["scaler_scale"][s], n_neighbors,
                                    balanced=balanced, score=score)
    return shares


def predict_affordances(
    X_train: np.ndarray,
    X_new: np.ndarray,
    model: dict[str, np.ndarray],
    n_neighbors: int,
    balanced: bool = False,
    score: str = "vote",
) -> tuple[np.ndarray, int]:
    """Mean kNN vote share over the trained splits of one affordance, and how many splits voted.

    ``balanced``: each split's votes weigh one over their class's size (see
    :func:`~affordlearn.evaluation.protocol.balanced_vote_share`); ``score="soft"``: the soft vote
    (:func:`split_vote_shares`)."""
    shares = list(split_vote_shares(X_train, X_new, model, n_neighbors, balanced=balanced, score=score).values())
    if not shares:
        return np.full(X_new.shape[0], np.nan), 0
    return np.mean(shares, axis=0), len(shares)
