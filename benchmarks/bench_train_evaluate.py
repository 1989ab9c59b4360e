"""Wall time of the full `train` (23 affordances x 25 splits x the default CV grid) + `evaluate`.

Target (issue 6): both together <= 10 min on 2 cores on the default synthetic dataset.

    python benchmarks/bench_train_evaluate.py                 # latest features artifact in outputs/
    python benchmarks/bench_train_evaluate.py --standin       # a stand-in of the paper's size
    python benchmarks/bench_train_evaluate.py --ablation      # evaluate ablation=true too

With no features artifact under ``--outputs`` (or with ``--standin``) it writes a stand-in features
artifact into a temporary folder: 266 captures of 100 objects, 234 columns, the 23 affordances
with the paper's positive counts, each carried by a few columns. It prints the stage times and
the per-fit figures from the manifests.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def standin_features(outputs: Path, seed: int = 0):
    from affordlearn import artifacts
    from affordlearn.evaluation.paper import PAPER_TABLE1

    rng = np.random.default_rng(seed)
    n_objects, D = 100, 234
    views = np.full(n_objects, 2)
    views[rng.choice(n_objects, 66, replace=False)] = 3  # 266 captures
    objects = np.repeat(np.arange(n_objects), views)
    base = rng.normal(size=(n_objects, D))
    labels = {"capture": [f"Obj{o:03d}{v:03d}" for o, n in enumerate(views) for v in range(1, n + 1)],
              "object": [f"Obj{o:03d}" for o in objects]}
    for index, (affordance, (n_pos, _, _, _)) in enumerate(PAPER_TABLE1.items()):
        positive_objects = rng.choice(n_objects, max(2, int(round(n_pos / 2.66))), replace=False)
        y_obj = np.isin(np.arange(n_objects), positive_objects)
        base[np.ix_(y_obj, [index * 3 % D, (index * 3 + 1) % D])] += 1.5
        labels[affordance] = y_obj[objects].astype(int)
    X = base[objects] + 0.3 * rng.normal(size=(objects.size, D))
    frame = pd.DataFrame(labels)

    def build(out):
        np.savez(out.dir / "features.npz", X=X, captures=frame["capture"].to_numpy().astype(str),
                 columns=np.array([f"c[{i}]" for i in range(D)]))
        frame.to_csv(out.dir / "labels.csv", index=False)
        np.savez(out.dir / "cnn.npz", E=(X[:, :128] @ rng.normal(size=(128, 256))).astype(np.float32),
                 captures=frame["capture"].to_numpy().astype(str))

    cfg = {"outputs_root": str(outputs), "force": False}
    return artifacts.produce(cfg, "features", config={"standin": "bench_train_evaluate", "seed": seed}, build=build)


def compose(stage, overrides):
    from hydra import compose as hydra_compose, initialize_config_dir

    from affordlearn.stages._common import CONF_DIR

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return hydra_compose(stage, overrides=overrides)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outputs", default="outputs")
    parser.add_argument("--standin", action="store_true")
    parser.add_argument("--ablation", action="store_true")
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for train, e.g. split.n_splits=5")
    args = parser.parse_args()

    from affordlearn import artifacts
    from affordlearn.logs import setup_logging
    from affordlearn.stages import evaluate, train

    setup_logging()
    tmp = None
    outputs = Path(args.outputs)
    features = None if args.standin else artifacts.find_latest(outputs, "features")
    if features is None:
        tmp = tempfile.TemporaryDirectory(prefix="bench_train_evaluate-")
        outputs = Path(tmp.name)
        features = standin_features(outputs)
        source = "stand-in features (266 x 234, paper's positive counts)"
    else:
        source = f"features artifact {features.path}"
    common = [f"outputs_root={outputs}", f"n_jobs={args.n_jobs}", "force=true", f"++inputs.features={features.key}"]
    t0 = time.perf_counter()
    trained = train.run(compose("train", common + list(args.overrides)))
    t1 = time.perf_counter()
    ev_overrides = [f"outputs_root={outputs}", f"n_jobs={args.n_jobs}", "force=true", f"++inputs.train={trained.key}"]
    if args.ablation:
        ev_overrides.append("ablation=true")
    evaluated = evaluate.run(compose("evaluate", ev_overrides))
    t2 = time.perf_counter()

    counts = trained.manifest["counts"]
    train_t = trained.manifest["notes"]["timing_seconds"]
    eval_t = evaluated.manifest["notes"]["timing_seconds"]
    print(f"data: {source}")
    print(f"train: {counts['affordances']} affordances x {counts['splits']} splits, {counts['fits']} LMCACV fits "
          f"({counts['cv_grid']} grid points x {counts['cv_folds']} folds each): {t1 - t0:.1f} s "
          f"(mean {train_t['per_fit_mean']:.3f} s per LMCACV job, {args.n_jobs} workers)")
    print(f"evaluate: baselines {eval_t['baselines']:.1f} s, ablation {eval_t['ablation']:.1f} s, total {t2 - t1:.1f} s")
    cpu_train = train_t["cpu_in_jobs"]
    cpu_eval = sum(eval_t["cpu_in_jobs_by_method"].values())
    print(f"CPU seconds inside the jobs: train {cpu_train:.0f}, evaluate baselines {cpu_eval:.0f} "
          f"({eval_t['cpu_in_jobs_by_method']}); on 2 otherwise idle cores that is about "
          f"{(cpu_train + cpu_eval) / 2:.0f} s of wall time")
    load = os.getloadavg()[0]
    print(f"train + evaluate: {t2 - t0:.1f} s wall (target <= 600 s on 2 cores; load average now {load:.1f})")
    print((evaluated.path / "table1.md").read_text())
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
