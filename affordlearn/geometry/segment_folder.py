"""segment-plane's work: the object of every capture, as a point cloud and an image mask (SPEC section 4).

Reads the latest ingest artifact (or ``inputs.ingest=<key>``); writes per capture
``points/<capture>.npz`` (``xyz``, ``pixel``, ``plane``, ``filled``), ``clouds/<capture>.ply`` and
``masks/<capture>.png``, plus ``segments.csv`` and ``contact_sheet.png`` (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts, files
from affordlearn.capture.dataset import CAMERA_COLUMNS
from affordlearn.capture.io import read_dataset_mask, read_depth, read_rgb, write_png
from affordlearn.errors import AffordlearnError
from affordlearn.geometry.backproject import check_intrinsics
from affordlearn.geometry.segment import SegmentationError, segment_given_mask, segment_on_support
from affordlearn.geometry.shape import table_aligned_box
from affordlearn.parallel import parallel_map
from affordlearn.sheets import tile_grid
from affordlearn.stages._common import shard_of

log = logging.getLogger("affordlearn.segment")

#: segment_object keyword arguments taken from the `segment` config group.
_SEGMENT_KEYS = (
    "depth_min_m", "depth_max_m", "table_surface", "min_height_m", "max_height_m", "grow_height_m", "voxel_m",
    "min_cluster_points", "fill_dropout", "min_hole_px", "hole_ring_px", "hole_min_table_fraction",
    "hole_min_radius_px", "shadow_baseline_m",
    "colour_contrast", "colour_sigma", "table_erode_px", "registration_px", "min_relative_area",
    "mask_close_px", "outlier_voxel_m", "outlier_min_neighbours", "outlier_gap_m", "outlier_min_cluster_share",
)


def segment_kwargs(scfg: DictConfig | dict, seed: int) -> dict[str, Any]:
    """Keyword arguments of :func:`segment_object` from the ``segment`` config group."""
    plain = OmegaConf.to_container(scfg, resolve=True) if isinstance(scfg, DictConfig) else dict(scfg)
    kwargs = {key: plain[key] for key in _SEGMENT_KEYS}
    plane = plain["plane"]
    kwargs.update(
        plane_distance_m=plane["distance_m"], plane_iterations=plane["iterations"],
        plane_max_points=plane["max_points"], min_facing_cos=plane["min_facing_cos"],
        plane_max_down=plane["max_down"], seed=seed,
    )
    kwargs["rest"] = dict(plain["rest"])
    support = plain.get("support") or {"levels": 0}
    kwargs.update(support_levels=int(support["levels"]))
    if kwargs["support_levels"] > 0:
        kwargs.update(support_min_area_m2=support["min_area_m2"], support_max_tilt_deg=support["max_tilt_deg"],
                      support_min_fraction=support["min_fraction"])
    return kwargs


def capture_intrinsics(row: dict[str, str], intrinsics: dict) -> dict:
    """The dataset's intrinsics with the capture's own camera (index.csv fx..depth_scale) over them."""
    own = {c: float(row[c]) for c in CAMERA_COLUMNS if row.get(c) not in (None, "")}
    return {**intrinsics, **own} if own else intrinsics


def write_ply(path: Path, xyz: np.ndarray, rgb: np.ndarray) -> None:
    """Binary little-endian PLY with float32 x, y, z and uint8 red, green, blue."""
    vertex = np.zeros(len(xyz), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                                       ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    vertex["x"], vertex["y"], vertex["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    vertex["red"], vertex["green"], vertex["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(xyz)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(vertex.tobytes())


def colours_at(rgb: np.ndarray, pixel: np.ndarray, depth_shape: tuple[int, int]) -> np.ndarray:
    """Colour of every point's pixel (the colour image may have another size than the depth)."""
    sy = rgb.shape[0] / depth_shape[0]
    sx = rgb.shape[1] / depth_shape[1]
    r = np.clip((pixel[:, 0] * sy).astype(np.int64), 0, rgb.shape[0] - 1)
    c = np.clip((pixel[:, 1] * sx).astype(np.int64), 0, rgb.shape[1] - 1)
    return rgb[r, c]


