"""LMCA at large N: the active-set impostors (issue 15, Build item 3).

Target: one LMCA fit (defaults: lam="auto", impostors="auto") at N = 50 000, D = 234 in under
2 minutes and 2 GB on one core.

Data: make_classification(N + 2000, 234, n_informative=30, weights=[0.85], class_sep=2,
random_state=0), the issue's planted-feature recipe at a larger N, standardised; the last 2000
rows are held out for a 3-NN macro F1 of each fitted map. Every fit runs in its own child
process (one BLAS thread), which reports its wall and CPU time and its peak resident memory
(ru_maxrss, including the data and the interpreter), so the fits do not share a high-water mark.

Rows: LMCA at N = 50 000 (active set), LMCA at --peer-n (2 000 by default: the largest N at
which impostors="auto" still takes all pairs) and at --peer-n with an active set, and
scikit-learn's NeighborhoodComponentsAnalysis(n_components=3) at --peer-n (NCA's N x N arrays
rule it out at 50 000: they would take 20 GB each). Times are also given as a ratio to that
NCA fit, measured in the same run.

    python benchmarks/bench_lmca_large.py                 # N = 50 000
    python benchmarks/bench_lmca_large.py --n 20000 --peer-n 1000
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

N_FEATURES = 234
N_HELD_OUT = 2000
TARGET_SECONDS = 120.0
TARGET_BYTES = 2 * 1024**3


def data(n_samples):
    from sklearn.datasets import make_classification
    from sklearn.preprocessing import StandardScaler

    X, y = make_classification(n_samples + N_HELD_OUT, N_FEATURES, n_informative=30,
                               weights=[0.85], class_sep=2.0, random_state=0)
    X_train, y_train = X[:n_samples], y[:n_samples]
    X_test, y_test = X[n_samples:], y[n_samples:]
    scaler = StandardScaler().fit(X_train)
    return scaler.transform(X_train), y_train, scaler.transform(X_test), y_test


def child(method, n_samples, impostors):
    """Fit one method; print a JSON line with times, memory and the held-out F1."""
    import warnings

    from sklearn.metrics import f1_score
    from sklearn.neighbors import KNeighborsClassifier, NeighborhoodComponentsAnalysis

    from affordlearn.learn import LMCA

    X_train, y_train, X_test, y_test = data(n_samples)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    wall, cpu = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if method == "lmca":
            model = LMCA(impostors=impostors if impostors == "auto" else int(impostors))
        else:
            model = NeighborhoodComponentsAnalysis(n_components=3, random_state=0)
        model.fit(X_train, y_train)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    Z_train, Z_test = model.transform(X_train), model.transform(X_test)
    predicted = KNeighborsClassifier(n_neighbors=3).fit(Z_train, y_train).predict(Z_test)
    kept = (np.linalg.norm(model.components_, axis=0) > 0).mean()
    print(json.dumps({
        "wall": wall, "cpu": cpu, "peak_bytes": peak, "data_bytes": before,
        "f1": float(f1_score(y_test, predicted, average="macro")), "kept": float(kept),
        "n_iter": int(getattr(model, "n_iter_", -1)),
    }))


def run_child(method, n_samples, impostors="auto"):
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    done = subprocess.run(
        [sys.executable, __file__, "--child", method, "--n", str(n_samples),
         "--impostors", str(impostors)],
        capture_output=True, text=True, env=env, check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"{method} at N = {n_samples} failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=50_000)
    parser.add_argument("--peer-n", type=int, default=2000)
    parser.add_argument("--child", choices=["lmca", "nca"], help=argparse.SUPPRESS)
    parser.add_argument("--impostors", default="auto", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child, args.n, args.impostors)
        return
    # warm numba's cache first, so that no row pays for compiling the kernels
    run_child("lmca", 3000)
    rows = [
        (f"LMCA, N = {args.n}", run_child("lmca", args.n)),
        (f"LMCA, N = {args.peer_n} (impostors='auto')", run_child("lmca", args.peer_n)),
        (f"LMCA, N = {args.peer_n} (impostors=50)", run_child("lmca", args.peer_n, 50)),
        (f"NCA, N = {args.peer_n}", run_child("nca", args.peer_n)),
    ]
    nca = rows[-1][1]
    print(f"\nD = {N_FEATURES}, d = 3, k = 3, one core; F1 = 3-NN macro F1 on {N_HELD_OUT} "
          "held-out rows\n")
    print("| fit | wall s | CPU s | CPU / NCA | peak RSS MB | RSS before fit MB | F1 | kept | iter |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, row in rows:
        print(f"| {name} | {row['wall']:.1f} | {row['cpu']:.1f} | {row['cpu'] / nca['cpu']:.2f} "
              f"| {row['peak_bytes'] / 2**20:.0f} | {row['data_bytes'] / 2**20:.0f} "
              f"| {row['f1']:.3f} | {100 * row['kept']:.0f} % | {row['n_iter']} |")
    big = rows[0][1]
    print(f"\nN = {args.n}: {big['wall']:.0f} s wall (target < {TARGET_SECONDS:.0f} s), "
          f"peak {big['peak_bytes'] / 2**30:.2f} GB (target < {TARGET_BYTES / 2**30:.0f} GB): "
          f"{'met' if big['wall'] < TARGET_SECONDS and big['peak_bytes'] < TARGET_BYTES else 'NOT met'}")


if __name__ == "__main__":
    main()
