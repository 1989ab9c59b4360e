"""synth: write the default synthetic capture dataset (SPEC sections 3 and 7).

The artifact holds ``captures/`` (a capture folder that ``ingest`` reads like any real one),
``truth/`` (object masks, per-pixel part labels and scene parameters: ground truth that only scoring
may read, i.e. segmentation scores and project's part lift),
``materials/<class>/*.png`` (close-up crops of rendered object surfaces for the material
classifier) and ``contact_sheet.png``.
"""

from __future__ import annotations

import csv
import json
import logging
import time
from dataclasses import asdict
from functools import partial
from pathlib import Path

import cv2
import numpy as np
from omegaconf import DictConfig, OmegaConf

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError
from affordlearn.parallel import parallel_map
from affordlearn.stages._common import hydra_stage
from affordlearn.synth.catalogue import AFFORDANCES, CATALOGUE, PART_NAMES, build_parts, label_vector, sample_instance
from affordlearn.synth.dataset import CaptureJob, capture_counts, capture_jobs, plan_dataset
from affordlearn.synth.materials import MATERIALS
from affordlearn.synth.noise import KinectParams, to_millimetres
from affordlearn.synth.render import PinholeCamera, ViewRanges, crop_view, render, render_crop, sample_view
from affordlearn.synth.sheet import contact_sheet

log = logging.getLogger("affordlearn.synth")

TRUTH_COLUMNS = ["capture", "object", "type", "material", "mask", "parts", "object_pixels", "depth_missing_on_object",
                 "instance", "pose", "camera", "scene"]


def _settings(scfg) -> dict:
    """The plain-Python settings a worker needs (picklable, no OmegaConf)."""
    s = OmegaConf.to_container(scfg, resolve=True)
    for key in ("intrinsics", "kinect", "view", "colour", "materials"):
        if key not in s:
            raise AffordlearnError(f"synth config: missing section synth.{key}")
    return s


def _intrinsics(s: dict) -> PinholeCamera:
    i = s["intrinsics"]
    return PinholeCamera(int(i["width"]), int(i["height"]), float(i["fx"]), float(i["fy"]), float(i["cx"]), float(i["cy"]))


def _ranges(s: dict) -> ViewRanges:
    return ViewRanges(**{k: tuple(v) if isinstance(v, list) else v for k, v in s["view"].items()})


def _check_colour_camera(view: dict, colour: dict) -> None:
    """One-line errors for the colour camera's ranges."""
    def pair(key, low, high, section=view, name="view", closed=False):
        value = section.get(key)
        if (not isinstance(value, (list, tuple)) or len(value) != 2
                or not all(isinstance(v, (int, float)) and (low <= v if closed else low < v) and v < high
                           for v in value) or value[0] > value[1]):
            raise AffordlearnError(f"synth config: {name}.{key}={value} must be [low, high] with "
                                   f"{low:g} {'<=' if closed else '<'} low <= high < {high}")

    pair("exposure", 0, float("inf"))
    for key in ("blur_sigma", "noise"):
        pair(key, 0, float("inf"), colour, "colour", closed=True)
    if not 0 <= float(view.get("white_balance", 0)) < 1:
        raise AffordlearnError(f"synth config: view.white_balance={view['white_balance']} must be in [0, 1)")
    if view.get("mean_grey") is not None:
        pair("mean_grey", 0, 255)


def _rgb_name(capture: str, s: dict) -> str:
    return f"{capture}_rgb.{'jpg' if s['rgb_format'] == 'jpg' else 'png'}"


def _write_rgb(path: Path, rgb: np.ndarray, s: dict) -> None:
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    params = [cv2.IMWRITE_JPEG_QUALITY, int(s["jpeg_quality"])] if s["rgb_format"] == "jpg" else [
        cv2.IMWRITE_PNG_COMPRESSION, 3]
    if not cv2.imwrite(str(path), bgr, params):
        raise AffordlearnError(f"{path}: could not write image")


def write_part_labels(path: Path, part: np.ndarray) -> None:
    """Per-pixel part labels as an 8-bit PNG in the depth image's frame: PART_NAMES index + 1, 0 off the object."""
    if not cv2.imwrite(str(path), (part.astype(np.int16) + 1).astype(np.uint8), [cv2.IMWRITE_PNG_COMPRESSION, 3]):
        raise AffordlearnError(f"{path}: could not write image")


def _colour_camera(colour: dict, view_seed) -> tuple[float, float]:
    """(blur sigma, noise) of one capture, each uniform in its configured [low, high] (domain
    randomisation; low = high fixes it), from a stream of its own so the view's draws stay as they are."""
    rng = np.random.default_rng(np.random.SeedSequence([*list(view_seed), 7]))
    blur_sigma, noise = (float(rng.uniform(*colour[key])) for key in ("blur_sigma", "noise"))
    return blur_sigma, noise


