"""Segmentation quality and speed (one core).

1. Real Kinect captures (../shared/data/doa-rgbd, skipped when absent): seconds per capture
   and the share of captures whose object's longest side is 5-60 cm (target >= 95 %).
2. The synth dataset (latest synth artifact under outputs/, or SYNTH=<artifact folder>): mask
   IoU against truth/ (targets: median >= 0.85, >= 95 % of captures above 0.6).

    OMP_NUM_THREADS=1 python benchmarks/bench_segment.py [outputs_root]
"""

from __future__ import annotations

import csv
import glob
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from affordlearn import artifacts  # noqa: E402
from affordlearn.capture.io import read_depth, read_rgb  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.geometry.backproject import check_intrinsics  # noqa: E402
from affordlearn.geometry.segment import SegmentationError, segment_object  # noqa: E402
from affordlearn.geometry.shape import table_aligned_box  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOA = ROOT.parent / "shared" / "data" / "doa-rgbd"


def segment_folder(root: Path, pairs: list[tuple[str, Path, Path]]):
    k = check_intrinsics(json.loads((root / "intrinsics.json").read_text()), str(root / "intrinsics.json"))
    results, seconds, cpu = {}, [], []
    for name, rgb_path, depth_path in pairs:
        depth, rgb = read_depth(depth_path), read_rgb(rgb_path)
        t, c = time.perf_counter(), time.process_time()
        try:
            results[name] = segment_object(depth, k, rgb=rgb)
        except SegmentationError as err:
            results[name] = str(err)
        seconds.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    # CPU time is what one core spends; wall time also counts waiting on a busy machine.
    print(f"  ({len(pairs)} captures: CPU {np.mean(cpu):.3f} s/capture, load average {os.getloadavg()[0]:.1f})")
    return results, np.array(seconds)


def bench_doa() -> None:
    if not DOA.is_dir():
        print(f"doa-rgbd: skipped ({DOA} absent)")
        return
    pairs = [(Path(d).name[: -len("_depth.png")], Path(d.replace("_depth.png", "_rgb.jpg")), Path(d))
             for d in sorted(glob.glob(str(DOA / "*" / "*_depth.png")))]
    results, seconds = segment_folder(DOA, pairs)
    longest = np.array([table_aligned_box(r.xyz, r.plane)[0][0] if not isinstance(r, str) else 0.0
                        for r in results.values()])
    ok = (longest >= 0.05) & (longest <= 0.60)
    print(f"doa-rgbd: {len(pairs)} captures, wall {seconds.mean():.3f} s/capture (median {np.median(seconds):.3f}), "
          f"object 5-60 cm long: {ok.sum()}/{len(ok)} = {100 * ok.mean():.1f} % (target >= 95 %), "
          f"median longest side {np.median(longest[ok]) * 100:.1f} cm")


def bench_synth(outputs_root: Path) -> None:
    folder = os.environ.get("SYNTH")
    if folder:
        synth = Path(folder)
    else:
        art = artifacts.find_latest(outputs_root, "synth")
        if art is None:
            print(f"synth: skipped (no synth artifact under {outputs_root}; run `affordlearn synth`)")
            return
        synth = art.path
    captures = synth / "captures"
    with open(synth / "truth" / "truth.csv", newline="") as f:
        truth = list(csv.DictReader(f))
    import cv2

    pairs = []
    for row in truth:
        obj, name = row["object"], row["capture"]
        rgb = next(iter(sorted((captures / obj).glob(f"{name}_rgb.*"))))
        pairs.append((name, rgb, captures / obj / f"{name}_depth.png"))
    results, seconds = segment_folder(captures, pairs)
    ious = []
    for row in truth:
        true_mask = cv2.imread(str(synth / row["mask"]), cv2.IMREAD_UNCHANGED) > 0
        res = results[row["capture"]]
        if isinstance(res, str):
            ious.append(0.0)
            continue
        pred = res.mask > 0
        ious.append((pred & true_mask).sum() / max((pred | true_mask).sum(), 1))
    ious = np.array(ious)
    print(f"synth: {len(ious)} captures, wall {seconds.mean():.3f} s/capture, mask IoU median {np.median(ious):.3f} "
          f"(target >= 0.85), above 0.6: {100 * (ious > 0.6).mean():.1f} % (target >= 95 %), "
          f"skipped {sum(isinstance(r, str) for r in results.values())}")
    worst = np.argsort(ious)[:5]
    print("  worst: " + ", ".join(f"{truth[i]['capture']} ({truth[i]['type']}) {ious[i]:.2f}" for i in worst))


def main() -> None:
    outputs_root = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "outputs"
    try:
        if not os.environ.get("SYNTH_ONLY"):
            bench_doa()
        bench_synth(outputs_root)
    except AffordlearnError as err:
        print(f"bench_segment: error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
