"""capture-ingest: discover, validate and index a folder of RGB-D captures (SPEC section 3);
``affordlearn ingest`` (stages/ingest.py) is :func:`ingest`."""

from __future__ import annotations

import csv
import json
import logging
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts
from affordlearn.capture.dataset import (
    CAMERA_COLUMNS,
    Intrinsics,
    Labels,
    dataset_fingerprint,
    discover_captures,
    read_capture_list,
    read_intrinsics,
    read_labels,
    validate_capture,
)
from affordlearn.capture.io import read_depth
from affordlearn.capture.presets import category_labels, discover_bop, part_labels, resolve_table
from affordlearn.errors import AffordlearnError
from affordlearn.files import write_index
from affordlearn.logs import progress
from affordlearn.stages._common import folder_or_latest_synth

log = logging.getLogger("affordlearn.ingest")


def dataset_root(cfg: DictConfig) -> tuple[Path, dict[str, artifacts.Artifact]]:
    """The capture folder: ``captures=...`` or, by default, the latest synth artifact's."""
    return folder_or_latest_synth(
        cfg, cfg.get("captures"), "captures", "capture folder", "captures=",
        "pass captures=<folder>, or run `affordlearn synth` first to make the default synthetic dataset")


def find_captures(root: Path, icfg: DictConfig):
    """Captures and per-capture problems by the configured layout (patterns, index file or BOP)."""
    layout = str(icfg.layout)
    if layout == "bop":
        names = OmegaConf.to_container(icfg.bop.object_names, resolve=True) if icfg.bop.object_names else {}
        return discover_bop(root, str(icfg.bop.split), names)
    if icfg.index_file:
        index_file = root / str(icfg.index_file)
        if not index_file.is_file():
            raise AffordlearnError(f"{index_file}: no such file (ingest.index_file={icfg.index_file})")
        return read_capture_list(root, index_file)
    return discover_captures(root, str(icfg.rgb_pattern), str(icfg.depth_pattern),
                             str(icfg.mask_pattern) if icfg.get("mask_pattern") else None)


def dataset_intrinsics(root: Path, icfg: DictConfig, captures) -> Intrinsics:
    """intrinsics.json with ``ingest.intrinsics`` over it; for BOP, the first image's camera."""
    given = OmegaConf.to_container(icfg.intrinsics, resolve=True) if icfg.get("intrinsics") else {}
    override = {k: v for k, v in given.items() if v is not None}  # null: intrinsics.json's value
    path = root / "intrinsics.json"
    if str(icfg.layout) == "bop" and not path.is_file() and captures:
        first = captures[0]
        height, width = read_depth(root / first.depth).shape
        fx, fy, cx, cy, scale = first.camera
        base = {"width": width, "height": height, "fx": fx, "fy": fy, "cx": cx, "cy": cy, "depth_scale": scale}
        return read_intrinsics(path, {**base, **override})
    return read_intrinsics(path, override)


def read_object_labels(root: Path, icfg: DictConfig, captures) -> tuple[Labels | None, Path]:
    """The labels by ``ingest.labels`` before validation (file, category); parts come later."""
    source = str(icfg.labels)
    labels_path = root / "labels.csv"
    if source == "category":
        if not icfg.get("category_table"):
            raise AffordlearnError("ingest.labels=category needs ingest.category_table=<csv or shipped name>")
        return category_labels(captures, str(icfg.category_table)), resolve_table(str(icfg.category_table))
    if source == "parts":
        if not icfg.get("mask_pattern"):
            raise AffordlearnError("ingest.labels=parts needs ingest.mask_pattern (the part label files)")
        return None, labels_path
    if icfg.require_labels or labels_path.exists():
        cols = list(icfg.affordance_columns) if icfg.affordance_columns is not None else None
        return read_labels(labels_path, cols), labels_path
    return None, labels_path