def render_capture(job: CaptureJob, root: str, s: dict) -> dict:
    """Render one capture and write its colour, depth and truth mask; return its truth row."""
    started = time.process_time()
    rng = np.random.default_rng(np.random.SeedSequence(list(job.view_seed)))
    view = sample_view(job.instance, rng, _ranges(s))
    parts = build_parts(job.instance)
    blur_sigma, colour_noise = _colour_camera(s["colour"], job.view_seed)
    out = render(parts, view, _intrinsics(s), KinectParams(**s["kinect"]), blur_sigma=blur_sigma,
                 colour_noise=colour_noise)
    folder = Path(root) / "captures" / job.object_id
    folder.mkdir(parents=True, exist_ok=True)
    _write_rgb(folder / _rgb_name(job.capture, s), out["rgb"], s)
    depth_mm = to_millimetres(out["depth"])
    cv2.imwrite(str(folder / f"{job.capture}_depth.png"), depth_mm, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    mask_name = f"{job.capture}_mask.png"
    cv2.imwrite(str(Path(root) / "truth" / mask_name), out["mask"].astype(np.uint8) * 255)
    parts_name = f"{job.capture}_parts.png"
    write_part_labels(Path(root) / "truth" / parts_name, out["part"])
    mask = out["mask"]
    missing = float((depth_mm[mask] == 0).mean()) if mask.any() else 1.0
    inst = job.instance
    return {
        "capture": job.capture, "object": job.object_id, "type": inst.type, "material": inst.material,
        "mask": f"truth/{mask_name}", "parts": f"truth/{parts_name}", "object_pixels": int(mask.sum()), "depth_missing_on_object": round(missing, 4),
        "instance": json.dumps({"params": inst.params, "flags": inst.flags, "second_material": inst.second_material,
                                "colour": inst.colour, "accent": inst.accent, "seed": inst.seed}),
        "pose": json.dumps({"pose": view.pose, "rotation": view.object_rotation, "translation": view.object_translation}),
        "camera": json.dumps({"position": view.camera_position, "rotation_camera_to_world": view.camera_rotation,
                              "intrinsics": asdict(_intrinsics(s)), "depth_shift_px": view.misregistration}),
        "scene": json.dumps({**{k: v for k, v in view.to_json().items() if k not in (
            "object_rotation", "object_translation", "camera_position", "camera_rotation", "misregistration")},
            "blur_sigma": blur_sigma, "colour_noise": colour_noise}),
        "_cpu_seconds": time.process_time() - started,
    }


def _crop_types(material: str) -> list[str]:
    return [name for name, t in CATALOGUE.items() if material in t.materials]


def render_material_crop(job: tuple, root: str, s: dict) -> dict:
    """Render one close-up of a surface of ``material`` and write it to materials/<material>/."""
    material, k, seed = job
    m = s["materials"]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 41, MATERIALS.index(material), int(k)]))
    types = _crop_types(material)
    best, best_cov = None, -1.0
    for _ in range(int(m["attempts"])):
        inst = sample_instance(types[int(rng.integers(len(types)))], rng, material=material)
        parts = build_parts(inst)
        view = crop_view(inst, parts, material, rng, tuple(m["distance_m"]), _ranges(s))
        if view is None:  # this instance shows the material on no part (e.g. only a hidden one)
            continue
        out = render_crop(parts, view, int(m["size_px"]), float(s["intrinsics"]["fx"]))
        cov = float((out["material"] == MATERIALS.index(material)).mean())
        if cov > best_cov:
            best, best_cov = out["rgb"], cov
        if cov >= float(m["min_coverage"]):
            break
    if best is None:
        raise AffordlearnError(f"synth: no object type shows {material} after {m['attempts']} attempts")
    path = Path(root) / "materials" / material / f"{material}_{k:03d}.png"
    cv2.imwrite(str(path), cv2.cvtColor(best, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 3])
    return {"material": material, "coverage": best_cov}


def _write_dataset_files(captures: Path, plan, s: dict) -> None:
    i = s["intrinsics"]
    intr = {k: i[k] for k in ("width", "height", "fx", "fy", "cx", "cy", "depth_scale", "depth_max_m")}
    (captures / "intrinsics.json").write_text(json.dumps(intr, indent=2) + "\n")
    with open(captures / "labels.csv", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["object", "category", "material", *AFFORDANCES])
        for inst, oid in zip(plan.instances, plan.object_ids):
            w.writerow([oid, CATALOGUE[inst.type].category, inst.material, *label_vector(inst.labels).tolist()])


