"""Seconds per synthetic capture on one core, and the default dataset's size on disk.

Renders the first captures of the default dataset plan (default config, seed 0) in this
process, one at a time, exactly as the synth stage's workers do (render + write colour, depth
and truth mask), and reports CPU and wall seconds per capture (target: <= 0.5 s on one core).
The dataset size is measured on the newest complete synth artifact under ``outputs/`` when
there is one, else extrapolated from the rendered captures.

Run: OMP_NUM_THREADS=1 python benchmarks/bench_synth.py [n_captures]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from hydra import compose, initialize_config_dir

from affordlearn import artifacts
from affordlearn.stages._common import CONF_DIR
from affordlearn.stages.synth import _settings, render_capture, render_material_crop
from affordlearn.synth.dataset import capture_jobs, plan_dataset


def folder_bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("n_captures", nargs="?", type=int, default=12, help="captures to time (default 12)")
    n = parser.parse_args().n_captures
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        cfg = compose("synth")
    s = _settings(cfg.synth)
    start = time.perf_counter()
    plan = plan_dataset(int(cfg.synth.n_objects), int(cfg.synth.n_captures), int(cfg.seed),
                        pool_per_type=int(cfg.synth.plan.pool_per_type), iterations=int(cfg.synth.plan.iterations))
    print(f"plan: {len(plan.instances)} objects, {plan.n_captures} captures in {time.perf_counter() - start:.2f} s")
    jobs = capture_jobs(plan, int(cfg.seed))
    # Spread the sample over the catalogue (objects are in type order).
    sample = [jobs[int(i)] for i in range(0, len(jobs), max(1, len(jobs) // n))][:n]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "truth").mkdir()
        render_capture(sample[0], str(root), s)  # warm-up: imports, open3d initialisation
        for p in (root / "captures").rglob("*"):
            if p.is_file():
                p.unlink()
        cpu0, wall0 = time.process_time(), time.perf_counter()
        for job in sample:
            render_capture(job, str(root), s)
        cpu = (time.process_time() - cpu0) / len(sample)
        wall = (time.perf_counter() - wall0) / len(sample)
        per_capture = folder_bytes(root / "captures") / len(sample)
        truth_per_capture = folder_bytes(root / "truth") / len(sample)
        for m in ("glass", "metal"):
            (root / "materials" / m).mkdir(parents=True)
        cpu1 = time.process_time()
        for k in range(6):
            render_material_crop(("glass" if k % 2 else "metal", k, 0), str(root), s)
        crop_cpu = (time.process_time() - cpu1) / 6
    print(f"capture (render + write), one core: {cpu:.3f} s CPU, {wall:.3f} s wall per capture "
          f"over {len(sample)} captures (target <= 0.5 s)")
    print(f"material crop ({s['materials']['size_px']} px): {crop_cpu:.3f} s CPU per crop")
    n_caps = int(cfg.synth.n_captures)
    n_crops = 6 * int(s["materials"]["crops_per_class"])
    print(f"estimated default synth CPU: {n_caps * cpu + n_crops * crop_cpu:.0f} s "
          f"({n_caps} captures + {n_crops} crops); halve for n_jobs=2 on two free cores")
    latest = artifacts.find_latest("outputs", "synth")
    if latest is not None:
        total = folder_bytes(latest.path)
        print(f"dataset on disk ({latest.path}): {total / 1e6:.1f} MB total, "
              f"captures/ {folder_bytes(latest.path / 'captures') / 1e6:.1f} MB, "
              f"materials/ {folder_bytes(latest.path / 'materials') / 1e6:.2f} MB, "
              f"truth/ {folder_bytes(latest.path / 'truth') / 1e6:.2f} MB")
    else:
        print(f"dataset on disk (extrapolated, no synth artifact under outputs/): "
              f"{n_caps * (per_capture + truth_per_capture) / 1e6:.1f} MB "
              f"({per_capture / 1e3:.0f} kB per capture + {truth_per_capture / 1e3:.1f} kB truth)")


if __name__ == "__main__":
    main()
