"""Determinism: does every stage give the same bytes under different ``n_jobs`` and checkouts?

Runs the pipeline twice, once with ``n_jobs=1`` and once with ``n_jobs=2``, each into its own
outputs folder, and states per stage whether the two artifacts are byte-identical (every file the
manifest lists, except the manifest itself, the stage's log and Hydra's record, which hold times
and paths). The outputs folder's own path, which some files name (``dataset.json``, the report's
provenance), is replaced by ``<outputs>`` before comparing.

With ``--clones`` each run happens in its own fresh ``git clone`` of this checkout's HEAD, in
different folders: its own source files, ``__pycache__`` and numba cache (so each run compiles
its kernels afresh). With ``--reference ROOT`` only the ``n_jobs=1`` run is made and each of its
artifacts is compared with the artifact of the same key under ``ROOT`` (e.g. the outputs of the
run that ``paper-tables.lock.json`` names, made with ``n_jobs=2`` in another folder). ``--full``
runs the paper's configuration: the default synthetic dataset, 25 splits, every affordance and the
ablation (``make paper-tables`` without transfer).

    python benchmarks/bench_determinism.py                     # 16 objects, 40 captures, rolling
    python benchmarks/bench_determinism.py --objects 30 --captures 80 --affordance containing
    python benchmarks/bench_determinism.py --clones            # small, in two fresh clones
    python benchmarks/bench_determinism.py --full --clones --reference ../wt/outputs   # ~35 min

Prints one line per stage, the two keys (equal keys: same config, inputs and code) and the run
times as a ratio of the n_jobs=2 run to the n_jobs=1 run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
STAGES = ("synth", "extract", "train", "evaluate", "select", "associate", "project", "report")
ARTIFACT_STAGES = ("synth", "ingest", "segment", "features", "train", "evaluate", "select", "associate", "project",
                   "report")
SKIP = ("manifest.json", ".hydra/")
MODEL = Path("models") / "mobilenetv2-12-int8.onnx"


def stage_overrides(args) -> dict[str, list[str]]:
    """Per-stage command-line overrides: the small default pipeline, or the paper's with ``--full``."""
    if args.full:
        return {"evaluate": ["ablation=true"]}
    return {
        "synth": [f"synth.n_objects={args.objects}", f"synth.n_captures={args.captures}"],
        "train": [f"+affordance={args.affordance}", f"split.n_splits={args.splits}"],
        "evaluate": [],  # evaluate scores the train artifact's splits; it has no split key of its own
    }


def fresh_clone(folder: Path) -> Path:
    """A ``git clone`` of HEAD into ``folder``, with the CNN model (never committed) beside it."""
    subprocess.run(["git", "clone", "--quiet", str(REPO), str(folder)], check=True)
    if (REPO / MODEL).is_file():
        (folder / MODEL).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / MODEL, folder / MODEL)
    return folder


