"""Objects on a raised platform: how often segmentation finds the object, not the platform.

Renders synthetic captures with a 40 x 40 cm platform 5-15 cm high on the table (synth's
``view.platform_*`` options) and segments each twice: against the largest plane alone
(``segment.support.levels=0``) and against the plane directly under the object (the default).
A capture counts as "object, not platform" when at least half of the mask lies on the true
object (the segment is the object, not the platform); IoU >= 0.5 with the true mask is printed
too, and, for reference, the same objects and views rendered without the platform.

    python benchmarks/bench_platform.py [--scenes 200] [--width 320]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from hydra import compose, initialize_config_dir

from affordlearn.geometry.segment import SegmentationError, segment_on_support
from affordlearn.stages._common import CONF_DIR
from affordlearn.geometry.segment_folder import segment_kwargs
from affordlearn.synth.catalogue import CATALOGUE, build_parts, sample_instance
from affordlearn.synth.noise import KinectParams, to_millimetres
from affordlearn.synth.render import PinholeCamera, ViewRanges, render, sample_view


def platform_scene(k: int, intr: PinholeCamera, seed: int = 0, platform: bool = True) -> dict:
    """Capture ``k`` of the raised-platform scenes: colour, depth (mm) and the true mask
    (``platform=False``: the same object and view on the bare table)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 73, k]))
    types = sorted(CATALOGUE)
    inst = sample_instance(types[int(rng.integers(len(types)))], rng)
    view = sample_view(inst, rng, ViewRanges(platform_probability=1.0))
    if not platform:
        view = replace(view, platform=[0.0, 0.0])
    out = render(build_parts(inst), view, intr, KinectParams())
    return {"rgb": out["rgb"], "depth": to_millimetres(out["depth"]), "mask": out["mask"], "type": inst.type,
            "platform": view.platform}


def camera(width: int) -> tuple[PinholeCamera, dict]:
    s = width / 640
    intr = PinholeCamera(width, int(480 * s), 570.3 * s, 570.3 * s, 319.5 * s, 239.5 * s)
    k = {"fx": intr.fx, "fy": intr.fy, "cx": intr.cx, "cy": intr.cy, "depth_scale": 1000.0, "depth_max_m": 2.0}
    return intr, k


def scores(scene: dict, k: dict, kwargs: dict) -> tuple[bool, bool]:
    """(at least half of the mask on the object, IoU >= 0.5) of one capture's segmentation."""
    try:
        seg = segment_on_support(scene["depth"], k, rgb=scene["rgb"], **kwargs)
    except SegmentationError:
        return False, False
    mask, truth = seg.mask > 0, scene["mask"]
    overlap = (mask & truth).sum()
    return bool(overlap >= 0.5 * mask.sum()), bool(overlap >= 0.5 * (mask | truth).sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=200)
    parser.add_argument("--width", type=int, default=320, help="image width (height = 3/4); 640 is the Kinect's")
    args = parser.parse_args()
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        cfg = compose("segment")
    intr, k = camera(args.width)
    support = segment_kwargs(cfg.segment, 0)
    largest = {**support, "support_levels": 0}
    runs = (("platform, largest plane", True, largest), ("platform, plane under it", True, support),
            ("no platform (reference)", False, support))
    hits = {name: np.zeros(2, int) for name, _, _ in runs}
    seconds = {name: 0.0 for name, _, _ in runs}
    for i in range(args.scenes):
        scenes = {True: platform_scene(i, intr), False: platform_scene(i, intr, platform=False)}
        for name, on_platform, kwargs in runs:
            t = time.perf_counter()
            hits[name] += scores(scenes[on_platform], k, kwargs)
            seconds[name] += time.perf_counter() - t
    n = args.scenes
    print(f"raised platform (40 x 40 cm, 5-15 cm high on the table), {n} scenes at {intr.width}x{intr.height}:")
    for name, _, _ in runs:
        obj, iou = hits[name]
        print(f"  {name:26s} object, not platform: {obj}/{n} = {100 * obj / n:.1f} %;  IoU >= 0.5: "
              f"{iou}/{n} = {100 * iou / n:.1f} %  ({1000 * seconds[name] / n:.0f} ms/scene)")


if __name__ == "__main__":
    main()