def mask_thumbnail(rgb: np.ndarray, mask: np.ndarray | None, label: str, width: int) -> np.ndarray:
    """The colour image with the mask tinted red and outlined, labelled, ``width`` pixels wide."""
    height = int(round(rgb.shape[0] * width / rgb.shape[1]))
    thumb = cv2.resize(rgb, (width, height), interpolation=cv2.INTER_AREA)
    if mask is not None:
        small = cv2.resize(mask, (width, height), interpolation=cv2.INTER_NEAREST) > 0
        thumb[small] = (0.45 * thumb[small] + 0.55 * np.array([255, 0, 0])).astype(np.uint8)
        contours, _ = cv2.findContours(small.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(thumb, contours, -1, (255, 255, 0), 1)
    else:
        thumb = (0.4 * thumb).astype(np.uint8)
    cv2.rectangle(thumb, (0, 0), (width, 14), (0, 0, 0), -1)
    cv2.putText(thumb, label, (2, 11), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1, cv2.LINE_AA)
    return thumb


def segment_capture(task: dict[str, Any]) -> dict[str, Any]:
    """Read one capture and segment it (runs in a worker; returns arrays or a reason)."""
    out: dict[str, Any] = {"capture": task["capture"], "object": task["object"]}
    try:
        depth = read_depth(task["depth"])
        rgb = read_rgb(task["rgb"])
        given = read_dataset_mask(task["mask"]) if task.get("mask") else None
    except AffordlearnError as err:
        out["reason"] = str(err)
        return out
    try:
        if given is not None:
            seg = segment_given_mask(depth, task["intrinsics"], given, **task["kwargs"])
        else:
            seg = segment_on_support(depth, task["intrinsics"], rgb=rgb, **task["kwargs"])
    except (SegmentationError, cv2.error) as err:
        out["reason"] = f"{task['depth']}: {str(err).strip().splitlines()[-1]}"
        out["thumb"] = mask_thumbnail(rgb, None, f"{task['capture']} skipped", task["thumb_width"])
        return out
    sides = table_aligned_box(seg.xyz, seg.plane)[0]
    extent = np.ptp(seg.xyz, axis=0)
    out.update(
        xyz=seg.xyz, pixel=seg.pixel, filled=seg.filled, plane=seg.plane, mask=seg.mask,
        colours=colours_at(rgb, seg.pixel, depth.shape),
        row={
            "capture": task["capture"], "object": task["object"], "n_points": len(seg.xyz),
            "n_filled": int(seg.filled.sum()),
            **{f"extent_{a}": round(float(e), 5) for a, e in zip("xyz", extent)},
            "box_long": round(float(sides[0]), 5), "box_mid": round(float(sides[1]), 5),
            "box_short": round(float(sides[2]), 5), "table_points": seg.n_table_points,
            "mask_source": "dataset" if given is not None else "plane",
            "chosen": seg.chosen, "rejected": " | ".join(seg.rejected),
        },
        thumb=mask_thumbnail(rgb, seg.mask, f"{task['capture']} {100 * sides[0]:.0f} cm", task["thumb_width"]),
    )
    return out


def ingest_intrinsics(ingest: artifacts.Artifact) -> dict:
    """The checked intrinsics.json of an ingest artifact."""
    intrinsics_path = ingest.file("intrinsics.json")
    try:
        raw = json.loads(intrinsics_path.read_text())
    except json.JSONDecodeError as err:
        raise AffordlearnError(f"{intrinsics_path}: not valid JSON ({err.msg})") from None
    return check_intrinsics(raw, str(intrinsics_path))


def capture_tasks(cfg: DictConfig, intrinsics: dict, rows: list[dict[str, str]], root: Path):
    """One :func:`segment_capture` task per index row, and the captures that lack a required
    dataset mask (``segment.mask_source=dataset``)."""
    kwargs = segment_kwargs(cfg.segment, int(cfg.seed))
    thumb_width = int(cfg.segment.contact_sheet.thumb_width)
    mask_source = str(cfg.segment.get("mask_source", "auto"))  # its values: config_check.RULES
    tasks, unmasked = [], []
    for r in rows:
        mask = str(root / r["mask"]) if r.get("mask") and mask_source != "plane" else None
        if mask is None and mask_source == "dataset":
            unmasked.append(r["capture"])
            continue
        tasks.append({"capture": r["capture"], "object": r["object"], "rgb": str(root / r["rgb"]),
                      "depth": str(root / r["depth"]), "mask": mask,
                      "intrinsics": capture_intrinsics(r, intrinsics), "kwargs": kwargs, "thumb_width": thumb_width})
    return tasks, unmasked


def segment_folder(cfg: DictConfig) -> artifacts.Artifact:
    ingest = artifacts.resolve_input(cfg, "ingest")
    intrinsics = ingest_intrinsics(ingest)
    rows, root = files.read_index(ingest)
    shard = shard_of(cfg, len(rows))
    if shard is not None:
        rows = rows[shard["rows"][0]:shard["rows"][1]]
    tasks, unmasked = capture_tasks(cfg, intrinsics, rows, root)
    desc = "segment" if shard is None else f"segment shard {shard['index']}/{shard['of']}"

    def build(out: artifacts.Staging) -> None:
        for sub in ("points", "clouds", "masks"):
            (out.dir / sub).mkdir()
        for capture in unmasked:
            out.skip(capture, f"{ingest.path / 'index.csv'}: no dataset mask for this capture (segment.mask_source=dataset)")
        results = parallel_map(segment_capture, tasks, n_jobs=int(cfg.n_jobs), desc=desc)
        table, thumbs = [], []
        for res in results:
            if "thumb" in res:
                thumbs.append(res["thumb"])
            if "reason" in res:
                out.skip(res["capture"], res["reason"])
                continue
            name = res["capture"]
            files.write_points(out.dir, name, res["xyz"], res["pixel"], res["plane"], res["filled"])
            write_ply(out.dir / "clouds" / f"{name}.ply", res["xyz"], res["colours"])
            write_png(out.dir / "masks" / f"{name}.png", res["mask"])
            table.append(res["row"])
        if not table:
            raise AffordlearnError(f"{ingest.path}: no capture has an object above the table ({len(out.skipped)} skipped)")
        files.write_segments(out.dir, table)
        write_png(out.dir / "contact_sheet.png", tile_grid(thumbs, int(cfg.segment.contact_sheet.columns)))
        longest = np.array([r["box_long"] for r in table])
        sources = [r["mask_source"] for r in table]
        out.note("mask_source", {r["capture"]: r["mask_source"] for r in table})
        out.count(captures=len(table), skipped=len(out.skipped), thumbnails=len(thumbs),
                  mask_sources={s: sources.count(s) for s in sorted(set(sources))},
                  median_points=int(np.median([r["n_points"] for r in table])),
                  median_longest_side_m=round(float(np.median(longest)), 4))
        out.note("segmentation", "table plane by seeded vectorised RANSAC; heights above a "
                 f"{cfg.segment.table_surface} table surface; seeds {cfg.segment.min_height_m}-"
                 f"{cfg.segment.max_height_m} m high, grown to {cfg.segment.grow_height_m} m; "
                 "flat-object evidence (dropout holes, colour contrast) placed on the table (points/*.npz `filled`)")
        log.info("segmented %d captures (%d skipped), median longest side %.3f m",
                 len(table), len(out.skipped), float(np.median(longest)))
        limit = float(cfg.segment.warn_box_long_m)
        long = [r["capture"] for r in table if r["box_long"] > limit]
        if long:
            log.warning("%d segmented box(es) longer than segment.warn_box_long_m=%g m (a wall or furniture, not an "
                        "object? see contact_sheet.png): %s", len(long), limit, ", ".join(long))

    config = {"segment": cfg.segment, "seed": cfg.seed, **({"shard": shard} if shard is not None else {})}
    return artifacts.produce(cfg, "segment", config=config, inputs={"ingest": ingest}, build=build)

