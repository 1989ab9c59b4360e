"""CPU time of evaluate's baselines per split, and of the SVM's CV grid in its two forms.

evaluate fits kNN, SVM and CNN-SVM on every trained (affordance, split): the PCA dimension by CV F1
over p in {0, ..., 20} on 5 folds, i.e. 106 SVM fits per split and method. For p >= 1 the L2-loss
SVM is solved on the p projected coordinates (``baselines.l2svm_fit_primal``); this prints the CPU
seconds of one split's ``methods.fit_baseline`` per method and of the p >= 1 grid solved both ways
(the primal, and the kernel form on the N x N Gram matrix it replaced), with their predictions compared.

    python benchmarks/bench_baselines.py            # a stand-in of the paper's size: 266 x 234, CNN 1280
    python benchmarks/bench_baselines.py --splits 10
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from affordlearn.evaluation import baselines as bl  # noqa: E402
from affordlearn.evaluation.methods import fit_baseline  # noqa: E402
from affordlearn.learn._solver import principal_axes  # noqa: E402

PARAMS = {"knn_neighbors": 3, "pca_max_components": 20, "svm_c": 1.0, "svm_loss": "squared_hinge"}


def standin(seed: int = 0):
    """266 captures, 234 feature columns and a 1280-wide embedding; one affordance on 30 % of them."""
    rng = np.random.default_rng(seed)
    y = rng.random(266) < 0.3
    X = rng.normal(size=(266, 234))
    X[:, :3] += 1.2 * y[:, None]
    E = np.maximum(rng.normal(size=(266, 1280)) + 0.4 * y[:, None] * (rng.random(1280) < 0.1), 0.0)
    return X, E, y


def split(y: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A 75 % training mask and 5 CV folds of its rows (-1 on test), as train draws them."""
    train = rng.random(y.size) < 0.75
    fold = np.where(train, rng.integers(0, 5, y.size), -1)
    return train, fold


def svm_grid_both_ways(Xs: np.ndarray, y: np.ndarray, folds) -> tuple[float, float, bool]:
    """CPU seconds of the p = 1..20 SVM grid on every fold: primal, kernel form; same predictions?"""
    cpu_primal = cpu_kernel = 0.0
    same = True
    for tr, va in folds:
        started = time.process_time()
        primal = bl.predictions_over_pca_grid("svm", Xs[tr], y[tr], Xs[va], list(range(1, 21)))
        cpu_primal += time.process_time() - started
        started = time.process_time()
        mean, components, _ = principal_axes(Xs[tr], 20)
        Zt, Zq = (Xs[tr] - mean) @ components.T, (Xs[va] - mean) @ components.T
        K, Kq, warm = np.zeros((len(tr), len(tr))), np.zeros((len(va), len(tr))), {}
        kernel = []
        for p in range(1, 21):
            K += np.outer(Zt[:, p - 1], Zt[:, p - 1])
            Kq += np.outer(Zq[:, p - 1], Zt[:, p - 1])
            kernel.append(bl._fit_predict_svm(K, y[tr], Kq, 1.0, warm=warm))
        cpu_kernel += time.process_time() - started
        same &= bool(np.array_equal(primal, np.array(kernel)))
    return cpu_primal, cpu_kernel, same


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--splits", type=int, default=5)
    args = parser.parse_args()
    X, E, y = standin()
    rng = np.random.default_rng(1)
    cpu = {m: 0.0 for m in ("knn", "svm", "cnn_svm")}
    grid = [0.0, 0.0]
    same = True
    for _ in range(args.splits):
        train, fold = split(y, rng)
        for method in cpu:
            started = time.process_time()
            fit_baseline(method, E if method == "cnn_svm" else X, y, train, fold, PARAMS)
            cpu[method] += time.process_time() - started
        Xs = (X[train] - X[train].mean(0)) / X[train].std(0)
        folds = [(np.flatnonzero(fold[train] != f), np.flatnonzero(fold[train] == f)) for f in range(5)]
        primal, kernel, equal = svm_grid_both_ways(Xs, y[train], folds)
        grid[0] += primal
        grid[1] += kernel
        same &= equal
    n = args.splits
    print("fit_baseline CPU s per split: " + ", ".join(f"{m} {s / n:.3f}" for m, s in cpu.items()))
    print(f"SVM grid p = 1..20 over 5 folds, CPU s per split: primal {grid[0] / n:.3f}, kernel form "
          f"{grid[1] / n:.3f} ({grid[1] / max(grid[0], 1e-9):.1f}x); same predictions: {same}")


if __name__ == "__main__":
    main()
