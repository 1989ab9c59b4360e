"""predict: the affordances of new captures, from a train artifact, by any registered method.

``affordlearn predict model=<train key or folder> method=<id> captures=<folder>`` runs extract
(ingest -> segment -> features) on the new captures with the segment and features config the model
was trained with and ``features.reuse_models_from=<its features key>``, so the new captures get the
same codebooks and material model. Every split model of ``method`` (evaluation/methods.py: LMCA-R
from the train artifact, the baselines from the evaluate artifact made from it, LMCA-R shared fitted
here on the groups the training captures share with this batch) scores each capture; the score is
the mean over the splits, and an affordance is predicted when it reaches the method's threshold.
``transfer`` is this, scored against labels (stages/_new_captures.py, the same code).

Writes ``predictions.csv`` (capture, affordance, method, score, predicted, n_models),
``affordances.csv`` (one row per capture: its predicted affordances and every score),
``predictions.json`` (the same per capture, and the method), ``per_object.csv`` (captures sharing
an object id: the mean of its views' scores), ``pictures/<capture>.png`` (the colour image, the
object outlined, its scores) and ``contact_sheet.png``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files
from affordlearn.analysis.per_object import per_object_scores
from affordlearn.analysis.prediction_figures import batch_contact_sheet, capture_picture
from affordlearn.capture.io import read_rgb, write_png
from affordlearn.errors import AffordlearnError
from affordlearn.evaluation import methods as mt
from affordlearn.stages._common import hydra_stage
from affordlearn.pipeline import rig_overrides
from affordlearn.stages._new_captures import (
    MODEL_ARRAYS,
    baselines_source,
    domain_shift,
    load_batch,
    mean_score,
    split_scores,
)

log = logging.getLogger("affordlearn.predict")


def resolve_model(cfg: DictConfig) -> artifacts.Artifact:
    """``model=``: a train artifact key, a train artifact folder, or (null) the latest one."""
    model = cfg.get("model")
    if model is None:
        return artifacts.resolve_input(cfg, "train", synthetic=True, option="model")
    folder = Path(str(model)).expanduser()
    if folder.is_dir():
        manifest = artifacts.read_manifest(folder)
        if manifest is None or manifest.get("stage") != "train":
            raise AffordlearnError(f"{folder}: not a complete train artifact (model=)")
        return artifacts.Artifact("train", folder.name, folder.resolve(), manifest)
    return artifacts.resolve_input(cfg, "train", option="model")


def write_pictures(out: artifacts.Staging, outputs_root, new: artifacts.Artifact, captures: np.ndarray,
                   scores: dict[str, np.ndarray], threshold: float) -> None:
    """``pictures/<capture>.png`` and ``contact_sheet.png``: what a person looks at."""
    try:
        segment = artifacts.upstream(outputs_root, new, "segment")
        ingest = artifacts.upstream(outputs_root, new, "ingest")
    except AffordlearnError as err:  # features not made by extract (a test's): nothing to draw on
        out.note("pictures", f"not drawn: {err}")
        return
    rows, root = files.read_index(ingest)
    rgb_of = {r["capture"]: root / r["rgb"] for r in rows}
    (out.dir / "pictures").mkdir()
    pictures, titles = [], []
    for i, capture in enumerate(captures):
        picture = capture_picture(read_rgb(rgb_of[capture]), files.read_mask(segment, capture),
                                  {a: float(s[i]) for a, s in scores.items()}, threshold)
        write_png(out.dir / "pictures" / f"{capture}.png", picture)
        pictures.append(picture)
        titles.append(str(capture))
    write_png(out.dir / "contact_sheet.png", batch_contact_sheet(pictures, titles))


def run(cfg: DictConfig) -> artifacts.Artifact:
    if not cfg.get("captures"):
        raise AffordlearnError("predict needs captures=<folder of new captures>")
    method = str(cfg.method)  # one of the registry's ids (config_check.RULES)
    train = resolve_model(cfg)
    batch, new = load_batch(cfg, train)
    evaluate = baselines_source(cfg, train) if method in mt.BASELINES else None
    threshold = mt.METHODS[method].threshold
    config = {"method": method, "evaluate": OmegaConf.to_container(cfg.evaluate, resolve=True),
              "seed": int(cfg.seed), **({"lmca_shared": OmegaConf.to_container(cfg.lmca_shared, resolve=True)}
                                         if method == "lmca_shared" else {})}

    def build(out: artifacts.Staging) -> None:
        affordances = list(train.config.get("affordances", []))
        models = files.read_models(train, affordances, MODEL_ARRAYS, batch.labels["capture"].astype(str).to_numpy())
        for affordance in affordances:
            if affordance not in models:
                out.skip(affordance, "no model (not trainable in the train artifact)")
        if method == "lmca_shared" and batch.X_new.shape[0] < 2:
            raise AffordlearnError(f"{new.path / 'features.npz'}: method=lmca_shared chooses its feature groups "
                                   f"against the batch and needs at least 2 captures, got {batch.X_new.shape[0]}")
        shift = domain_shift(cfg, batch) if method == "lmca_shared" else None
        by_split = split_scores(cfg, out, method, batch, train, evaluate, models, shift)
        if not by_split:
            raise AffordlearnError(f"{train.path}: method={method} could not score (see the manifest's notes)")
        n = batch.X_new.shape[0]
        scores = {a: mean_score(by_split[a], n) for a in models if a in by_split}
        rows = [{"capture": c, "affordance": a, "method": method, "score": float(v), "predicted": int(v >= threshold),
                 "n_models": len(by_split[a])} for a, s in scores.items() for c, v in zip(batch.new_captures, s)]
        long = pd.DataFrame(rows, columns=["capture", "affordance", "method", "score", "predicted", "n_models"])
        long.to_csv(out.dir / "predictions.csv", index=False, float_format="%.6g")
        wide, per_capture = [], {}
        for i, capture in enumerate(batch.new_captures):
            values = {a: round(float(s[i]), 6) for a, s in scores.items()}
            predicted = [a for a, v in values.items() if v >= threshold]
            per_capture[capture] = {"affordances": predicted, "score": values}
            wide.append({"capture": capture, "predicted": ";".join(predicted), **values})
        pd.DataFrame(wide).to_csv(out.dir / "affordances.csv", index=False)
        (out.dir / "predictions.json").write_text(json.dumps(
            {"method": method, "name": mt.METHODS[method].name, "threshold": threshold, "captures": per_capture},
            indent=2))
        object_of = dict(zip(batch.new_captures, batch.new_objects))
        per_object_scores(long.assign(object=long["capture"].map(object_of)), {method: threshold}).to_csv(
            out.dir / "per_object.csv", index=False, float_format="%.6g")
        write_pictures(out, cfg.outputs_root, new, batch.new_captures, scores, threshold)
        out.count(captures=int(n), affordances=len(scores))
        out.note("method", f"{mt.METHODS[method].name} ({method}): mean over its split models of each capture's "
                 f"score; predicted when >= {threshold:g}")
        if rig_overrides(cfg):
            out.note("segment_overrides", rig_overrides(cfg))
        for capture, info in per_capture.items():
            log.info("predict: %s affords %s", capture, ", ".join(info["affordances"]) or "nothing")

    inputs = {"train": train, "features": new, **({"evaluate": evaluate} if evaluate is not None else {})}
    return artifacts.produce(cfg, "predict", config=config, inputs=inputs, build=build)


main = hydra_stage("predict", run)
