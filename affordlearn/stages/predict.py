"""predict: the affordances of new captures, from a train artifact.

``affordlearn predict model=<train key or folder> captures=<folder>`` runs extract (ingest ->
segment -> features) on the new captures with the segment and features config the model was
trained with and ``features.reuse_models_from=<its features key>``, so the new captures get the
same codebooks and material model. Every trained split then votes: the new capture is
standardised with that split's scaler, projected by its L, and its k nearest training captures
vote. The vote share is the mean over splits; an affordance is predicted when it reaches
``threshold``.

Writes ``predictions.csv`` (capture, affordance, vote_share, predicted, n_models),
``affordances.csv`` (one row per capture: its predicted affordances and every vote share) and
``predictions.json`` (the same per capture).
"""

from __future__ import annotations

import copy
import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf, open_dict

from affordlearn import artifacts, files
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation.protocol import lmca_vote_share
from affordlearn.stages._common import CONF_DIR, hydra_stage

log = logging.getLogger("affordlearn.predict")

MODEL_ARRAYS = ("L", "scaler_mean", "scaler_scale", "train", "y", "status", "captures")


def resolve_model(cfg: DictConfig) -> artifacts.Artifact:
    """``model=``: a train artifact key, a train artifact folder, or (null) the latest one."""
    model = cfg.get("model")
    outputs_root = cfg.get("outputs_root", "outputs")
    if model is None:
        return artifacts.resolve_input(cfg, "train")
    folder = Path(str(model)).expanduser()
    if folder.is_dir():
        manifest = artifacts.read_manifest(folder)
        if manifest is None or manifest.get("stage") != "train":
            raise AffordlearnError(f"{folder}: not a complete train artifact (model=)")
        return artifacts.Artifact("train", folder.name, folder.resolve(), manifest)
    return artifacts.load(outputs_root, "train", str(model))


def trained_features(cfg: DictConfig, train: artifacts.Artifact) -> artifacts.Artifact:
    """The features artifact the model was trained on; it must live under ``outputs_root``,
    where extract's ``features.reuse_models_from`` looks for it."""
    outputs_root = cfg.get("outputs_root", "outputs")
    features = artifacts.upstream(outputs_root, train, "features")
    return artifacts.load(outputs_root, "features", features.key)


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
            ext.features = OmegaConf.create(features.config["features"])
        if seg_key:
            seg = artifacts.load(cfg.get("outputs_root", "outputs"), "segment", seg_key)
            if "segment" in seg.config:
                ext.segment = OmegaConf.create(seg.config["segment"])
        ext.features.reuse_models_from = features.key
        ext.purpose = "predict"  # never the "latest" ingest/segment/features of a later stage
    return ext


def split_vote_shares(
    X_train: np.ndarray,
    X_new: np.ndarray,
    model: dict[str, np.ndarray],
    n_neighbors: int,
) -> dict[int, np.ndarray]:
    """Split -> the kNN vote share of each new capture in that split's learnt space (trained splits only)."""
    shares = {}
    for s, st in enumerate(str(s) for s in model["status"]):
        L = model["L"][s]
        if st != "ok" or not np.all(np.isfinite(L)):
            continue
        train = model["train"][s]
        shares[s] = lmca_vote_share(X_train[train], model["y"][train], X_new, L,
                                    model["scaler_mean"][s], model["scaler_scale"][s], n_neighbors)
    return shares


def predict_affordances(
    X_train: np.ndarray,
    X_new: np.ndarray,
    model: dict[str, np.ndarray],
    n_neighbors: int,
) -> tuple[np.ndarray, int]:
    """Mean kNN vote share over the trained splits of one affordance, and how many splits voted."""
    shares = list(split_vote_shares(X_train, X_new, model, n_neighbors).values())
    if not shares:
        return np.full(X_new.shape[0], np.nan), 0
    return np.mean(shares, axis=0), len(shares)


def run(cfg: DictConfig) -> artifacts.Artifact:
    if not cfg.get("captures"):
        raise AffordlearnError("predict needs captures=<folder of new captures>")
    train = resolve_model(cfg)
    features = trained_features(cfg, train)
    X_train, train_captures, columns, _ = files.load_features(features)
    from affordlearn.stages import extract

    new = extract.run(extract_config(cfg, features))
    X_new, new_captures, new_columns = files.read_feature_matrix(new)
    if not np.array_equal(new_columns, columns):
        raise AffordlearnError(f"{new.path / 'features.npz'}: columns differ from the model's features {features.key}")
    n_neighbors = int(train.config.get("lmca", {}).get("n_neighbors", 3))
    threshold = float(cfg.get("threshold", 0.5))
    affordances = list(train.config.get("affordances", []))

    def build(out: artifacts.Staging) -> None:
        rows, shares = [], {}
        for affordance in affordances:
            model = files.read_model(train, affordance, MODEL_ARRAYS)
            if model is None:
                out.skip(affordance, "no model (not trainable in the train artifact)")
                continue
            if not np.array_equal(model["captures"].astype(str), train_captures):
                raise AffordlearnError(f"{files.model_path(train, affordance)}: captures differ from features artifact {features.key}")
            share, n_models = predict_affordances(X_train, X_new, model, n_neighbors)
            shares[affordance] = share
            rows += [{"capture": c, "affordance": affordance, "vote_share": float(v),
                      "predicted": int(v >= threshold), "n_models": n_models} for c, v in zip(new_captures, share)]
        pd.DataFrame(rows, columns=["capture", "affordance", "vote_share", "predicted", "n_models"]).to_csv(
            out.dir / "predictions.csv", index=False, float_format="%.6g")
        wide, per_capture = [], {}
        for i, capture in enumerate(new_captures):
            votes = {a: round(float(s[i]), 6) for a, s in shares.items()}
            predicted = [a for a, v in votes.items() if v >= threshold]
            per_capture[capture] = {"affordances": predicted, "vote_share": votes}
            wide.append({"capture": capture, "predicted": ";".join(predicted), **votes})
        pd.DataFrame(wide).to_csv(out.dir / "affordances.csv", index=False)
        (out.dir / "predictions.json").write_text(json.dumps(per_capture, indent=2))
        out.count(captures=int(new_captures.size), affordances=len(shares))
        out.note("method", f"mean over trained splits of the {n_neighbors}-NN vote share in each split's "
                 f"LMCA-R space; predicted when >= {threshold}")
        for capture, info in per_capture.items():
            log.info("predict: %s affords %s", capture, ", ".join(info["affordances"]) or "nothing")

    return artifacts.produce(cfg, "predict", config={"threshold": threshold},
                             inputs={"train": train, "features": new}, build=build)


main = hydra_stage("predict", run)
