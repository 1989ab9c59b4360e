"""LMCACV with its defaults against NCA, LMNN, plain kNN and L1-logistic selection + kNN (issue 15).

Only data that scikit-learn ships or generates, so anyone can rerun it:

- breast_cancer (569 x 30, 2 classes), wine (178 x 13, 3 classes), digits (1797 x 64, 10 classes);
- planted-feature sets from ``make_classification`` at several (informative columns, class
  separation, positive share), 100 columns of which the rest are noise.

Each data set is subsampled (stratified, seed 0) to at most ``--max-samples`` rows to keep the
run modest, then split ``--splits`` times (StratifiedShuffleSplit 70/30, seed 0); a StandardScaler
is fitted on each training part. Methods, all at d = 3 where they project, k = 3 for every k-NN:

- LMCACV(): its defaults (grid from lam_max; no grid tuned for the data set), scored by its
  own k-NN; LMCA(): one fit at lam="auto", for the time ratio only;
- scikit-learn NeighborhoodComponentsAnalysis(n_components=3) + 3-NN;
- metric-learn LMNN(n_components=3, k=3) + 3-NN, in its own venv (see bench_lmca.py);
- plain 3-NN on all standardised columns (a reference row);
- L1-logistic selection + 3-NN: SelectFromModel(LogisticRegression(l1, saga)) with C chosen
  from 10^-2, 10^-1, ..., 10^2 by 3-fold macro F1 of the pipeline (GridSearchCV), the obvious
  other way to select columns.

Printed per data set: mean test macro F1 over the splits, the paired difference to LMCACV with
its standard error (SE = sd of the per-split differences / sqrt(splits)), the share of columns
kept, and CPU time per fit as a ratio to NCA measured on the same splits in the same run.

    python benchmarks/bench_lmca_public.py                   # 25 splits, <= 400 rows per set
    python benchmarks/bench_lmca_public.py --splits 5 --no-lmnn
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_lmca  # noqa: E402  (its LMNN venv and subprocess)

# (name, informative columns, class separation, positive share) of the planted-feature sets
PLANTED = (("planted i5 s1.0 p50", 5, 1.0, 0.50),
           ("planted i10 s1.5 p20", 10, 1.5, 0.20),
           ("planted i20 s2.0 p15", 20, 2.0, 0.15))
PLANTED_SHAPE = (400, 100)
METHODS = ("LMCACV", "NCA", "LMNN", "kNN", "L1-logistic+kNN")


def datasets(max_samples):
    """(name, X, y) of every data set, subsampled to at most `max_samples` rows (stratified)."""
    from sklearn.datasets import load_breast_cancer, load_digits, load_wine, make_classification
    from sklearn.model_selection import train_test_split

    found = [("breast_cancer", *load_breast_cancer(return_X_y=True)),
             ("wine", *load_wine(return_X_y=True)),
             ("digits", *load_digits(return_X_y=True))]
    for seed, (name, informative, separation, positive) in enumerate(PLANTED):
        X, y = make_classification(
            *PLANTED_SHAPE, n_informative=informative, n_redundant=0, n_repeated=0,
            class_sep=separation, weights=[1.0 - positive], flip_y=0.0, random_state=seed)
        found.append((name, X, y))
    out = []
    for name, X, y in found:
        if X.shape[0] > max_samples:
            X, _, y, _ = train_test_split(X, y, train_size=max_samples, stratify=y, random_state=0)
        # digits has constant pixels: drop columns constant in the whole set
        X = X[:, X.std(axis=0) > 0]
        out.append((name, X.astype(float), y))
    return out


def splits(X, y, n_splits):
    from sklearn.model_selection import StratifiedShuffleSplit
    from sklearn.preprocessing import StandardScaler

    for train, test in StratifiedShuffleSplit(n_splits, test_size=0.3, random_state=0).split(X, y):
        scaler = StandardScaler().fit(X[train])
        yield scaler.transform(X[train]), y[train], scaler.transform(X[test]), y[test]


def cpu_timed(function):
    start = time.process_time()
    result = function()
    return result, time.process_time() - start


def knn_macro_f1(Z_train, y_train, Z_test, y_test):
    from sklearn.metrics import f1_score
    from sklearn.neighbors import KNeighborsClassifier

    predicted = KNeighborsClassifier(n_neighbors=3).fit(Z_train, y_train).predict(Z_test)
    return float(f1_score(y_test, predicted, average="macro", zero_division=0.0))


def l1_selection_knn():
    from sklearn.feature_selection import SelectFromModel
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GridSearchCV, StratifiedKFold
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.pipeline import Pipeline

    pipeline = Pipeline([
        ("select", SelectFromModel(LogisticRegression(l1_ratio=1.0, solver="saga",
                                                      C=1.0, max_iter=2000, tol=1e-3,
                                                      random_state=0))),
        ("knn", KNeighborsClassifier(n_neighbors=3)),
    ])
    return GridSearchCV(pipeline, {"select__estimator__C": np.logspace(-2, 2, 5)},
                        scoring="f1_macro", cv=StratifiedKFold(3, shuffle=True, random_state=0))


def run_dataset(X, y, n_splits, lmnn):
    """Per method: per-split test macro F1, kept shares and CPU seconds."""
    from sklearn.metrics import f1_score
    from sklearn.neighbors import NeighborhoodComponentsAnalysis

    from affordlearn.learn import LMCA, LMCACV

    data = list(splits(X, y, n_splits))
    rows = {name: {"f1": [], "kept": [], "cpu": []} for name in (*METHODS, "LMCA")}
    for X_train, y_train, X_test, y_test in data:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cv, cpu = cpu_timed(lambda: LMCACV(random_state=0).fit(X_train, y_train))
            rows["LMCACV"]["f1"].append(float(f1_score(y_test, cv.predict(X_test),
                                                       average="macro", zero_division=0.0)))
            rows["LMCACV"]["kept"].append(cv.selected_features_.size / X.shape[1])
            rows["LMCACV"]["cpu"].append(cpu)
            lmca, cpu = cpu_timed(lambda: LMCA().fit(X_train, y_train))
            rows["LMCA"]["cpu"].append(cpu)
            rows["LMCA"]["kept"].append(lmca.selected_features_.size / X.shape[1])
            nca, cpu = cpu_timed(lambda: NeighborhoodComponentsAnalysis(
                n_components=3, random_state=0).fit(X_train, y_train))
            rows["NCA"]["f1"].append(knn_macro_f1(nca.transform(X_train), y_train,
                                                  nca.transform(X_test), y_test))
            rows["NCA"]["cpu"].append(cpu)
            rows["kNN"]["f1"].append(knn_macro_f1(X_train, y_train, X_test, y_test))
            search, cpu = cpu_timed(lambda: l1_selection_knn().fit(X_train, y_train))
            rows["L1-logistic+kNN"]["f1"].append(float(f1_score(
                y_test, search.predict(X_test), average="macro", zero_division=0.0)))
            kept = search.best_estimator_.named_steps["select"].get_support().mean()
            rows["L1-logistic+kNN"]["kept"].append(float(kept))
            rows["L1-logistic+kNN"]["cpu"].append(cpu)
    if lmnn:
        with tempfile.TemporaryDirectory(prefix="bench-lmca-public-") as folder:
            found, reason = bench_lmca.run_lmnn(data, Path(folder))
        if found is None:
            print(f"  LMNN skipped: {reason}")
        else:
            _, cpu_seconds, projections, _ = found
            for (Z_train, Z_test), (_, y_train, _, y_test) in zip(projections, data):
                rows["LMNN"]["f1"].append(knn_macro_f1(Z_train, y_train, Z_test, y_test))
            rows["LMNN"]["cpu"] = list(cpu_seconds)
    return rows


def report(name, X, rows, n_splits):
    base = np.asarray(rows["LMCACV"]["f1"])
    nca_cpu = float(np.mean(rows["NCA"]["cpu"]))
    print(f"\n### {name} (N = {X.shape[0]}, D = {X.shape[1]}, {n_splits} splits)\n")
    print("| method | macro F1 | minus LMCACV (SE) | columns kept | CPU per fit / NCA |")
    print("|---|---|---|---|---|")
    for method in (*METHODS, "LMCA"):
        row = rows[method]
        f1 = np.asarray(row["f1"])
        if method == "LMCA":
            f1_text, diff_text = "(time only)", ""
        elif f1.size == 0:
            print(f"| {method} | not run | | | |")
            continue
        else:
            f1_text = f"{f1.mean():.3f}"
            if method == "LMCACV":
                diff_text = ""
            else:
                diff = f1 - base
                diff_text = f"{diff.mean():+.3f} ({diff.std(ddof=1) / np.sqrt(diff.size):.3f})"
        kept = f"{100 * np.mean(row['kept']):.0f} %" if row["kept"] else "100 %"
        ratio = f"{np.mean(row['cpu']) / nca_cpu:.2f}" if row["cpu"] else ""
        print(f"| {method} | {f1_text} | {diff_text} | {kept} | {ratio} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--splits", type=int, default=25)
    parser.add_argument("--max-samples", type=int, default=400)
    parser.add_argument("--no-lmnn", action="store_true", help="skip metric-learn's LMNN")
    parser.add_argument("--only", nargs="*", help="data set names to run (default: all)")
    args = parser.parse_args()
    started = time.perf_counter()
    means = {method: [] for method in METHODS}
    for name, X, y in datasets(args.max_samples):
        if args.only and name not in args.only:
            continue
        rows = run_dataset(X, y, args.splits, lmnn=not args.no_lmnn)
        report(name, X, rows, args.splits)
        for method in METHODS:
            if rows[method]["f1"]:
                means[method].append(float(np.mean(rows[method]["f1"])))
    print("\n### mean macro F1 over data sets\n")
    for method in METHODS:
        if means[method]:
            print(f"- {method}: {np.mean(means[method]):.3f} ({len(means[method])} data sets)")
    print(f"\n{time.perf_counter() - started:.0f} s wall in all")


if __name__ == "__main__":
    main()
