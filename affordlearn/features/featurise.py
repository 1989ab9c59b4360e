"""extract-features: the paper's named feature vector of every segmented capture (SPEC section 4);
``affordlearn features`` (stages/features.py) is :func:`featurise`.

Reads the latest segment artifact (or ``inputs.segment=<key>``) and the ingest artifact it was
made from; writes ``features.npz``, ``groups.csv``, ``labels.csv``, ``cnn.npz`` (when the CNN
model exists), ``codes/<capture>.npz``, ``codebooks.npz``, ``material_model.npz`` and
``intrinsics.json`` (docs/ARCHITECTURE.md).

``features.reuse_models_from=<key>`` loads the codebooks and the material model of that
features artifact instead of fitting them, so new captures are featurised exactly like the
training data (:func:`load_feature_models`).
"""

from __future__ import annotations

import logging
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files
from affordlearn.capture.io import read_rgb
from affordlearn.errors import AffordlearnError
from affordlearn.features.cnn import load_embedder
from affordlearn.features.material import MATERIAL_GROUP_CLASSES, MaterialClassifier
from affordlearn.features.vector import (
    FeatureParams,
    assemble_vector,
    check_codebooks,
    column_names,
    describe_capture,
    fit_codebooks,
    group_table,
    point_group_names,
)
from affordlearn.parallel import parallel_map
from affordlearn.stages._common import folder_or_latest_synth

log = logging.getLogger("affordlearn.features")


@dataclass
class FeatureModels:
    """What featurising needs besides the capture: codebooks, material classifier, CNN."""

    codebooks: dict[str, np.ndarray]
    material: MaterialClassifier
    embedder: Any = None
    embedder_reason: str = ""


def fit_sample_rows(n_rows: int, fit_sample: int | None, seed: int) -> np.ndarray:
    """Ingest-index rows the codebooks are fitted on: all of them, or a seeded sample (sorted)."""
    if fit_sample is None or int(fit_sample) >= n_rows:
        return np.arange(n_rows)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 61]))
    return np.sort(rng.choice(n_rows, size=int(fit_sample), replace=False))


def fit_models(descs: list, folder: Path, params: FeatureParams, cfg: DictConfig, embedder, reason: str,
               out: artifacts.Staging) -> FeatureModels:
    """Codebooks on ``descs`` (the fit sample) and the material classifier on ``folder``."""
    seed = int(cfg.seed)
    books = fit_codebooks(descs, params, seed)
    settings = OmegaConf.to_container(cfg.features.material.classifier, resolve=True)
    material = MaterialClassifier(**settings).fit_folder(folder, seed, embedder=embedder)
    for item, why in material.skipped_:
        log.warning("material image skipped: %s: %s", item, why)
    out.note("codebooks", f"k-means (MiniBatchKMeans, seeded) fitted on the FPFH and HoG descriptors of "
             f"{len(descs)} captures (features.fit_sample), without labels")
    out.note("material", f"linear SVMs on the improved Fisher vector of dense SIFT"
             f"{' + CNN embedding' if material.used_cnn_ else ''}, trained on {folder}")
    return FeatureModels(books, material, embedder, reason)


def score_batches(models: FeatureModels, descs: list, batch_ids: list[int]) -> tuple[np.ndarray, np.ndarray | None]:
    """Material scores (and CNN embeddings) of every capture, computed batch by batch.

    A batch is the captures of ``features.batch`` consecutive ingest rows: the same captures
    are scored together however the data set is sharded, so the scores are the same bytes.
    """
    scores, embeddings = [], []
    start = 0
    while start < len(descs):
        stop = start
        while stop < len(descs) and batch_ids[stop] == batch_ids[start]:
            stop += 1
        crops = [d.crop for d in descs[start:stop]]
        emb = models.embedder.embed(crops) if models.embedder is not None else None
        scores.append(models.material.group_scores(crops, emb if models.material.used_cnn_ else None))
        if emb is not None:
            embeddings.append(emb)
        start = stop
    return np.concatenate(scores), (np.concatenate(embeddings) if embeddings else None)


def load_embedder_from_config(cfg: DictConfig):
    """The CNN embedder of ``features.cnn.model``, or (None, reason) when the file is absent."""
    model_path = cfg.features.cnn.model
    if not model_path:
        return None, "features.cnn.model is null"
    return load_embedder(str(model_path))


