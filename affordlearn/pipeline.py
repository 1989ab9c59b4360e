"""The extract pipeline: ingest -> segment -> features on one folder of captures, with one config.

``affordlearn extract`` (stages/extract.py) is :func:`extract`; predict and transfer call it on new
captures. It runs ingest (capture/ingest.py), segment (geometry/segment_folder.py) and features
(features/featurise.py).

Each sub-stage hashes only its own config section into its key, so the artifacts are the same
ones `affordlearn ingest`, `affordlearn segment` and `affordlearn features` would make (and
reuse), and each later stage is pinned to the artifact the previous one just produced.

Sharded (``shards=N``): the index is cut into N contiguous shards at multiples of
``features.batch``. The codebooks and the material model are fitted once, on the seeded fit
sample (``features.fit_sample``), into a ``feature_models`` artifact; then every shard is
segmented and featurised with those models into its own segment and features artifacts; the
merge concatenates them into one segment and one features artifact whose files are the bytes
an unsharded extract writes.

* ``shard=i shards=N`` runs shard i only (one job of a sweep: ``-m shard='range(N)'``, e.g. one
  SLURM array task per shard);
* ``shards=N`` (shard unset) runs every shard that is not complete yet, then the merge. A
  complete shard is never redone, so a rerun after an interrupted sweep resumes.

Ingest and the models are built under a file lock (``<outputs_root>/.locks/extract.lock``):
the shards of a sweep that start together build them once and the others reuse them.
"""

from __future__ import annotations

import copy
import csv
import fcntl
import logging
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict

from affordlearn import artifacts, files
from affordlearn.capture.io import read_rgb, write_png
from affordlearn.errors import AffordlearnError
from affordlearn.capture.ingest import ingest
from affordlearn.features import featurise
from affordlearn.features.vector import FeatureParams
from affordlearn.parallel import parallel_map
from affordlearn.sheets import tile_grid
from affordlearn.geometry import segment_folder
from affordlearn.stages._common import compose_config, shard_of

log = logging.getLogger("affordlearn.extract")


@contextmanager
def outputs_lock(outputs_root: str | Path, name: str = "extract"):
    """An exclusive lock shared by every process writing under ``outputs_root`` (flock)."""
    folder = Path(outputs_root) / ".locks"
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f"{name}.lock", "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _pinned(cfg: DictConfig, **keys: str) -> DictConfig:
    cfg = copy.deepcopy(cfg)
    with open_dict(cfg):
        for name, key in keys.items():
            cfg.inputs[name] = key
    return cfg


def extract(cfg: DictConfig) -> artifacts.Artifact:
    """The features artifact of ``cfg.captures`` (sharded with ``shards``/``shard``, above)."""
    cfg = copy.deepcopy(cfg)
    shards = int(cfg.shards)  # config_check.RULES: an integer >= 1
    if shards == 1 and cfg.get("shard") is None:
        art = None
        for name, run in (("ingest", ingest), ("segment", segment_folder.segment_folder), ("features", featurise.featurise)):
            started = time.perf_counter()
            art = run(cfg)
            log.info("extract: %s -> %s (%.1f s)", name, art.path, time.perf_counter() - started)
            with open_dict(cfg):
                cfg.inputs[name] = art.key  # the next stage reads exactly this artifact
        return art

    outputs_root = cfg.outputs_root
    with outputs_lock(outputs_root):
        ing = ingest(cfg)
        # the shard's rows (enough batches for every shard) are checked before the models are fitted
        first = OmegaConf.merge(cfg, {"shard": 0}) if cfg.get("shard") is None else cfg
        shard_of(first, len(files.read_index(ing)[0]))
        models = fit_feature_models(_pinned(cfg, ingest=ing.key), ing)
    cfg = _pinned(cfg, ingest=ing.key, feature_models=models.key)
    if cfg.get("shard") is not None:
        return run_shard(cfg, int(cfg.shard))[1]
    parts = [run_shard(cfg, i) for i in range(shards)]
    return merge_shards(cfg, ing, models, parts)


