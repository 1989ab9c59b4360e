"""5-fold accuracy and training time of the material classifier, on one core.

CPU seconds (process time, one thread) are the one-core figure; wall time depends on how busy
the machine is. Folders: ../shared/data/materials-trashnet (real photos; with and without the CNN embedding)
and the material folder of the newest synth artifact (outputs/synth/*/materials), each skipped
with a message when absent. Target: at least 0.7 on materials-trashnet; training on ~250 images
well under a minute.

Usage: python benchmarks/bench_material.py
"""

from __future__ import annotations

import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from affordlearn.features.cnn import load_embedder  # noqa: E402
from affordlearn.features.material import (  # noqa: E402
    MaterialClassifier,
    cross_val_fold_accuracies,
    read_material_folder,
)

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
TRASHNET = SHARED / "data" / "materials-trashnet"
MODEL = SHARED / "models" / "mobilenetv2-12-int8.onnx"
SEED = 0


def report(name: str, folder: Path, embedder) -> None:
    images, labels, skipped = read_material_folder(folder)
    classes = sorted(set(labels))
    print(f"{name}: {len(images)} images, {len(classes)} classes {classes}, {len(skipped)} skipped")
    for label, emb in (("FV + CNN", embedder), ("FV only", None)):
        if label == "FV + CNN" and embedder is None:
            print("  FV + CNN: skipped (no CNN model)")
            continue
        t, c = time.perf_counter(), time.process_time()
        MaterialClassifier().fit(images, labels, seed=SEED, embedder=emb)
        fit_s, fit_cpu = time.perf_counter() - t, time.process_time() - c
        t, c = time.perf_counter(), time.process_time()
        folds = cross_val_fold_accuracies(folder, SEED, emb, n_splits=5)
        cv_s, cv_cpu = time.perf_counter() - t, time.process_time() - c
        print(f"  {label:<9} 5-fold accuracy {folds.mean():.3f} (folds {np.round(folds, 3).tolist()})\n"
              f"            fit on all {len(images)} images: {fit_cpu:.1f} s CPU ({fit_s:.1f} s wall); "
              f"5-fold CV: {cv_cpu:.1f} s CPU ({cv_s:.1f} s wall)", flush=True)


def main() -> None:
    cv2.setNumThreads(1)
    embedder, reason = load_embedder(MODEL)
    print(f"CNN: {reason}")
    if TRASHNET.is_dir():
        report("materials-trashnet", TRASHNET, embedder)
        print("  target: >= 0.7 (the classifier as configured: FV + CNN when the model exists)")
    else:
        print(f"materials-trashnet: skipped ({TRASHNET} is absent)")
    synth = sorted((REPO / "outputs" / "synth").glob("*/materials"), key=lambda p: p.stat().st_mtime)
    synth = [p for p in synth if (p.parent / "manifest.json").exists()]
    if synth:
        report(f"synth {synth[-1].parent.name}", synth[-1], embedder)
    else:
        print("synth materials: skipped (no complete outputs/synth/*/materials; run `affordlearn synth`)")


if __name__ == "__main__":
    main()
