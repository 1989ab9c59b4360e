"""Seconds per capture of each image feature group on real doa-rgbd captures, on one core.

Times are CPU seconds of this single-threaded process (OpenCV and BLAS pinned to one thread),
so they measure the one-core cost even when the machine is shared.

Object masks come from the latest segment artifact under outputs/segment/ when one exists,
otherwise from ``affordlearn.geometry.segment.segment_object`` (not timed here). Groups timed:
pixel histograms (the four gradient/brightness histograms and colour quantisation, with their
per-pixel codes), colour stats, HoG block descriptors, the object crop, the CNN embedding and
the material classifier's scores (dense SIFT + Fisher vector + SVM, given the embedding).

Usage: python benchmarks/bench_image_features.py [n_captures]    (default 30)
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from affordlearn.features.cnn import load_embedder  # noqa: E402
from affordlearn.features.crop import object_crop  # noqa: E402
from affordlearn.features.hog import hog_cell_descriptors  # noqa: E402
from affordlearn.features.image import color_stats, pixel_histogram_groups  # noqa: E402
from affordlearn.features.material import MaterialClassifier, read_material_folder  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DOA = SHARED / "data" / "doa-rgbd"
TRASHNET = SHARED / "data" / "materials-trashnet"
MODEL = SHARED / "models" / "mobilenetv2-12-int8.onnx"


def artifact_masks() -> dict[str, np.ndarray]:
    """Masks of the newest complete segment artifact, by capture name (empty if none)."""
    done = sorted((p.parent for p in (REPO / "outputs" / "segment").glob("*/manifest.json")),
                  key=lambda p: p.stat().st_mtime)
    if not done:
        return {}
    return {p.stem: cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) > 0 for p in sorted((done[-1] / "masks").glob("*.png"))}


def captures(n: int) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, rgb, mask) for up to ``n`` captures spread over the objects."""
    rgb_paths = sorted(DOA.glob("*/*_rgb.jpg"))
    rgb_paths = rgb_paths[:: max(1, len(rgb_paths) // n)][:n]
    masks = artifact_masks()
    intrinsics = json.loads((DOA / "intrinsics.json").read_text())
    out = []
    for path in rgb_paths:
        name = path.name.replace("_rgb.jpg", "")
        rgb = cv2.imread(str(path))[:, :, ::-1].copy()
        mask = masks.get(name)
        if mask is None:
            from affordlearn.geometry.segment import SegmentationError, segment_object

            depth = cv2.imread(str(path.with_name(f"{name}_depth.png")), cv2.IMREAD_UNCHANGED)
            try:
                mask = segment_object(depth, intrinsics, rgb=rgb).mask > 0
            except SegmentationError as err:
                print(f"  {name}: skipped ({err})")
                continue
        if mask.any():
            out.append((name, rgb, mask))
    return out


def main() -> None:
    if not DOA.is_dir():
        print(f"skipped: {DOA} is absent")
        return
    cv2.setNumThreads(1)
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("n_captures", nargs="?", type=int, default=30, help="captures to time (default 30)")
    n = parser.parse_args().n_captures
    items = captures(n)
    print(f"{len(items)} doa-rgbd captures, mask pixels: median {int(np.median([m.sum() for _, _, m in items]))}")
    embedder, reason = load_embedder(MODEL)
    print(f"CNN: {reason}")
    material = None
    if TRASHNET.is_dir():
        images, labels, _ = read_material_folder(TRASHNET)
        # Scoring cost does not depend on the training set size: 12 photos per class suffice.
        pick = [i for c in sorted(set(labels)) for i in [j for j, lab in enumerate(labels) if lab == c][:12]]
        material = MaterialClassifier().fit([images[i] for i in pick], [labels[i] for i in pick],
                                            seed=0, embedder=embedder)

    seconds: dict[str, list[float]] = {}

    def timed(group, fn):
        # CPU time of this (single-threaded) process: the one-core cost even on a busy machine.
        t = time.process_time()
        result = fn()
        seconds.setdefault(group, []).append(time.process_time() - t)
        return result

    for _, rgb, mask in items:
        groups = timed("pixel_histograms (grad1-3, brightness, colour quantisation)",
                       lambda: pixel_histogram_groups(rgb, mask))
        timed("color_stats", lambda: color_stats(groups["color_quantization"][1]))
        timed("hog descriptors", lambda: hog_cell_descriptors(rgb, mask))
        crop = timed("object crop", lambda: object_crop(rgb, mask))
        embedding = timed("cnn embedding", lambda: embedder.embed([crop])) if embedder else None
        if material is not None:
            timed("material scores (SIFT+FV+SVM)", lambda: material.decision_scores([crop], embedding))
    total = 0.0
    print(f"{'group (CPU seconds per capture, one thread)':<60} {'median':>9} {'mean':>9}")
    for group, values in seconds.items():
        total += float(np.mean(values))
        print(f"{group:<60} {np.median(values):9.4f} {np.mean(values):9.4f}")
    print(f"{'image groups total (mean s per capture)':<60} {'':>9} {total:9.4f}")
    print("target: image groups well under 0.2 s per capture; whole feature stack <= 0.5 s (one core)")


if __name__ == "__main__":
    main()