def run_pipeline(checkout: Path, outputs: Path, n_jobs: int, args) -> float:
    """Every stage in ``checkout`` (its own sources first on the path) with ``n_jobs``; wall seconds."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "PYTHONPATH": str(checkout)}
    where = subprocess.run([sys.executable, "-c", "import affordlearn; print(affordlearn.__file__)"],
                           cwd=checkout, env=env, capture_output=True, text=True, check=True).stdout.strip()
    print(f"n_jobs={n_jobs}: affordlearn from {Path(where).parent}", flush=True)
    common = [f"outputs_root={outputs}", f"n_jobs={n_jobs}"]
    per_stage = stage_overrides(args)
    started = time.perf_counter()
    for stage in STAGES:
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "affordlearn", stage, *common, *per_stage.get(stage, [])],
                              cwd=checkout, env=env, capture_output=True, text=True)
        if done.returncode != 0:  # the stages after it are not run; the comparison says "missing"
            print(f"{stage} (n_jobs={n_jobs}) failed: {' '.join(done.stderr.strip().splitlines()[-1:])}")
            break
        print(f"  {stage} (n_jobs={n_jobs}): {time.perf_counter() - t0:.0f} s", flush=True)
    return time.perf_counter() - started


def artifacts_of(outputs: Path, stage: str) -> dict:
    from affordlearn import artifacts

    return {a.key: a for a in artifacts.complete_artifacts(outputs, stage, purpose=True)}


def differing_files(a, a_root: Path, b, b_root: Path) -> list[str]:
    differing = []
    for name in sorted(set(a.manifest["files"]) | set(b.manifest["files"])):
        if name.startswith(SKIP) or name.endswith(".log"):
            continue
        pa, pb = a.path / name, b.path / name
        if not (pa.is_file() and pb.is_file()):
            differing.append(f"{name} (only one)")
            continue
        da = pa.read_bytes().replace(str(a_root).encode(), b"<outputs>")
        db = pb.read_bytes().replace(str(b_root).encode(), b"<outputs>")
        if da != db:
            differing.append(name)
    return differing


def compare(a_root: Path, b_root: Path, stage: str) -> list[tuple[str, str, list[str]]]:
    """One row per artifact of ``stage`` in ``a_root``: its key, the peer's key and the differing files.

    The peer is the artifact of the same key in ``b_root`` (same config, inputs and code), else
    ``b_root``'s only artifact of the stage when ``a_root`` has only one too.
    """
    ours, theirs = artifacts_of(a_root, stage), artifacts_of(b_root, stage)
    if not ours:
        return [("-", "-", ["missing"])]
    rows = []
    for key, a in sorted(ours.items()):
        b = theirs.get(key)
        if b is None and len(ours) == 1 and len(theirs) == 1:
            b = next(iter(theirs.values()))
        if b is None:
            rows.append((key, "-", ["no artifact of this key in " + str(b_root)]))
            continue
        rows.append((key, b.key, differing_files(a, a_root, b, b_root)))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=16)
    parser.add_argument("--captures", type=int, default=40)
    parser.add_argument("--affordance", default="rolling")
    parser.add_argument("--splits", type=int, default=3)
    parser.add_argument("--full", action="store_true", help="the paper's configuration (make paper-tables)")
    parser.add_argument("--clones", action="store_true", help="run each pipeline in its own fresh git clone")
    parser.add_argument("--reference", type=Path, default=None,
                        help="an existing outputs root (made with n_jobs=2) to compare one n_jobs=1 run against")
    parser.add_argument("--keep", type=Path, default=None, help="work in this folder and keep it")
    args = parser.parse_args()
    tmp = tempfile.TemporaryDirectory(prefix="bench_determinism_")
    work = args.keep or Path(tmp.name)
    work.mkdir(parents=True, exist_ok=True)

    def checkout(name: str) -> Path:
        return fresh_clone(work / name / "affordlearn") if args.clones else REPO

    one = work / "jobs1" / "outputs"
    t1 = run_pipeline(checkout("jobs1"), one, 1, args)
    if args.reference is not None:
        two, t2 = args.reference.resolve(), float("nan")
    else:
        two = work / "jobs2" / "outputs"
        t2 = run_pipeline(checkout("jobs2"), two, 2, args)
    size = "the paper's configuration" if args.full else (
        f"{args.objects} objects, {args.captures} captures, affordance {args.affordance}, {args.splits} splits")
    print(f"pipeline: {size}; {'fresh clones' if args.clones else 'this checkout'}; "
          f"n_jobs=2 run: {two}; time n_jobs=2 / n_jobs=1 = {t2 / t1:.2f}")
    print(f"{'stage':<10} {'key n_jobs=1':<13} {'key n_jobs=2':<13} byte-identical")
    for stage in ARTIFACT_STAGES:
        for key1, key2, differing in compare(one, two, stage):
            verdict = "yes" if not differing else "NO: " + ", ".join(differing[:5]) + (" ..." if len(differing) > 5 else "")
            print(f"{stage:<10} {key1:<13} {key2:<13} {verdict}")
    from affordlearn.determinism import machine_fingerprint

    print("machine:", json.dumps({k: v for k, v in machine_fingerprint().items() if k != "blas"}))
    tmp.cleanup()


if __name__ == "__main__":
    main()