def run(cfg: DictConfig) -> artifacts.Artifact:
    scfg = cfg.synth
    s = _settings(scfg)
    n_objects, n_captures = int(scfg.n_objects), int(scfg.n_captures)
    if n_objects < 1:
        raise AffordlearnError(f"synth config: n_objects={n_objects} must be at least 1")
    if not 2 * n_objects <= n_captures <= 3 * n_objects:
        raise AffordlearnError(
            f"synth config: n_captures={n_captures} must be 2-3 views per object (n_objects={n_objects})")
    min_per_type, pool_per_type = s["plan"]["min_per_type"], s["plan"]["pool_per_type"]
    if not 1 <= min_per_type <= pool_per_type:
        raise AffordlearnError(f"synth config: plan.min_per_type={min_per_type} must be 1 to "
                               f"plan.pool_per_type={pool_per_type}")
    if min_per_type > 1 and n_objects < min_per_type * len(CATALOGUE):
        raise AffordlearnError(f"synth config: plan.min_per_type={min_per_type} needs n_objects >= "
                               f"{min_per_type * len(CATALOGUE)} ({len(CATALOGUE)} object types), got {n_objects}")
    _check_colour_camera(s["view"], s["colour"])
    if s["rgb_format"] not in ("jpg", "png"):
        raise AffordlearnError(f"synth config: rgb_format must be jpg or png, not {s['rgb_format']!r}")
    seed = int(cfg.seed)

    def build(out: artifacts.Staging) -> None:
        plan = plan_dataset(n_objects, n_captures, seed, pool_per_type=int(pool_per_type),
                            iterations=int(scfg.plan.iterations), min_per_type=int(min_per_type))
        root = out.dir
        captures = root / "captures"
        captures.mkdir()
        (root / "truth").mkdir()
        with open(root / "truth" / "part_names.csv", "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["label", "part"])
            w.writerows([(0, "none")] + [(k + 1, name) for k, name in enumerate(PART_NAMES)])
        _write_dataset_files(captures, plan, s)
        jobs = capture_jobs(plan, seed)
        for oid in plan.object_ids:
            (captures / oid).mkdir()
        started = time.time()
        rows = parallel_map(partial(render_capture, root=str(root), s=s), jobs, n_jobs=int(cfg.n_jobs), desc="synth")
        wall = time.time() - started
        cpu = [r.pop("_cpu_seconds") for r in rows]
        with open(root / "truth" / "truth.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=TRUTH_COLUMNS, lineterminator="\n")
            w.writeheader()
            w.writerows(rows)

        n_crops = int(s["materials"]["crops_per_class"])
        for m in MATERIALS:
            (root / "materials" / m).mkdir(parents=True)
        crop_jobs = [(m, k, seed) for m in MATERIALS for k in range(n_crops)]
        crops = parallel_map(partial(render_material_crop, root=str(root), s=s), crop_jobs, n_jobs=int(cfg.n_jobs),
                             desc="synth materials")

        picks = np.unique(np.linspace(0, len(jobs) - 1, min(int(scfg.contact_sheet.n), len(jobs))).astype(int))
        pairs = []
        for p in picks:
            job = jobs[int(p)]
            folder = captures / job.object_id
            bgr = cv2.imread(str(folder / _rgb_name(job.capture, s)), cv2.IMREAD_COLOR)
            depth = cv2.imread(str(folder / f"{job.capture}_depth.png"), cv2.IMREAD_UNCHANGED)
            pairs.append((bgr, depth, f"{job.capture} {job.instance.material}"))
        sheet = contact_sheet(pairs, int(scfg.contact_sheet.columns), int(scfg.contact_sheet.tile_width))
        cv2.imwrite(str(root / "contact_sheet.png"), sheet, [cv2.IMWRITE_PNG_COMPRESSION, 6])

        counts = capture_counts(plan)
        missing = {}
        for r in rows:
            missing.setdefault(r["material"], []).append(r["depth_missing_on_object"])
        out.count(objects=len(plan.object_ids), captures=len(rows), types=len({i.type for i in plan.instances}),
                  positives=counts, material_crops=len(crops),
                  mean_crop_coverage=round(float(np.mean([c["coverage"] for c in crops])), 3))
        out.note("timing", {"cpu_seconds_per_capture": round(float(np.mean(cpu)), 4),
                            "wall_seconds_captures": round(wall, 2), "n_jobs": int(cfg.n_jobs)})
        out.note("depth_missing_on_object_by_material",
                 {m: round(float(np.mean(v)), 3) for m, v in sorted(missing.items())})
        out.note("truth", "truth/ is ground truth for scoring only (segmentation, project's part lift); no stage "
                          "that builds features or models reads it")
        log.info("synth: %d captures of %d objects (%d types), %.3f s CPU per capture", len(rows),
                 len(plan.object_ids), len({i.type for i in plan.instances}), float(np.mean(cpu)))

    return artifacts.produce(cfg, "synth", config={"synth": scfg, "seed": cfg.seed}, build=build)


main = hydra_stage("synth", run)