def trained_features(cfg: DictConfig, train: artifacts.Artifact) -> artifacts.Artifact:
    """The features artifact the model was trained on; it must live under ``outputs_root``,
    where extract's ``features.reuse_models_from`` looks for it."""
    outputs_root = cfg.outputs_root
    features = artifacts.upstream(outputs_root, train, "features")
    return artifacts.load(outputs_root, "features", features.key)


def rig_overrides(cfg: DictConfig) -> dict:
    """The ``segment`` keys the command sets for the new captures' rig (null: the model's)."""
    keys = OmegaConf.to_container(cfg.segment, resolve=True) if "segment" in cfg else {}
    return {key: value for key, value in keys.items() if value is not None}


def extract_config(cfg: DictConfig, features: artifacts.Artifact) -> DictConfig:
    """The extract config that featurises new captures (predict's and transfer's ``captures``) exactly as
    the captures of ``features`` were: the same segment and features config, and the same codebooks and
    material model through ``features.reuse_models_from``."""
    ext = compose_config("extract", [f"outputs_root={cfg.outputs_root}", f"n_jobs={int(cfg.n_jobs)}",
                                     f"on_error={cfg.on_error}", "ingest.require_labels=false"])
    seg_key = features.manifest.get("inputs", {}).get("segment", {}).get("key")
    with open_dict(ext):
        ext.captures = str(Path(str(cfg.captures)).expanduser().resolve())
        if "ingest" in cfg:  # predict reads what ingest reads (ingest=<preset>, index_file, patterns)
            ext.ingest = copy.deepcopy(cfg.ingest)
            ext.ingest.require_labels = False
        ext.force = bool(cfg.force)
        if "seed" in features.config:
            ext.seed = int(features.config["seed"])
        if "features" in features.config:
            # the artifact's settings over today's defaults: a key added since it was made
            # takes its default, which is what the older code did
            ext.features = OmegaConf.merge(ext.features, OmegaConf.create(features.config["features"]))
        if seg_key:
            seg = artifacts.load(cfg.outputs_root, "segment", seg_key)
            if "segment" in seg.config:  # over today's defaults, as features
                ext.segment = OmegaConf.merge(ext.segment, OmegaConf.create(seg.config["segment"]))
        ext.segment = OmegaConf.merge(ext.segment, rig_overrides(cfg))  # the new rig's own keys win
        ext.features.reuse_models_from = features.key
        ext.purpose = "predict"  # never the "latest" ingest/segment/features of a later stage
    return ext


def run_shard(cfg: DictConfig, index: int) -> tuple[artifacts.Artifact, artifacts.Artifact]:
    """Segment and featurise shard ``index`` (reused when complete): its two artifacts."""
    cfg = copy.deepcopy(cfg)
    with open_dict(cfg):
        cfg.shard = index
    started = time.perf_counter()
    seg = segment_folder.segment_folder(cfg)
    feats = featurise.featurise(_pinned(cfg, segment=seg.key))
    shard = seg.config["shard"]
    log.info("extract shard %d/%d (index rows %d-%d): %d captures -> %s (%.1f s)", index, shard["of"],
             shard["rows"][0], shard["rows"][1] - 1, int(feats.manifest.get("counts", {}).get("captures", 0)),
             feats.path, time.perf_counter() - started)
    return seg, feats


# ---- the models, fitted once on the sample -------------------------------------------------------


def _sample_description(task: dict):
    """Segment one capture of the fit sample and describe it, in memory (runs in a worker)."""
    res = segment_folder.segment_capture(task["segment"])
    if "reason" in res:
        return res["reason"]
    try:
        rgb = read_rgb(task["segment"]["rgb"])
    except AffordlearnError as err:
        return str(err)
    return featurise.describe_arrays(res["xyz"], res["pixel"], res["plane"], rgb, res["mask"], task["params"],
                                    task["seed"], task["segment"]["depth"])