def load_feature_models(artifact: artifacts.Artifact, params: FeatureParams, embedder=None,
                        embedder_reason: str = "") -> FeatureModels:
    """Codebooks and material classifier of a features artifact (for ``reuse_models_from``/predict)."""
    books = files.load_codebooks(artifact.file("codebooks.npz"))
    try:
        check_codebooks(books, params)
    except ValueError as err:
        raise AffordlearnError(f"{artifact.path / 'codebooks.npz'}: {err}") from None
    material = MaterialClassifier.load_npz(artifact.file("material_model.npz"), embedder=embedder)
    if material.used_cnn_ and embedder is None:
        raise AffordlearnError(
            f"{artifact.path / 'material_model.npz'}: trained with the CNN embedding, but {embedder_reason}"
        )
    return FeatureModels(books, material, embedder, embedder_reason)


def material_folder(cfg: DictConfig) -> tuple[Path, dict[str, artifacts.Artifact]]:
    """``features.material.folder``, or the ``materials/`` of the latest synth artifact."""
    return folder_or_latest_synth(
        cfg, cfg.features.material.folder, "materials", "material image folder", "features.material.folder",
        "set features.material.folder=<folder with one subfolder per material>, or run `affordlearn synth` "
        "(it writes one)")


def describe_one(task: dict[str, Any]):
    """Pass 1 for one capture (runs in a worker): a CaptureDescription, or a reason string."""
    try:
        xyz, pixel, plane = files.read_points(task["points"])
        mask = cv2.imread(task["mask"], cv2.IMREAD_UNCHANGED)
        if mask is None:
            return f"{task['mask']}: cannot read mask"
        rgb = read_rgb(task["rgb"])
    except (OSError, KeyError, ValueError) as err:
        return f"{task['points']}: {err}"
    except AffordlearnError as err:
        return str(err)
    return describe_arrays(xyz, pixel, plane, rgb, mask, task["params"], task["seed"], task["points"])


def describe_arrays(xyz, pixel, plane, rgb, mask, params: FeatureParams, seed: int, where: str):
    """Pass 1 on a capture's arrays: a CaptureDescription, or a reason string naming ``where``."""
    try:
        return describe_capture(xyz, pixel, plane, rgb, mask, params, seed)
    except ValueError as err:
        return f"{where}: {err}"
    except (RuntimeError, cv2.error) as err:  # open3d / OpenCV on a degenerate cloud or image
        return f"{where}: feature extraction failed ({str(err).strip().splitlines()[-1]})"


