"""predict: the affordances of new captures, from a train artifact.

``affordlearn predict model=<train key or folder> captures=<folder>`` runs extract (ingest ->
segment -> features) on the new captures with the segment and features config the model was
trained with and ``features.reuse_models_from=<its features key>``, so the new captures get the
same codebooks and material model. Every trained split then votes: the new capture is
standardised with that split's scaler, projected by its L, and its k nearest training captures
vote. The vote share is the mean over splits; an affordance is predicted when it reaches
``threshold``. ``lmca_score=soft`` replaces each split's k-NN vote by its soft vote (every
training capture votes with exp(-d^2), class-balanced), as transfer scores LMCA-R. ``align=moments``
first moves each column of the new captures' features to the training captures' mean and standard
deviation (label-free, as transfer's ``align``; it assumes the new folder's mix of objects is like
the training one).

Writes ``predictions.csv`` (capture, affordance, vote_share, predicted, n_models),
``affordances.csv`` (one row per capture: its predicted affordances and every vote share) and
``predictions.json`` (the same per capture).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from affordlearn import artifacts, files
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation.protocol import LMCA_SCORES
from affordlearn.stages._common import hydra_stage
from affordlearn.stages._new_captures import (
    aligned, check_align, extract_config, predict_affordances, rig_overrides, trained_features,
)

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


def run(cfg: DictConfig) -> artifacts.Artifact:
    if not cfg.get("captures"):
        raise AffordlearnError("predict needs captures=<folder of new captures>")
    align = str(cfg.get("align", "none"))
    check_align(align)  # before extract: a wrong value costs nothing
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
    score = str(cfg.get("lmca_score", "vote"))
    if score not in LMCA_SCORES:
        raise AffordlearnError(f"lmca_score={score}: expected {' or '.join(LMCA_SCORES)}")
    check_align(align, int(new_captures.size))
    X_new = aligned(X_new, X_train, align)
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
            share, n_models = predict_affordances(X_train, X_new, model, n_neighbors, score=score)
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
        vote = (f"{n_neighbors}-NN vote share" if score == "vote"
                else "soft vote share (every training capture votes with exp(-d^2), class-balanced)")
        out.note("method", f"mean over trained splits of the {vote} in each split's LMCA-R space; "
                 f"predicted when >= {threshold}")
        if rig_overrides(cfg):
            out.note("segment_overrides", rig_overrides(cfg))
        if align != "none":
            out.note("align", f"{align}: every column of the new captures' features moved to the training captures' "
                     "mean and standard deviation (no labels used) before any model saw them")
        for capture, info in per_capture.items():
            log.info("predict: %s affords %s", capture, ", ".join(info["affordances"]) or "nothing")

    return artifacts.produce(cfg, "predict", config={"threshold": threshold, "lmca_score": score,
                                                     **({"align": align} if align != "none" else {})},
                             inputs={"train": train, "features": new}, build=build)


main = hydra_stage("predict", run)
