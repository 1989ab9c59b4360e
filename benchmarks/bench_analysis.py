"""Timings of the analysis library at the paper's sizes (23 affordances, 25 splits, 234 features).

Prints: shrinkage fits + the full 23 x 23 KL matrix, importance + rendering of one 640x480
capture with 6000 object points, and one barplot saved as PNG and PDF.
Run: OMP_NUM_THREADS=1 python benchmarks/bench_analysis.py
"""

from __future__ import annotations

import io
import time

import numpy as np

from affordlearn.analysis import figures
from affordlearn.analysis.association import kl_matrix, shrunk_gaussian
from affordlearn.analysis.projection import normalise_by_max, point_importance
from affordlearn.analysis.render import render_importance
from affordlearn.stages._analysis import PDF_METADATA


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    samples = [np.abs(rng.normal(size=(25, 234))) * (rng.random(234) > 0.6) for _ in range(23)]
    samples = [s / s.sum(axis=1, keepdims=True) for s in samples]

    def association():
        kl_matrix([shrunk_gaussian(s) for s in samples])

    print(f"associate: 23 OAS fits + 23x23 KL matrix (234 dims): {best_of(association):.3f} s")

    n = 6000
    rows, cols = rng.uniform(150, 350, n), rng.uniform(250, 400, n)
    z = rng.uniform(0.7, 0.9, n)
    K = {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5, "width": 640, "height": 480}
    xyz = np.column_stack([(cols - K["cx"]) * z / K["fx"], (rows - K["cy"]) * z / K["fy"], z])
    codes = {f"g{i}": rng.integers(-1, 40, n) for i in range(8)}
    weights = {f"g{i}": rng.random(40) for i in range(8)}
    rgb = rng.integers(0, 255, (480, 640, 3), dtype=np.uint8)

    def projection():
        importance = normalise_by_max(point_importance(codes, weights))
        render_importance(rgb, xyz, importance, K)

    print(f"project: importance + render of one capture ({n} points, 640x480): {1000 * best_of(projection):.1f} ms")

    groups = [f"group{i}" for i in range(17)]

    def barplot():
        fig = figures.selection_barplot("rolling", groups, rng.dirichlet(np.ones(17)), rng.random(17), 25)
        fig.savefig(io.BytesIO(), format="png", dpi=150)
        fig.savefig(io.BytesIO(), format="pdf", metadata=PDF_METADATA)

    print(f"select: one barplot saved as PNG + PDF: {1000 * best_of(barplot):.0f} ms")


if __name__ == "__main__":
    main()