def featurise(cfg: DictConfig) -> artifacts.Artifact:
    seg = artifacts.resolve_input(cfg, "segment")
    ingest = artifacts.upstream(cfg.outputs_root, seg, "ingest")
    rows, root = files.read_index(ingest)
    row_index = {r["capture"]: i for i, r in enumerate(rows)}
    batch = int(cfg.features.batch)
    sample = set(fit_sample_rows(len(rows), cfg.features.fit_sample, int(cfg.seed)).tolist())
    shard = seg.config.get("shard")
    affordances = files.read_affordances(ingest)
    segmented = files.read_segmented(seg)
    by_capture = {r["capture"]: r for r in rows}
    params = FeatureParams.from_config(cfg.features)
    seed = int(cfg.seed)

    inputs: dict[str, artifacts.Artifact] = {"segment": seg}
    reuse_key = cfg.features.get("reuse_models_from")
    fitted_key = cfg.inputs.feature_models
    reused = folder = None
    if reuse_key or fitted_key:  # fitted_key: a shard's models, fitted once on the sample before the shards ran
        stage, key = ("features", reuse_key) if reuse_key else ("feature_models", fitted_key)
        reused = inputs["models"] = artifacts.load(cfg.outputs_root, stage, str(key))
    else:
        folder, synth_inputs = material_folder(cfg)
        inputs.update(synth_inputs)
    # A synth artifact's folder is identified by its key (in inputs), not by where outputs live.
    config = {"features": cfg.features, "seed": seed,
              "material_folder": str(folder) if folder and "synth" not in inputs else None}

    def build(out: artifacts.Staging) -> None:
        embedder, reason = load_embedder_from_config(cfg)
        if embedder is None:
            log.warning("no CNN embedding (%s): material classifier on the Fisher vector alone, no cnn.npz", reason)
            out.note("cnn", f"absent: {reason}; material classifier on the Fisher vector alone; no cnn.npz")
        else:
            out.note("cnn", reason)

        tasks = [
            {"capture": c, "points": str(files.points_path(seg, c)), "mask": str(seg.path / "masks" / f"{c}.png"),
             "rgb": str(root / by_capture[c]["rgb"]), "params": params, "seed": seed}
            for c in segmented
        ]
        started = time.perf_counter()
        desc = "features" if not shard else f"features shard {shard['index']}/{shard['of']}"
        results = parallel_map(describe_one, tasks, n_jobs=int(cfg.n_jobs), desc=desc)
        describe_s = time.perf_counter() - started
        captures, descs = [], []
        for task, res in zip(tasks, results):
            if isinstance(res, str):
                out.skip(task["capture"], res)
            else:
                captures.append(task["capture"])
                descs.append(res)
        if not descs:
            raise AffordlearnError(f"{seg.path}: no capture could be featurised ({len(out.skipped)} skipped)")

        t = time.perf_counter()
        if reused is not None:
            models = load_feature_models(reused, params, embedder, reason)
            out.note("models", f"codebooks and material model reused from {reused.stage} artifact {reused.key}")
        else:
            in_sample = [d for c, d in zip(captures, descs) if row_index[c] in sample]
            if not in_sample:
                raise AffordlearnError(f"{seg.path}: no capture of the fit sample could be featurised "
                                       f"(features.fit_sample={cfg.features.get('fit_sample')})")
            models = fit_models(in_sample, folder, params, cfg, embedder, reason, out)
        models_s = time.perf_counter() - t

        t = time.perf_counter()
        # The paper's 6 material columns in its order whatever the folder holds (score_batches).
        scores, embeddings = score_batches(models, descs, [row_index[c] // batch for c in captures])
        material_s = time.perf_counter() - t
        groups = group_table(params, len(MATERIAL_GROUP_CLASSES))
        columns = column_names(groups)
        X = np.zeros((len(descs), len(columns)))
        (out.dir / "codes").mkdir()
        point_groups = point_group_names(params)
        for k, (name, desc) in enumerate(zip(captures, descs)):
            X[k], codes = assemble_vector(desc, models.codebooks, scores[k], groups, params)
            pixel, xyz = files.read_points(files.points_path(seg, name), ("pixel", "xyz"))
            files.write_codes(out.dir, name, pixel, xyz, {g: codes[g] for g in point_groups})
        if not np.isfinite(X).all():  # assemble_vector guarantees it; a broken guarantee must not pass silently
            raise AffordlearnError(f"{out.dir / 'features.npz'}: non-finite features")

        files.write_features(out.dir, X, captures, columns, groups)
        files.write_labels(out.dir, captures, [by_capture[name]["object"] for name in captures], affordances,
                           [[int(float(by_capture[name][a])) for a in affordances] for name in captures])
        if embeddings is not None:
            files.write_cnn(out.dir, embeddings, captures)
        files.save_codebooks(out.dir / "codebooks.npz", models.codebooks)
        models.material.save_npz(out.dir / "material_model.npz")
        shutil.copyfile(ingest.file("intrinsics.json"), out.dir / "intrinsics.json")

        per_group = {k: round(float(np.mean([d.seconds.get(k, 0.0) for d in descs])), 4) for k in descs[0].seconds}
        out.count(captures=len(captures), dims=len(columns), skipped=len(out.skipped),
                  seconds_per_capture_by_group=per_group,
                  seconds={"describe": round(describe_s, 2), "models": round(models_s, 2),
                           "material_and_cnn": round(material_s, 2)})
        out.note("material_classes", list(MATERIAL_GROUP_CLASSES))
        missing = [c for c in MATERIAL_GROUP_CLASSES if c not in models.material.classes_]
        unused = [c for c in models.material.classes_ if c not in MATERIAL_GROUP_CLASSES]
        if missing or unused:
            out.note("material_columns", f"no images of {missing or 'none'} (constant 0 columns); "
                     f"classes outside the paper's group, not used as columns: {unused or 'none'}")
        log.info("features: %d captures x %d columns (%d skipped)", len(captures), len(columns), len(out.skipped))

    return artifacts.produce(cfg, "features", config=config, inputs=inputs, build=build)

