"""Sharded extract against an unsharded one on the same synthetic data set.

1. ``affordlearn extract captures=<dir>`` (unsharded, ``n_jobs`` workers): wall time and peak
   memory of the process tree.
2. ``affordlearn extract -m shard='range(N)' shards=N hydra/launcher=local`` (one submitit job
   per shard, one worker each). With ``--kill K`` shard K's job is killed (SIGKILL) once it is
   featurising, so the sweep ends with that shard unfinished.
3. ``affordlearn extract shards=N``: reuses the finished shards, redoes what is missing, merges.
   The finished shards' artifacts must be untouched (same manifest timestamps).
4. The merged features artifact's files against the unsharded one's, byte for byte (manifest,
   log and .hydra/ record the run, not the result, and are left out).

Prints the wall times, the peak memory of every shard (from the sweep's job records) and
whether the two artifacts are identical. Any size works:

    python benchmarks/bench_shards.py --objects 20 --captures 50              # a minute or two
    python benchmarks/bench_shards.py --objects 800 --captures 2000 --width 320 --kill 2
    python benchmarks/bench_shards.py --dataset <capture folder with a synth materials folder>
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

AFFORDLEARN = [sys.executable, "-m", "affordlearn"]
RUN_RECORDS = {"manifest.json", "features.log", "segment.log"}


def run_measured(cmd: list[str], log: Path, kill_when=None) -> tuple[float, float, int, bool]:
    """Run ``cmd`` (output to ``log``); (wall seconds, peak RSS of its process tree in MB, exit status, killed).

    ``kill_when()`` is polled; when it returns a pid, that process is killed (SIGKILL).
    """
    started = time.perf_counter()
    with open(log, "w") as out:
        proc = psutil.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
        peak, killed = 0.0, False
        while proc.poll() is None:
            try:
                tree = [proc, *proc.children(recursive=True)]
                peak = max(peak, sum(p.memory_info().rss for p in tree if p.is_running()) / 2**20)
            except psutil.Error:
                pass
            if kill_when is not None and not killed:
                pid = kill_when()
                if pid:
                    # the job's process and everything under it: submitit's job process runs the
                    # shard in a child, which would otherwise finish on its own
                    try:
                        job = psutil.Process(pid)
                        victims = [job, *job.children(recursive=True)]
                    except psutil.Error:
                        victims = []
                    for victim in victims:
                        try:
                            victim.send_signal(signal.SIGKILL)
                        except psutil.Error:
                            pass
                    killed = bool(victims)
                    print(f"  killed job process {pid} and {max(len(victims) - 1, 0)} below it", flush=True)
            time.sleep(0.5)
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith("affordlearn") or line.startswith("  #") or line.startswith("  every"):
            print("   ", line[:300], flush=True)
    return time.perf_counter() - started, peak, proc.returncode, killed


def artifact_files(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and ".hydra" not in p.parts and p.name not in RUN_RECORDS}


def complete(outputs: Path, stage: str) -> dict[str, dict]:
    found = {}
    for m in (outputs / stage).glob("*/manifest.json"):
        found[m.parent.name] = json.loads(m.read_text())
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", help="a capture folder (default: synthesise one)")
    parser.add_argument("--materials", help="material folder (default: the synth artifact's)")
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--captures", type=int, default=50)
    parser.add_argument("--width", type=int, default=320, help="synthetic image width (height 3/4 of it)")
    parser.add_argument("--shards", type=int, default=4)
    parser.add_argument("--n-jobs", type=int, default=2, help="workers of the unsharded run")
    parser.add_argument("--kill", type=int, default=None, help="kill this shard's job while it featurises")
    parser.add_argument("--work", default=None, help="working folder (default: a temporary one)")
    args = parser.parse_args()
    work = Path(args.work or tempfile.mkdtemp(prefix="bench_shards_"))
    work.mkdir(parents=True, exist_ok=True)
    env_args = ["features.cnn.model=null"] if not Path("models/mobilenetv2-12-int8.onnx").is_file() else []

    if args.dataset:
        data, materials = Path(args.dataset), Path(args.materials)
    else:
        s = args.width / 640
        cam = {"width": args.width, "height": int(480 * s), "fx": 570.3 * s, "fy": 570.3 * s,
               "cx": (args.width - 1) / 2, "cy": (int(480 * s) - 1) / 2}
        cmd = [*AFFORDLEARN, "synth", f"outputs_root={work / 'synth'}", f"synth.n_objects={args.objects}",
               f"synth.n_captures={args.captures}", f"synth.plan.pool_per_type={max(16, args.objects // 16)}",
               *(f"synth.intrinsics.{k}={v}" for k, v in cam.items()), f"n_jobs={args.n_jobs}"]
        seconds, _, status, _ = run_measured(cmd, work / 'synth.log')
        if status:
            sys.exit(f"synth failed ({status})")
        synth = next((work / "synth" / "synth").glob("*/manifest.json")).parent
        data, materials = synth / "captures", synth / "materials"
        print(f"synth: {args.captures} captures in {seconds:.0f} s", flush=True)
    common = [f"captures={data}", f"features.material.folder={materials}", *env_args]
    n = sum(1 for _ in data.rglob("*_depth.png"))

    whole_out = work / "whole"
    wall_whole, peak_whole, status, _ = run_measured(
        [*AFFORDLEARN, "extract", *common, f"outputs_root={whole_out}", f"n_jobs={args.n_jobs}"], work / "whole.log")
    if status:
        sys.exit(f"unsharded extract failed ({status})")
    whole = max(complete(whole_out, "features").items(), key=lambda kv: kv[1]["timings"]["finished_unix"])

    out = work / "sharded"
    sweep_cmd = [*AFFORDLEARN, "extract", "-m", f"shard=range({args.shards})", f"shards={args.shards}",
                 "hydra/launcher=local", *common, f"outputs_root={out}", "n_jobs=1"]

    def kill_when():
        """The pid of shard ``--kill``'s job once its log shows it featurising."""
        # the progress bar ("features shard i/N") goes to the job's stderr log
        for log in out.glob(".multirun/*/.submitit/*_log.err"):
            text = log.read_text(errors="replace")
            if f"features shard {args.kill}/{args.shards}" in text:
                return int(log.name.split("_")[0])
        return None

    wall_sweep, _, status, killed = run_measured(sweep_cmd, work / "sweep.log", kill_when if args.kill is not None else None)
    print(f"  sweep exit status {status}" + (f" (shard {args.kill} killed)" if killed else ""), flush=True)
    if args.kill is not None and not killed:
        print(f"  shard {args.kill} was never seen featurising, so it was not killed", flush=True)
    before = {k: m["timings"]["finished_unix"] for k, m in complete(out, "features").items()}
    records = [json.loads(p.read_text()) for p in sorted(out.glob(".multirun/*/*/job.json"))]
    wall_merge, peak_merge, status, _ = run_measured(
        [*AFFORDLEARN, "extract", f"shards={args.shards}", *common, f"outputs_root={out}", "n_jobs=1"],
        work / "merge.log")
    if status:
        sys.exit(f"merge failed ({status})")
    after = complete(out, "features")
    merged = max(after.items(), key=lambda kv: kv[1]["timings"]["finished_unix"])
    untouched = all(after[k]["timings"]["finished_unix"] == t for k, t in before.items())
    a = artifact_files(whole_out / "features" / whole[0])
    b = artifact_files(out / "features" / merged[0])
    same = sorted(a) == sorted(b) and all(a[k] == b[k] for k in a)

    print(f"\nsharded extract of {n} captures ({args.shards} shards, hydra/launcher=local, 1 worker each) "
          f"against unsharded ({args.n_jobs} workers); ratio = sharded / unsharded")
    print(f"  unsharded extract:           {wall_whole:8.1f} s wall, peak {peak_whole:7.0f} MB (process tree)")
    print(f"  sharded sweep:               {wall_sweep:8.1f} s wall"
          + (f" (shard {args.kill} killed mid-run)" if killed else ""))
    print(f"  rerun shards={args.shards} (resume + merge): {wall_merge:8.1f} s wall, peak {peak_merge:7.0f} MB")
    print(f"  sharded total:               {wall_sweep + wall_merge:8.1f} s wall "
          f"(ratio {(wall_sweep + wall_merge) / wall_whole:.2f})")
    for r in records:
        shard = next((o for o in r.get("overrides", []) if o.startswith("shard=")), "?")
        print(f"  job {shard:9s} {r.get('status'):5s} {r.get('seconds', 0):8.1f} s, peak {r.get('peak_rss_mb', 0):7.0f} MB")
    if killed:
        done = [r for r in records if f"shard={args.kill}" in r.get("overrides", []) and r.get("status") == "ok"]
        print(f"  killed shard {args.kill}: " + ("yet its job record says ok (it finished before the kill)" if done
                                                 else f"not among the {len(records)} finished job records"))
    print(f"  finished shards reused untouched by the rerun: {untouched} ({len(before)} features artifacts before it)")
    print(f"  merged features byte-identical to the unsharded: {same} ({len(a)} files, "
          f"{sum(len(v) for v in a.values()) / 2**20:.1f} MB)")
    if not same:
        print("  differing:", [k for k in a if a.get(k) != b.get(k)][:10])


if __name__ == "__main__":
    main()