def fit_feature_models(cfg: DictConfig, ing: artifacts.Artifact) -> artifacts.Artifact:
    """The ``feature_models`` artifact: codebooks and material model of the fit sample.

    The sample's captures are segmented and described exactly as segment and features do, so
    the models are the ones an unsharded features stage fits (``codebooks.npz``,
    ``material_model.npz``; ``sample.csv`` lists the captures they were fitted on).
    """
    rows, root = files.read_index(ing)
    seed = int(cfg.seed)
    sample = featurise.fit_sample_rows(len(rows), cfg.features.fit_sample, seed)
    folder, synth_inputs = featurise.material_folder(cfg)
    params = FeatureParams.from_config(cfg.features)
    tasks, _ = segment_folder.capture_tasks(cfg, segment_folder.ingest_intrinsics(ing), [rows[i] for i in sample], root)
    config = {"segment": cfg.segment, "features": cfg.features, "seed": seed,
              "material_folder": str(folder) if "synth" not in synth_inputs else None}

    def build(out: artifacts.Staging) -> None:
        embedder, reason = featurise.load_embedder_from_config(cfg)
        work = [{"segment": t, "params": params, "seed": seed} for t in tasks]
        results = parallel_map(_sample_description, work, n_jobs=int(cfg.n_jobs), desc="fit sample")
        descs, used = [], []
        for task, res in zip(tasks, results):
            if isinstance(res, str):
                out.skip(task["capture"], res)
            else:
                descs.append(res)
                used.append(task["capture"])
        if not descs:
            raise AffordlearnError(f"{ing.path}: no capture of the fit sample could be featurised")
        models = featurise.fit_models(descs, folder, params, cfg, embedder, reason, out)
        files.save_codebooks(out.dir / "codebooks.npz", models.codebooks)
        models.material.save_npz(out.dir / "material_model.npz")
        (out.dir / "sample.csv").write_text("capture\n" + "".join(f"{c}\n" for c in used))
        out.count(sample=len(used), index_rows=len(rows), skipped=len(out.skipped))

    return artifacts.produce(cfg, "feature_models", config=config, inputs={"ingest": ing, **synth_inputs},
                             build=build)


# ---- the merge -----------------------------------------------------------------------------------


def _copy_tree(src: Path, dst: Path) -> None:
    dst.mkdir(exist_ok=True)
    for p in sorted(src.iterdir()):
        shutil.copyfile(p, dst / p.name)


def _csv_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def _write_csv(path: Path, header: list[str], rows: list[list[str]]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)


