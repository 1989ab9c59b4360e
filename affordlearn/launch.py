"""What a sweep (``affordlearn <stage> -m ...``) tells the terminal: where each job logs, and
one line per job when the sweep ends.

A Hydra callback (``hydra.callbacks.jobs`` in ``conf/base.yaml``). Launchers such as
submitit run each job in its own process with its output in a log file, so the terminal of
the sweep sees nothing of it: every job writes ``<sweep dir>/<job num>/job.json`` (its
overrides, status, artifact, seconds and log file) when it ends, and the sweep's own process
prints them all, then exits with status 2 when a job failed.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

JOB_RECORD = "job.json"


def _launcher_name(config: DictConfig) -> str:
    target = str(config.hydra.launcher.get("_target_", ""))
    return target.rsplit(".", 1)[-1] or "launcher"


def _submitit_log() -> str | None:
    """This job's submitit log file, when running under submitit."""
    if not any(k.startswith("SUBMITIT_") for k in os.environ):
        return None
    try:
        import submitit

        return str(submitit.JobEnvironment().paths.stdout)
    except Exception:  # not a submitit job after all
        return None


def summary_line(record: dict, common: frozenset = frozenset()) -> str:
    """``#<num> <overrides>: ok|error ...`` for one job record (``common`` overrides left out)."""
    own = [o for o in record.get("overrides", []) if o not in common]
    head = f"#{record['num']} {' '.join(own) or '(no overrides)'}"
    seconds = f"{record.get('seconds', 0.0):.1f} s" + (
        f", peak {record['peak_rss_mb']:.0f} MB" if record.get("peak_rss_mb") else "")
    if record.get("status") == "ok":
        counts = record.get("counts") or {}
        what = ", ".join(f"{v} {k}" for k, v in counts.items() if k in ("captures", "skipped") and v is not None)
        body = f"ok in {seconds}: {record.get('stage', '')} {record.get('artifact', '')}" + (f" ({what})" if what else "")
    else:
        body = f"FAILED in {seconds}: {record.get('error', 'unknown error')}"
    return f"{head}: {body}; log {record.get('log') or 'n/a'}"


class JobReport(Callback):
    """Hydra callback: log locations at the start of a sweep, one summary line per job at its end
    (a plain run: Callback's no-ops)."""

    def __init__(self) -> None:
        self._started = time.time()

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._sweep_started = time.time()
        launcher = config.hydra.launcher
        sweep = Path(str(config.hydra.sweep.dir)).resolve()
        if "submitit_folder" in launcher:
            logs = f"{Path(str(launcher.submitit_folder)).resolve()}/<job id>_<task>_log.out"
        else:
            logs = "this terminal, and each artifact's <stage>.log"
        print(f"affordlearn: sweep with {_launcher_name(config)}; job records in {sweep}/<job num>/{JOB_RECORD}; "
              f"job logs in {logs}", flush=True)

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        self._started = time.time()
        log = _submitit_log()
        if log:
            print(f"affordlearn: job #{config.hydra.job.num} logs to {log}", flush=True)

    def on_job_end(self, config: DictConfig, job_return: Any, **kwargs: Any) -> None:
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        if HydraConfig.get().mode != RunMode.MULTIRUN:
            return
        value = job_return.return_value if job_return.status.name == "COMPLETED" else {
            "status": "error", "error": f"{type(job_return._return_value).__name__}: {job_return._return_value}"}
        value = value if isinstance(value, dict) else {"status": "ok"}
        import resource

        peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kilobytes
        record = {"num": int(config.hydra.job.num), "overrides": list(job_return.overrides or []),
                  "seconds": round(time.time() - self._started, 2), "peak_rss_mb": round(peak_mb, 1), **value}
        record.setdefault("log", _submitit_log() or (
            str(Path(value["artifact"]) / f"{value['stage']}.log") if value.get("artifact") else None))
        folder = Path(str(config.hydra.runtime.output_dir))
        folder.mkdir(parents=True, exist_ok=True)
        (folder / JOB_RECORD).write_text(json.dumps(record, indent=2))
        print(f"affordlearn: {summary_line(record)}", flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep = Path(str(config.hydra.sweep.dir))
        records = []
        for path in sweep.glob(f"*/{JOB_RECORD}"):
            try:
                records.append(json.loads(path.read_text()))
            except (OSError, json.JSONDecodeError):
                continue
        records.sort(key=lambda r: r.get("num", 0))
        failed = [r for r in records if r.get("status") != "ok"]
        print(f"affordlearn: sweep finished: {len(records) - len(failed)} of {len(records)} jobs ok "
              f"({time.time() - getattr(self, '_sweep_started', self._started):.1f} s)", flush=True)
        common = frozenset.intersection(*(frozenset(r.get("overrides", [])) for r in records)) if len(records) > 1 \
            else frozenset()
        if common:
            print(f"  every job: {' '.join(o for o in records[0]['overrides'] if o in common)}", flush=True)
        for record in records:
            print(f"  {summary_line(record, common)}", flush=True)
        if failed:
            raise SystemExit(2)
