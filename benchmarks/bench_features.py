"""Seconds per capture of the whole feature stack on one core, and of each group.

Stack = read images, segment, describe (shape groups, pixel histograms, FPFH x 3, HoG),
material scores (+ CNN embedding when the model exists), assembly. One-off costs (codebook
k-means, material classifier training) are printed separately. Target: <= 0.5 s per capture.

    OMP_NUM_THREADS=1 python benchmarks/bench_features.py [n_captures]

Data: ../shared/data/doa-rgbd (every k-th capture), materials from ../shared/data/materials-trashnet
(subsampled to 12 images per class for the one-off training), CNN ../shared/models/mobilenetv2-12-int8.onnx.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import time
from collections import defaultdict
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

from affordlearn.capture.io import read_depth, read_rgb  # noqa: E402
from affordlearn.features.cnn import load_embedder  # noqa: E402
from affordlearn.features.material import MaterialClassifier, read_material_folder  # noqa: E402
from affordlearn.features.vector import (  # noqa: E402
    FeatureParams,
    assemble_vector,
    describe_capture,
    fit_codebooks,
    group_table,
)
from affordlearn.geometry.backproject import check_intrinsics  # noqa: E402
from affordlearn.geometry.segment import SegmentationError, segment_object  # noqa: E402

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
DOA = SHARED / "data" / "doa-rgbd"
TRASHNET = SHARED / "data" / "materials-trashnet"
MODEL = SHARED / "models" / "mobilenetv2-12-int8.onnx"


def main() -> None:
    if not DOA.is_dir():
        print(f"bench_features: skipped ({DOA} absent)")
        return
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("n_captures", nargs="?", type=int, default=30, help="captures to time (default 30)")
    n = parser.parse_args().n_captures
    depths = sorted(glob.glob(str(DOA / "*" / "*_depth.png")))
    depths = depths[:: max(1, len(depths) // n)][:n]
    k = check_intrinsics(json.loads((DOA / "intrinsics.json").read_text()))
    params = FeatureParams()
    per = defaultdict(list)
    cpu = defaultdict(list)  # process CPU time: what one core spends, whatever else the machine runs
    descs = []
    with threadpool_limits(limits=1):
        for path in depths:
            t, c = time.perf_counter(), time.process_time()
            depth, rgb = read_depth(path), read_rgb(path.replace("_depth.png", "_rgb.jpg"))
            per["read"].append(time.perf_counter() - t)
            cpu["read"].append(time.process_time() - c)
            t, c = time.perf_counter(), time.process_time()
            try:
                seg = segment_object(depth, k, rgb=rgb)
            except SegmentationError:
                continue
            per["segment"].append(time.perf_counter() - t)
            cpu["segment"].append(time.process_time() - c)
            t, c = time.perf_counter(), time.process_time()
            desc = describe_capture(seg.xyz, seg.pixel, seg.plane, rgb, seg.mask, params)
            per["describe"].append(time.perf_counter() - t)
            cpu["describe"].append(time.process_time() - c)
            for group, s in desc.seconds.items():
                per[group].append(s)
            descs.append(desc)

        t = time.perf_counter()
        books = fit_codebooks(descs, params, seed=0)
        codebook_s = time.perf_counter() - t
        embedder, reason = load_embedder(MODEL)
        images, labels, _ = read_material_folder(TRASHNET)
        keep = [i for c in sorted(set(labels)) for i in [j for j, lab in enumerate(labels) if lab == c][:12]]
        t = time.perf_counter()
        material = MaterialClassifier().fit([images[i] for i in keep], [labels[i] for i in keep], seed=0,
                                            embedder=embedder)
        material_fit_s = time.perf_counter() - t
        groups = group_table(params, len(material.classes_))
        for desc in descs:
            t, c = time.perf_counter(), time.process_time()
            emb = embedder.embed([desc.crop]) if embedder is not None else None
            per["cnn"].append(time.perf_counter() - t)
            cpu["cnn"].append(time.process_time() - c)
            t, c = time.perf_counter(), time.process_time()
            scores = material.decision_scores([desc.crop], emb if material.used_cnn_ else None)
            per["material"].append(time.perf_counter() - t)
            cpu["material"].append(time.process_time() - c)
            t, c = time.perf_counter(), time.process_time()
            assemble_vector(desc, books, scores[0], groups, params)
            per["assemble"].append(time.perf_counter() - t)
            cpu["assemble"].append(time.process_time() - c)

    stages = ("read", "segment", "describe", "cnn", "material", "assemble")
    stack = sum(np.mean(per[s]) for s in stages)
    stack_cpu = sum(np.mean(cpu[s]) for s in stages)
    print(f"features on {len(descs)} doa-rgbd captures, one core (CNN: {reason})")
    print(f"whole stack: {stack:.3f} s wall, {stack_cpu:.3f} s CPU per capture (target <= 0.5 s; "
          f"wall includes waiting for a busy machine: load average {os.getloadavg()[0]:.1f})")
    for name in ("read", "segment", "describe", "volume", "shape_primitive", "elongation", "dimensions",
                 "pixel_histograms", "fpfh_r5cm", "fpfh_r2cm", "fpfh_r6cm", "hog", "cnn", "material", "assemble"):
        values = np.array(per[name])
        indent = "    " if name in descs[0].seconds else "  "
        extra = f"   CPU {np.mean(cpu[name]):.4f} s" if name in cpu else ""
        print(f"{indent}{name:<18} mean {values.mean():.4f} s   median {np.median(values):.4f} s{extra}")
    print(f"one-off: codebooks {codebook_s:.2f} s, material classifier ({len(keep)} images) {material_fit_s:.2f} s")
    print(f"median object points {int(np.median([d.n_points for d in descs]))}")


if __name__ == "__main__":
    main()