def _thumbnails(sheet: np.ndarray, n: int, columns: int) -> list[np.ndarray]:
    """The ``n`` thumbnails a contact sheet of ``columns`` columns was tiled from."""
    if n == 0:
        return []
    h = sheet.shape[0] // -(-n // columns)
    w = sheet.shape[1] // min(columns, n)
    return [sheet[(k // columns) * h:(k // columns + 1) * h, (k % columns) * w:(k % columns + 1) * w] for k in range(n)]


def _carry_skips(out: artifacts.Staging, parts: list[artifacts.Artifact]) -> None:
    for art in parts:
        for item in art.manifest.get("skipped", {}).get("items", []):
            out.skip(item["item"], item["reason"])


def merge_shards(cfg: DictConfig, ing: artifacts.Artifact, models: artifacts.Artifact,
                 parts: list[tuple[artifacts.Artifact, artifacts.Artifact]]) -> artifacts.Artifact:
    """One segment and one features artifact from the shards' (files identical to an unsharded run)."""
    merged = {"shards": len(parts), "batch": int(cfg.features.batch)}
    segs = [s for s, _ in parts]
    feats = [f for _, f in parts]
    columns = int(cfg.segment.contact_sheet.columns)

    def build_segment(out: artifacts.Staging) -> None:
        _carry_skips(out, segs)
        header, table, thumbs, sources = None, [], [], {}
        for art in segs:
            for sub in ("points", "clouds", "masks"):
                _copy_tree(art.path / sub, out.dir / sub)
            header, rows = _csv_rows(art.file("segments.csv"))
            table += rows
            thumbs += _thumbnails(read_rgb(art.file("contact_sheet.png")), int(art.manifest["counts"].get("thumbnails", 0)),
                                  columns)
            sources.update(art.manifest.get("notes", {}).get("mask_source", {}))
        _write_csv(out.dir / "segments.csv", header, table)
        write_png(out.dir / "contact_sheet.png", tile_grid(thumbs, columns))
        records = [dict(zip(header, r)) for r in table]
        kinds = list(sources.values())
        out.note("mask_source", sources)
        out.note("merged", f"{len(parts)} shards: {', '.join(a.key for a in segs)}")
        out.count(captures=len(table), skipped=len(out.skipped), thumbnails=len(thumbs),
                  mask_sources={k: kinds.count(k) for k in sorted(set(kinds))},
                  median_points=int(np.median([int(r["n_points"]) for r in records])),
                  median_longest_side_m=round(float(np.median([float(r["box_long"]) for r in records])), 4))

    seg_inputs = {"ingest": ing, **{f"shard{i}": a for i, a in enumerate(segs)}}
    seg = artifacts.produce(cfg, "segment", config={"segment": cfg.segment, "seed": cfg.seed, "merged": merged},
                            inputs=seg_inputs, build=build_segment)

    def build_features(out: artifacts.Staging) -> None:
        _carry_skips(out, feats)
        X, names, cnn = [], [], []
        labels_header, labels = None, []
        cols = None
        for art in feats:
            X_part, captures, columns = files.read_feature_matrix(art)
            if cols is not None and not np.array_equal(cols, columns):
                raise AffordlearnError(f"{art.path / 'features.npz'}: columns differ from shard 0's")
            cols = columns
            X.append(X_part)
            names += captures.tolist()
            E = files.load_cnn(art, captures)
            if E is not None:
                cnn.append(E)
            labels_header, rows = _csv_rows(art.file("labels.csv"))
            labels += rows
            _copy_tree(art.path / "codes", out.dir / "codes")
            for name in ("groups.csv", "codebooks.npz", "material_model.npz", "intrinsics.json"):
                if art is feats[0]:
                    shutil.copyfile(art.file(name), out.dir / name)
                elif art.file(name).read_bytes() != (out.dir / name).read_bytes():
                    raise AffordlearnError(f"{art.path / name}: differs from shard 0's (shards must share the models)")
        files.write_feature_matrix(out.dir, np.concatenate(X), names, cols)
        _write_csv(out.dir / "labels.csv", labels_header, labels)
        if cnn:
            files.write_cnn(out.dir, np.concatenate(cnn), names)
        for key in ("cnn", "codebooks", "material", "material_classes", "models"):
            if key in feats[0].manifest.get("notes", {}):
                out.note(key, feats[0].manifest["notes"][key])
        out.note("merged", f"{len(parts)} shards: {', '.join(a.key for a in feats)}; models from "
                 f"feature_models artifact {models.key}")
        out.count(captures=len(names), dims=int(len(cols)), skipped=len(out.skipped))

    feat_inputs = {"segment": seg, "models": models, **{f"shard{i}": a for i, a in enumerate(feats)}}
    config = {"features": cfg.features, "seed": cfg.seed, "merged": merged}
    art = artifacts.produce(cfg, "features", config=config, inputs=feat_inputs, build=build_features)
    log.info("extract: merged %d shards -> %s (%d captures)", len(parts), art.path,
             int(art.manifest.get("counts", {}).get("captures", 0)))
    return art

