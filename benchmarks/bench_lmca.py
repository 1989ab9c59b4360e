"""One LMCA-R fit against scikit-learn's NCA and metric-learn's LMNN (SPEC section 8).

Target: at N = 186 training points, D = 234, d = 3, k = 3, one LMCA fit takes at most 20 ms
(median, one core) and its 3-NN F1 on the held-out 30 % is at least that of both peers.

    python benchmarks/bench_lmca.py                  # latest outputs/features/*/features.npz
    python benchmarks/bench_lmca.py --generator      # the planted-features generator instead
    python benchmarks/bench_lmca.py --outputs DIR    # the latest DIR/features/*/features.npz
    python benchmarks/bench_lmca.py --no-band        # skip the per-affordance F1 section
    python benchmarks/bench_lmca.py --no-diagnose    # skip the sweep and objective comparison
    python benchmarks/bench_lmca.py --paper-splits 0 # skip the 25-split repeat of the F1 comparison
    python benchmarks/bench_lmca.py --band-splits 25 # the band section over 25 splits (~6 min)

Data: the latest features artifact (of synthetic captures, if any) with one affordance column
of its labels.csv (the one whose positive share is nearest 15 %), else a generator: 266 samples,
20 informative columns (two clusters per class, 15 % positives), 20 redundant linear mixtures of
them, 194 noise columns.
Five stratified 70/30 splits (seed 0); a StandardScaler is fitted on each training part.

Per split it times: LMCACV.fit with the grid and iteration budgets of conf/lmca/default.yaml
(what `train` runs), one cold LMCA fit at the chosen (c, lam) (what the refit runs),
NCA(n_components=3) and LMNN(n_components=3, k=3). Every method is scored the same way: 3-NN
(scikit-learn) in its projected space. With a features artifact, the F1 comparison is then
repeated on every affordance with 10-20 % positives (LMCACV, NCA, LMNN; 5 splits each), so the
verdict on "about 15 % positives" can be read per affordance and on average.

The F1 comparison of the main table is then repeated over the paper's 25 splits (the first 5 are
the table's), with the paired difference per split and its standard error: over 5 splits with
~12 test positives each, F1 moves by about 0.1 from split to split.

The gap diagnosis (skip with --no-diagnose) says whether an F1 gap to LMNN is the objective's or
the solver's: the test F1 of one fit at every (c, lam) of a 7 x 6 grid around train's, and per
split the objective E of LMCA-R's solution against E at LMNN's map (at its best scale) and at a
fit started from that map.

metric-learn 0.7.0 is broken on scikit-learn >= 1.8, so LMNN runs in a throwaway venv
(/tmp/bench-metric-learn-venv, created if absent: metric-learn 0.7.0, scikit-learn 1.7.2) in a
subprocess, exchanging .npy files.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
VENV = Path("/tmp/bench-metric-learn-venv")
LMNN_TIMEOUT_S = 3600
VENV_PACKAGES = ["metric-learn==0.7.0", "scikit-learn==1.7.2", "numpy"]
N_SPLITS = 5
# The paper's protocol (SPEC section 5): the F1 comparison is repeated over this many splits.
PAPER_SPLITS = 25
TARGET_SECONDS = 0.020
# "about 15 % positives": every affordance in this band is compared as well, so
# that the F1 verdict does not rest on one column of labels and 5 splits.
BAND = (0.10, 0.20)
# The wide grid of the gap diagnosis (train's grid is 2 x 4 inside it).
SWEEP_CS = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0)
SWEEP_LAMS = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0)
# An affordance needs this many positives for 5 stratified splits to hold a few in each test part.
MIN_POSITIVES = 12

LMNN_SCRIPT = r"""
import json, sys, time, warnings
from pathlib import Path
import numpy as np
import sklearn
from metric_learn import LMNN
folder = Path(sys.argv[1])
times, cpu_times = [], []
for split in range(int(sys.argv[2])):
    X_train = np.load(folder / f"X_train_{split}.npy")
    y_train = np.load(folder / f"y_train_{split}.npy")
    X_test = np.load(folder / f"X_test_{split}.npy")
    lmnn = LMNN(n_components=3, n_neighbors=3, random_state=0)
    start, cpu = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lmnn.fit(X_train, y_train)
    times.append(time.perf_counter() - start)
    cpu_times.append(time.process_time() - cpu)
    np.save(folder / f"Z_train_{split}.npy", lmnn.transform(X_train))
    np.save(folder / f"Z_test_{split}.npy", lmnn.transform(X_test))
    np.save(folder / f"L_{split}.npy", lmnn.components_)