def ingest(cfg: DictConfig) -> artifacts.Artifact:
    root, inputs = dataset_root(cfg)
    icfg = cfg.ingest
    # Dataset-level checks happen before anything is written, so a bad folder leaves no trace.
    captures, problems = find_captures(root, icfg)
    if not captures and not problems:
        raise AffordlearnError(f"{root}: no captures found (patterns {icfg.rgb_pattern} / {icfg.depth_pattern})")
    intrinsics = dataset_intrinsics(root, icfg, captures)
    labels, labels_path = read_object_labels(root, icfg, captures)
    by_parts = str(icfg.labels) == "parts"

    names = [f for c in captures for f in (c.rgb, c.depth, c.mask) if f] + ["intrinsics.json", "labels.csv"]
    names += sorted({str(Path(c.rgb).parent.parent / j) for c in captures if c.camera
                     for j in ("scene_gt.json", "scene_camera.json")})
    config = {
        "captures": str(root) if not inputs else None,
        "ingest": icfg,
        "fingerprint": dataset_fingerprint(root, names),
    }

    def build(out: artifacts.Staging) -> None:
        nonlocal labels
        for item, reason in problems:
            out.skip(item, reason)
        valid = []
        for files in progress(captures, desc="ingest", unit="capture"):
            if labels is not None:
                if files.object in labels.bad_objects:
                    out.skip(files.capture, labels.bad_objects[files.object])
                    continue
                if files.object not in labels.rows:
                    out.skip(files.capture, f"{labels_path}: no label row for object '{files.object}'")
                    continue
            try:
                valid.append(validate_capture(root, files, intrinsics))
            except AffordlearnError as err:
                out.skip(files.capture, str(err))
        if by_parts:  # an object's labels: the parts present in any of its valid frames
            values: dict[str, set[int]] = {}
            for row in valid:
                values.setdefault(row["object"], set()).update(row["_label_values"])
            categories = {c.object: c.category or "" for c in captures}
            labels = part_labels(values, categories, list(icfg.parts), dict(icfg.part_affordance),
                                 str(icfg.extra_prefix))
        rows = []
        for row in valid:
            if labels is not None:
                if row["object"] in labels.bad_objects:
                    out.skip(row["capture"], labels.bad_objects[row["object"]])
                    continue
                row.update(labels.rows[row["object"]])
            rows.append({k: v for k, v in row.items() if not k.startswith("_")})
        if not rows:
            raise AffordlearnError(f"{root}: no valid captures ({len(out.skipped)} skipped)")
        affordances = labels.affordances if labels is not None else []
        extra = [c for c in ("mask", *CAMERA_COLUMNS) if any(c in r for r in rows)]
        write_index(out.dir, rows, affordances, root, extra)
        if labels is not None:
            meta_cols = [c for c in labels.meta_columns if c != "object"]
            with open(out.dir / "labels.csv", "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(["object", *meta_cols, *affordances])
                for obj in sorted(labels.rows):
                    writer.writerow([obj, *(labels.meta[obj].get(c, "") for c in meta_cols),
                                     *(labels.rows[obj][a] for a in affordances)])
        (out.dir / "intrinsics.json").write_text(json.dumps(intrinsics.as_dict(), indent=2))
        objects = sorted({r["object"] for r in rows})
        positives = {a: int(sum(r[a] for r in rows)) for a in affordances}
        out.count(captures=len(rows), objects=len(objects), affordances=len(affordances),
                  positives=positives, skipped=len(out.skipped),
                  masks_given=sum(1 for r in rows if r.get("mask")))
        out.note("labels", {"file": f"object rows of {labels_path}",
                            "category": f"category table {labels_path}",
                            "parts": "parts present in the object's frames, mapped by ingest.part_affordance"}[
                                str(icfg.labels)])
        log.info("indexed %d captures of %d objects from %s (%d skipped)",
                 len(rows), len(objects), root, len(out.skipped))

    return artifacts.produce(cfg, "ingest", config=config, inputs=inputs, build=build)