report = {"seconds": times, "cpu": cpu_times, "sklearn": sklearn.__version__}
(folder / "lmnn.json").write_text(json.dumps(report))
"""


def from_synthetic_captures(path: Path) -> bool:
    """Whether the features artifact holding `path` was extracted from a synth dataset (the
    dataset its manifest's segment input names), as train's input is; transfer's real
    captures are not (their features name the synthetic artifact only as their models)."""
    import json

    try:
        segment = json.loads((path.parent / "manifest.json").read_text())["inputs"]["segment"]
        return str(segment["dataset"]).startswith("synth ")
    except (OSError, ValueError, KeyError, TypeError):
        return False


def latest_features(outputs: Path):
    """(X, labels, path) of the latest features artifact with labels under `outputs`, or None.

    Artifacts extracted from synthetic captures come first: a `make paper-tables` root also
    holds the features of transfer's real captures, written after the synthetic ones.
    """
    candidates = sorted(
        (p for p in (outputs / "features").glob("*/features.npz")
         if (p.parent / "labels.csv").is_file()),
        key=lambda p: (from_synthetic_captures(p), p.stat().st_mtime),
    )
    if not candidates:
        return None
    import pandas as pd

    path = candidates[-1]
    with np.load(path, allow_pickle=False) as data:
        X, captures = data["X"], data["captures"]
    labels = pd.read_csv(path.parent / "labels.csv").set_index("capture").loc[captures]
    affordances = [c for c in labels.columns if c not in ("object", "category", "material")]
    return X, labels[affordances], path


def band_affordances(labels, low=BAND[0], high=BAND[1]):
    """Affordances whose positive share lies in [low, high] (the issue's 'about 15 %')."""
    shares = labels.mean()
    return [name for name in labels.columns
            if low <= shares[name] <= high and labels[name].sum() >= MIN_POSITIVES]


def load_data(found):
    """(X, y, description): one affordance of `found` (see latest_features), else the generator."""
    if found is not None:
        X, labels, path = found
        shares = labels.mean()
        usable = shares[(labels.sum() >= MIN_POSITIVES) & (shares < 0.5)]
        if len(usable):
            name = (usable - 0.15).abs().idxmin()
            y = labels[name].to_numpy().astype(int)
            return X, y, f"{path} affordance={name} ({y.sum()}/{y.size} positive)"
    from sklearn.datasets import make_classification

    X, y = make_classification(
        n_samples=266, n_features=234, n_informative=20, n_redundant=20, n_repeated=0,
        n_clusters_per_class=2, weights=[0.85], class_sep=1.5, flip_y=0.01, random_state=0,
    )
    return X, y, f"generator: 266 x 234, 20 informative + 20 redundant, {y.sum()} positive"


def lmca_train_config() -> dict:
    """The grid and iteration budgets `train` uses: LMCACV's defaults (its `lmca` config group)."""
    from affordlearn.stages._common import lmca_config_defaults

    conf = lmca_config_defaults()
    return {"cs": [float(c) for c in conf["cs"]],
            "lams": None if conf["lams"] is None else [float(v) for v in conf["lams"]],
            "n_lams": int(conf["n_lams"]), "eps": float(conf["eps"]),
            "max_iter": int(conf["max_iter"]), "cv_max_iter": int(conf["cv_max_iter"]),
            "tol": float(conf["tol"])}


def splits(X, y, n_splits=N_SPLITS):
    """Stratified 70/30 splits (seed 0), standardised on the training part.

    StratifiedShuffleSplit draws the splits in turn from one seeded generator, so
    the first `N_SPLITS` of a longer run are the splits of the main table.
    """
    from sklearn.model_selection import StratifiedShuffleSplit
    from sklearn.preprocessing import StandardScaler

    splitter = StratifiedShuffleSplit(n_splits=n_splits, test_size=0.3, random_state=0)
    for train, test in splitter.split(X, y):
        scaler = StandardScaler().fit(X[train])
        yield scaler.transform(X[train]), y[train], scaler.transform(X[test]), y[test]


def knn_f1(Z_train, y_train, Z_test, y_test):
    from sklearn.metrics import f1_score
    from sklearn.neighbors import KNeighborsClassifier

    knn = KNeighborsClassifier(n_neighbors=3).fit(Z_train, y_train)
    return float(f1_score(y_test, knn.predict(Z_test), zero_division=0.0))


def timed(function):
    start = time.perf_counter()
    cpu = time.process_time()
    result = function()
    return result, time.perf_counter() - start, time.process_time() - cpu


def ensure_venv() -> tuple[Path | None, str]:
    """The metric-learn venv's python, creating the venv if needed; (None, reason) on failure."""
    python = VENV / "bin" / "python"
    check = [str(python), "-c", "import metric_learn, sklearn; print(sklearn.__version__)"]
    if python.exists():
        done = subprocess.run(check, capture_output=True, text=True)
        if done.returncode == 0 and done.stdout.strip() == "1.7.2":
            return python, ""
    try:
        subprocess.run([sys.executable, "-m", "venv", "--clear", str(VENV)], check=True,
                       capture_output=True, text=True, timeout=300)
        subprocess.run([str(python), "-m", "pip", "install", "-q", *VENV_PACKAGES], check=True,
                       capture_output=True, text=True, timeout=900)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as error:
        detail = getattr(error, "stderr", "") or str(error)
        lines = [line for line in str(detail).strip().splitlines() if line.strip()]
        return None, f"could not set up {VENV}: {lines[-1] if lines else error}"
    done = subprocess.run(check, capture_output=True, text=True)
    if done.returncode != 0 or done.stdout.strip() != "1.7.2":
        return None, f"{VENV} has no working metric-learn on scikit-learn 1.7.2"
    return python, ""


def run_lmnn(data, folder: Path):
    """(seconds, cpu seconds, [(Z_train, Z_test)], [L]) of LMNN per split, or (None, reason)."""
    python, reason = ensure_venv()
    if python is None:
        return None, reason
    for split, (X_train, y_train, X_test, _) in enumerate(data):
        np.save(folder / f"X_train_{split}.npy", X_train)
        np.save(folder / f"y_train_{split}.npy", y_train)
        np.save(folder / f"X_test_{split}.npy", X_test)
    script = folder / "run_lmnn.py"
    script.write_text(LMNN_SCRIPT)
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    try:
        done = subprocess.run([str(python), str(script), str(folder), str(len(data))],
                              capture_output=True, text=True, env=env, timeout=LMNN_TIMEOUT_S)
    except subprocess.TimeoutExpired:  # a row of its own, not the end of the benchmark's other rows
        return None, f"LMNN took more than {LMNN_TIMEOUT_S} s for {len(data)} splits (timed out)"
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        return None, f"LMNN subprocess failed: {lines[-1] if lines else done.returncode}"
    report = json.loads((folder / "lmnn.json").read_text())
    projections = [
        (np.load(folder / f"Z_train_{s}.npy"), np.load(folder / f"Z_test_{s}.npy"))
        for s in range(len(data))
    ]
    components = [np.load(folder / f"L_{s}.npy") for s in range(len(data))]
    return (report["seconds"], report["cpu"], projections, components), ""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generator", action="store_true", help="ignore features artifacts")
    parser.add_argument("--outputs", type=Path, default=REPO / "outputs",
                        help="outputs root holding the features artifact (default: ./outputs)")
    parser.add_argument("--no-band", action="store_true",
                        help=f"skip the F1 comparison over every affordance with "
                             f"{BAND[0] * 100:.0f}%%-{BAND[1] * 100:.0f}%% positives")  # %% for argparse
    parser.add_argument("--paper-splits", type=int, default=PAPER_SPLITS,
                        help=f"repeat the F1 comparison over this many splits, paired "
                             f"(default {PAPER_SPLITS}, the paper's protocol; <= {N_SPLITS} skips)")
    parser.add_argument("--band-splits", type=int, default=N_SPLITS,
                        help=f"splits per affordance of the band section (default {N_SPLITS})")
    parser.add_argument("--no-diagnose", action="store_true",
                        help="skip the fixed-(c, lam) sweep and the objective comparison with LMNN")
    args = parser.parse_args()

    from sklearn.neighbors import NeighborhoodComponentsAnalysis
    from threadpoolctl import threadpool_limits

    from affordlearn.learn import LMCACV, LMCAClassifier

    found = None if args.generator else latest_features(args.outputs)
    X, y, description = load_data(found)
    train_grid = lmca_train_config()
    print(f"LMCACV grid (train's lmca defaults): cs={train_grid['cs']} lams={train_grid['lams']} "
          f"n_lams={train_grid['n_lams']} eps={train_grid['eps']} max_iter={train_grid['max_iter']} cv_max_iter={train_grid['cv_max_iter']}")
    data = list(splits(X, y))
    print(f"data: {description}")
    print(f"splits: {N_SPLITS} stratified 70/30, N_train = {data[0][0].shape[0]}, "
          f"D = {X.shape[1]}, d = 3, k = 3; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores")

    # The first fit compiles (or loads) the numba kernels: not a fit time.
    _, compile_wall, _ = timed(lambda: LMCAClassifier().fit(data[0][0], data[0][1]))
    print(f"LMCA first call (numba compile or cache load): {compile_wall:.2f} s")

    rows = {name: {"wall": [], "cpu": [], "f1": []} for name in ("LMCA", "LMCACV", "NCA", "LMNN")}
    chosen = []
    with threadpool_limits(1):
        for X_train, y_train, X_test, y_test in data:
            cv, wall, cpu = timed(lambda: LMCACV(random_state=0, **train_grid).fit(X_train, y_train))
            rows["LMCACV"]["wall"].append(wall)
            rows["LMCACV"]["cpu"].append(cpu)
            L = cv.components_
            rows["LMCACV"]["f1"].append(knn_f1(X_train @ L.T, y_train, X_test @ L.T, y_test))
            chosen.append((cv.best_c_, cv.best_lam_, cv.selected_features_.size / X.shape[1]))

            lmca = LMCAClassifier(c=cv.best_c_, lam=cv.best_lam_, max_iter=train_grid["max_iter"],
                                  tol=train_grid["tol"])
            best = min((timed(lambda: lmca.fit(X_train, y_train)) for _ in range(3)),
                       key=lambda result: result[1])
            rows["LMCA"]["wall"].append(best[1])
            rows["LMCA"]["cpu"].append(best[2])
            L = lmca.components_
            rows["LMCA"]["f1"].append(knn_f1(X_train @ L.T, y_train, X_test @ L.T, y_test))

            nca = NeighborhoodComponentsAnalysis(n_components=3, random_state=0)
            _, wall, cpu = timed(lambda: nca.fit(X_train, y_train))
            rows["NCA"]["wall"].append(wall)
            rows["NCA"]["cpu"].append(cpu)
            rows["NCA"]["f1"].append(
                knn_f1(nca.transform(X_train), y_train, nca.transform(X_test), y_test))

    with tempfile.TemporaryDirectory(prefix="bench-lmca-") as folder:
        lmnn, reason = run_lmnn(data, Path(folder))
    if lmnn is not None:
        seconds, cpu_seconds, projections, lmnn_components = lmnn
        rows["LMNN"]["wall"] = seconds
        rows["LMNN"]["cpu"] = cpu_seconds
        for (Z_train, Z_test), (_, y_train, _, y_test) in zip(projections, data):
            rows["LMNN"]["f1"].append(knn_f1(Z_train, y_train, Z_test, y_test))

    lmca_time = float(np.median(rows["LMCA"]["wall"]))
    lmca_cpu = float(np.median(rows["LMCA"]["cpu"]))
    print()
    print("times: median over splits; 'x LMCA' = ratio to one LMCA fit (wall, and cpu time,")
    print("which is the fairer figure when other jobs share the cores)")
    print(f"{'method':<48} {'median s/fit':>12} {'cpu s/fit':>10} {'x LMCA':>7} {'cpu x':>6} "
          f"{'median F1':>10} {'mean F1':>8}")
    labels = {
        "LMCA": "LMCA-R, one cold fit at the CV-chosen (c, lam)",
        "LMCACV": f"LMCACV.fit (train's grid {len(train_grid['cs'])} x {train_grid['n_lams']}, 5-fold, refit)",
        "NCA": "sklearn NeighborhoodComponentsAnalysis(d=3)",
        "LMNN": "metric-learn LMNN(d=3, k=3), sklearn 1.7.2",
    }
    for name, row in rows.items():
        if not row["f1"]:
            continue
        wall = float(np.median(row["wall"]))
        cpu = float(np.median(row["cpu"])) if row["cpu"] else float("nan")
        print(f"{labels[name]:<48} {wall:>12.4f} {cpu:>10.4f} {wall / lmca_time:>7.1f} "
              f"{cpu / lmca_cpu:>6.1f} {np.median(row['f1']):>10.3f} {np.mean(row['f1']):>8.3f}")
    if lmnn is None:
        print(f"LMNN: not run: {reason}")
    print()
    print("chosen (c, lam, fraction of columns kept) per split: "
          + ", ".join(f"({c:g}, {lam:g}, {kept:.2f})" for c, lam, kept in chosen))
    print(f"per-split F1  LMCA {np.round(rows['LMCA']['f1'], 3).tolist()}  "
          f"NCA {np.round(rows['NCA']['f1'], 3).tolist()}  "
          f"LMNN {np.round(rows['LMNN']['f1'], 3).tolist() if rows['LMNN']['f1'] else '-'}")
    verdict = "met" if lmca_time <= TARGET_SECONDS else "NOT met"
    print(f"target one LMCA fit <= {TARGET_SECONDS * 1e3:.0f} ms: {verdict} "
          f"({lmca_time * 1e3:.1f} ms wall, {np.median(rows['LMCA']['cpu']) * 1e3:.1f} ms cpu)")
    peers = [name for name in ("NCA", "LMNN") if rows[name]["f1"]]
    lmca_f1 = float(np.median(rows["LMCA"]["f1"]))
    beaten = [name for name in peers if np.median(rows[name]["f1"]) > lmca_f1]
    print(f"target F1 >= peers ({', '.join(peers)}): "
          f"{'met' if not beaten else 'NOT met, below ' + ', '.join(beaten)}")
    if lmnn is not None and not args.no_diagnose:
        diagnose_gap(data, lmnn_components, np.mean(rows["LMNN"]["f1"]), train_grid, chosen)
    if args.paper_splits > N_SPLITS and lmnn is not None:
        # LMCACV is what peer_f1 calls LMCA
        table_f1 = {"LMCA": rows["LMCACV"]["f1"], "NCA": rows["NCA"]["f1"],
                    "LMNN": rows["LMNN"]["f1"]}
        compare_paper_splits(X, y, train_grid, args.paper_splits, table_f1)
    if found is not None and not args.no_band:
        compare_band(*found[:2], train_grid, args.band_splits)


def objective_on(X_train, y_train, n_neighbors=3):
    """E(L, c, lam) on a training part: :func:`affordlearn.learn.lmca_objective` with the
    target neighbours found once (its ``problem``), not again for every map scored."""
    from affordlearn.learn import lmca_objective
    from affordlearn.learn._objective import TripletProblem

    order = np.argsort(y_train, kind="stable")
    X_sorted, y_sorted = X_train[order], y_train[order]
    problem = TripletProblem(X_sorted, y_sorted, n_neighbors)
    return lambda L, c, lam: lmca_objective(X_sorted, y_sorted, L, c=c, lam=lam,
                                            n_neighbors=n_neighbors, problem=problem)[0]


def diagnose_gap(data, lmnn_components, lmnn_f1, train_grid, chosen):
    """Is an F1 gap to LMNN the objective's or the optimiser's?

    First the test F1 of one fit at every fixed (c, lam) of a wide grid: if no pair
    reaches LMNN, no choice of grid or selection rule can. Then, per split at the
    CV-chosen pair, the objective E of LMCA-R's solution against E at LMNN's map
    (at its best scale: E depends on the scale, LMNN's 3-NN predictions do not), and the test F1
    of LMCA-R started from that scaled map. If LMNN's map has the higher E and a
    fit started from it ends where LMCA-R's own fits end, the solver is not stuck
    in a worse minimum: LMNN optimises a different objective, and that one scores
    better here.
    """
    from threadpoolctl import threadpool_limits

    from affordlearn.learn import LMCAClassifier

    budget = {"max_iter": train_grid["max_iter"], "tol": train_grid["tol"]}
    print()
    print(f"fixed (c, lam): mean test F1 of one fit over the {len(data)} splits "
          f"(LMNN {lmnn_f1:.3f}); fraction of columns kept in brackets")
    print(f"{'c / lam':>8} " + " ".join(f"{lam:>12g}" for lam in SWEEP_LAMS))
    best = (-1.0, None)
    with threadpool_limits(1):
        for c in SWEEP_CS:
            cells = []
            for lam in SWEEP_LAMS:
                f1, kept = [], []
                for X_train, y_train, X_test, y_test in data:
                    lmca = LMCAClassifier(c=c, lam=lam, **budget).fit(X_train, y_train)
                    L = lmca.components_
                    f1.append(knn_f1(X_train @ L.T, y_train, X_test @ L.T, y_test))
                    kept.append(lmca.selected_features_.size / L.shape[1])
                cells.append(f"{np.mean(f1):.3f} ({np.mean(kept):.2f})")
                best = max(best, (float(np.mean(f1)), (c, lam)))
            print(f"{c:>8g} " + " ".join(f"{cell:>12}" for cell in cells))
        print(f"best fixed pair (c={best[1][0]:g}, lam={best[1][1]:g}): F1 {best[0]:.3f}, "
              f"{'above' if best[0] >= lmnn_f1 else 'below'} LMNN's {lmnn_f1:.3f}")
        print()
        print("objective E at the CV-chosen (c, lam): LMCA-R's solution, LMNN's map at its best "
              "scale, and LMCA-R started from that map (test F1 in brackets)")
        scales = np.logspace(-1.0, 1.0, 41)
        for split, ((X_train, y_train, X_test, y_test), L_lmnn, (c, lam, _)) in enumerate(
                zip(data, lmnn_components, chosen)):
            objective = objective_on(X_train, y_train)
            own = LMCAClassifier(c=c, lam=lam, **budget).fit(X_train, y_train).components_
            values = [objective(s * L_lmnn, c, lam) for s in scales]
            scale = scales[int(np.argmin(values))]
            warm = LMCAClassifier(c=c, lam=lam, init=scale * L_lmnn, **budget)
            warm = warm.fit(X_train, y_train).components_
            energy = {"own": objective(own, c, lam), "lmnn": min(values),
                      "warm": objective(warm, c, lam)}
            f1 = {name: knn_f1(X_train @ L.T, y_train, X_test @ L.T, y_test)
                  for name, L in (("own", own), ("lmnn", L_lmnn), ("warm", warm))}
            print(f"split {split} (c={c:g}, lam={lam:g}): LMCA-R {energy['own']:8.1f} "
                  f"({f1['own']:.3f})  LMNN x{scale:.2f} {energy['lmnn']:8.1f} ({f1['lmnn']:.3f})  "
                  f"LMCA-R from LMNN {energy['warm']:8.1f} ({f1['warm']:.3f})")


def peer_f1(data, train_grid):
    """Test F1 per split of LMCACV (train's grid), NCA and LMNN.

    Returns ({method: [F1 per split]}, "") or (None, reason) when LMNN cannot run.
    """
    from sklearn.neighbors import NeighborhoodComponentsAnalysis
    from threadpoolctl import threadpool_limits

    from affordlearn.learn import LMCACV

    f1 = {"LMCA": [], "NCA": [], "LMNN": []}
    with threadpool_limits(1):
        for X_train, y_train, X_test, y_test in data:
            L = LMCACV(random_state=0, **train_grid).fit(X_train, y_train).components_
            f1["LMCA"].append(knn_f1(X_train @ L.T, y_train, X_test @ L.T, y_test))
            nca = NeighborhoodComponentsAnalysis(n_components=3, random_state=0)
            nca.fit(X_train, y_train)
            f1["NCA"].append(knn_f1(nca.transform(X_train), y_train, nca.transform(X_test), y_test))
    with tempfile.TemporaryDirectory(prefix="bench-lmca-") as folder:
        lmnn, reason = run_lmnn(data, Path(folder))
    if lmnn is None:
        return None, reason
    for (Z_train, Z_test), (_, y_train, _, y_test) in zip(lmnn[2], data):
        f1["LMNN"].append(knn_f1(Z_train, y_train, Z_test, y_test))
    return f1, ""


def compare_band(X, labels, train_grid, n_splits):
    """Mean test F1 of LMCACV (train's grid), NCA and LMNN on every affordance in BAND."""
    names = band_affordances(labels)
    print()
    print(f"F1 on every affordance with {BAND[0]:.0%}-{BAND[1]:.0%} positives "
          f"({n_splits} splits each, mean test F1; LMCA = LMCACV with train's grid):")
    print(f"{'affordance':<16} {'positives':>9} {'LMCA':>6} {'NCA':>6} {'LMNN':>6}  verdict")
    means = {"LMCA": [], "NCA": [], "LMNN": []}
    for name in names:
        y = labels[name].to_numpy().astype(int)
        f1, reason = peer_f1(list(splits(X, y, n_splits)), train_grid)
        if f1 is None:
            print(f"LMNN: not run: {reason}")
            return
        row = {method: float(np.mean(values)) for method, values in f1.items()}
        for method, value in row.items():
            means[method].append(value)
        below = [peer for peer in ("NCA", "LMNN") if row[peer] > row["LMCA"]]
        print(f"{name:<16} {y.sum():>4}/{y.size:<4} {row['LMCA']:>6.3f} {row['NCA']:>6.3f} "
              f"{row['LMNN']:>6.3f}  {'>= both' if not below else 'below ' + ', '.join(below)}")
    if names:
        overall = {method: float(np.mean(values)) for method, values in means.items()}
        below = [peer for peer in ("NCA", "LMNN") if overall[peer] > overall["LMCA"]]
        print(f"{'mean':<16} {'':>9} {overall['LMCA']:>6.3f} {overall['NCA']:>6.3f} "
              f"{overall['LMNN']:>6.3f}  {'>= both' if not below else 'below ' + ', '.join(below)}")


def compare_paper_splits(X, y, train_grid, n_splits, table_f1):
    """The F1 comparison of the main table over the paper's number of splits, paired.

    Test F1 over 5 splits of ~12 test positives moves by about 0.1 from split to
    split, so a gap of a few hundredths between methods is within the noise. Over
    more splits, the paired difference per split and its standard error say whether
    a gap is the method's. The first `N_SPLITS` splits are the main table's, so
    their F1 (`table_f1`: LMCA = LMCACV, NCA, LMNN) is taken from it, not refitted.
    """
    rest, reason = peer_f1(list(splits(X, y, n_splits))[N_SPLITS:], train_grid)
    print()
    if rest is None:
        print(f"{n_splits}-split comparison: LMNN not run: {reason}")
        return
    f1 = {method: list(table_f1[method]) + rest[method] for method in rest}
    print(f"the same F1 comparison over {n_splits} splits (the first {N_SPLITS} are the table's): "
          + ", ".join(f"{method} {np.mean(values):.3f}" for method, values in f1.items()))
    for peer in ("NCA", "LMNN"):
        diff = np.asarray(f1["LMCA"]) - np.asarray(f1[peer])
        error = diff.std(ddof=1) / np.sqrt(diff.size)
        verdict = ">=" if diff.mean() >= 0 else "below"
        higher, tied = int((diff > 0).sum()), int((diff == 0).sum())
        print(f"  LMCA - {peer}: {diff.mean():+.3f} +- {error:.3f} (paired mean +- standard error; "
              f"LMCA {verdict} {peer}; higher on {higher} of {diff.size} splits, tied on {tied})")


if __name__ == "__main__":
    main()
