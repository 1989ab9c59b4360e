"""What every stage shares: the Hydra entry point and the error boundary."""

from __future__ import annotations

import logging
import re
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

import hydra
from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig

from affordlearn.config_check import check_config, preflight
from affordlearn.errors import AffordlearnError
from affordlearn.logs import setup_logging

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")

log = logging.getLogger("affordlearn")


def hydra_stage(name: str, run: Callable[[DictConfig], object]) -> Callable[[], None]:
    """Wrap ``run(cfg)`` as the stage's ``@hydra.main`` (config name = stage name).

    Before Hydra starts, every job of the command line is composed and its config checked
    (:func:`affordlearn.config_check.preflight`), so a typo or a bad value is one line before any
    work, in this process rather than in a launcher's worker. An :class:`AffordlearnError` becomes
    one line on stderr and exit status 2: users see the file or key and the reason, never a
    traceback.
    """

    @hydra.main(version_base="1.3", config_path=CONF_DIR, config_name=name)
    def hydra_main(cfg: DictConfig) -> dict:
        setup_logging()
        _one_worker_under_parallel_launcher(cfg)
        try:
            check_config(cfg)
            artifact = run(cfg)
        except AffordlearnError as err:
            if _in_sweep():  # the sweep's summary reports it (affordlearn.launch) and exits 2
                print(f"affordlearn {name}: error: {err}", file=sys.stderr, flush=True)
                return {"status": "error", "error": str(err)}
            fail(name, str(err))
        return job_summary(artifact)

    def main() -> None:
        if any(arg in ("-h", "--help") for arg in sys.argv[1:]):
            print(settings_help(name, [a for a in sys.argv[1:] if not a.startswith("-")]), end="")
            sys.exit(0)
        problem = preflight(name, sys.argv[1:])
        if problem is not None:
            fail(name, problem)
        hydra_main()

    main.__name__ = f"{name}_main"
    return main


def compose_config(name: str, overrides: Sequence[str] = ()) -> DictConfig:
    """conf/<name>.yaml composed with ``overrides``, inside the running stage's Hydra when there is one."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        return compose(config_name=name, overrides=list(overrides))
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose(config_name=name, overrides=list(overrides))


def settings_help(stage: str, overrides: list[str]) -> str:
    """``--help``: the stage's settings as the command line composes them (its group choices
    included), each with its meaning (:mod:`affordlearn.confdoc`)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from affordlearn.confdoc import stage_help

    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        try:
            cfg = compose(config_name=stage, overrides=overrides)
        except Exception:  # an override that does not compose: the defaults, as plain --help shows
            cfg = compose(config_name=stage)
    return stage_help(stage, OmegaConf.to_container(cfg, resolve=True))


def _one_worker_under_parallel_launcher(cfg: DictConfig) -> None:
    """Under joblib's launcher the jobs already run side by side: each defaults to ``n_jobs=1``
    (unless ``n_jobs`` is given on the command line) instead of oversubscribing the cores."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    if not HydraConfig.initialized():
        return
    hc = HydraConfig.get()
    target = str(hc.launcher.get("_target_", "")) if "launcher" in hc else ""
    given = any(o.split("=", 1)[0].lstrip("+~") == "n_jobs" for o in hc.overrides.task)
    if "joblib" in target.lower() and not given and cfg.get("n_jobs", 1) != 1:
        with open_dict(cfg):
            cfg.n_jobs = 1
        log.info("joblib launcher: n_jobs=1 per job (pass n_jobs=<k> to override)")


def _in_sweep() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def job_summary(art) -> dict:
    """What a finished stage reports to a sweep's summary (plain JSON-able values)."""
    path = getattr(art, "path", None)
    if path is None:
        return {"status": "ok"}
    counts = getattr(art, "manifest", {}).get("counts", {})
    return {"status": "ok", "stage": art.stage, "artifact": str(Path(path).resolve()),
            "counts": {k: v for k, v in counts.items() if isinstance(v, (int, float, str))}}


def fail(stage: str, message: str) -> None:
    """One line on stderr, exit status 2 (bad input or config)."""
    print(f"affordlearn {stage}: error: {message}", file=sys.stderr, flush=True)
    sys.exit(2)


def folder_or_latest_synth(cfg: DictConfig, configured, subfolder: str, what: str, key: str, hint: str):
    """A configured folder, or ``subfolder`` of the latest synth artifact (the default dataset).

    Returns ``(path, inputs)``: with a synth artifact, ``inputs`` is ``{"synth": artifact}`` so its
    key (not the folder's absolute path, which depends on where outputs live) enters the key.
    """
    from affordlearn import artifacts

    if configured:
        path = Path(str(configured)).expanduser().resolve()
        if not path.is_dir():
            raise AffordlearnError(f"{path}: {what} not found ({key})")
        return path, {}
    synth = artifacts.resolve_input(cfg, "synth", required=False)
    if synth is None:
        raise AffordlearnError(f"no {what}: {hint}")
    return synth.file(subfolder), {"synth": synth}


def shard_of(cfg: DictConfig, n_rows: int) -> dict | None:
    """This run's shard of the ingest index (``shard=i shards=N``), or None when unsharded.

    Shards are contiguous runs of index rows cut at multiples of ``features.batch`` (the
    captures scored together), so a shard's batches are the unsharded run's batches and the
    merged features are byte-identical to an unsharded extract.
    """
    shard = cfg.get("shard")
    if shard is None:
        return None
    shards, index = int(cfg.shards), int(shard)  # integers (config_check.RULES)
    batch = int(cfg.features.batch) if "features" in cfg else 1
    if not 0 <= index < shards:
        raise AffordlearnError(f"shard={shard} shards={shards}: need 0 <= shard < shards")
    batches = -(-n_rows // batch)
    if batches < shards:
        raise AffordlearnError(f"shards={shards}: {n_rows} captures make only {batches} batches of "
                               f"features.batch={batch}; use fewer shards")
    start, stop = (min(n_rows, batch * (batches * j // shards)) for j in (index, index + 1))
    return {"index": index, "of": shards, "rows": [start, stop], "batch": batch}


# --------------------------------------------------------------------------------------------
# `+affordance=<name>`: checked before Hydra composes, so a typo is one line, not a help page.

def valid_affordance_names() -> list[str]:
    """The affordance config group's options: one file per affordance in conf/affordance/."""
    return sorted(p.stem for p in (Path(CONF_DIR) / "affordance").glob("*.yaml"))


_AFFORDANCE_OVERRIDE = re.compile(r"^\+{0,2}affordance=(?P<value>.*)$")


def check_affordance_overrides(argv: list[str]) -> str | None:
    """The one-line error for an unknown ``affordance=`` choice in ``argv``, or None.

    Plain names and comma-separated sweeps (``+affordance=stirring,pouring``) are checked;
    Hydra's sweep functions (``choice(...)``, ``glob(...)``) are left to Hydra.
    """
    valid = valid_affordance_names()
    for arg in argv:
        match = _AFFORDANCE_OVERRIDE.match(arg)
        if not match or not re.fullmatch(r"[\w,]+", match["value"]):
            continue
        for name in match["value"].split(","):
            if name not in valid:
                return f"unknown affordance '{name}'; valid affordances: {', '.join(valid)}"
    return None


def with_affordance_check(stage: str, hydra_main):
    """Wrap a Hydra main so an unknown affordance is a one-line error with exit status 2."""

    def main() -> None:
        problem = check_affordance_overrides(sys.argv[1:])
        if problem is not None:
            fail(stage, problem)
        hydra_main()

    main.__name__ = f"{stage}_main"
    return main

def lmca_config_defaults() -> dict[str, Any]:
    """The ``lmca`` config group's values: LMCACV's own defaults for the keys the stage exposes.

    Registered as ``lmca/default`` here, where every stage and every compose of CONF_DIR starts (there is
    no conf/lmca/default.yaml), so the estimator and the pipeline share one set of defaults;
    ``lmca.<key>=...`` overrides them as before. They are read from LMCACV's signature in its source
    (literals), not by importing it: that import (scikit-learn, numba) costs every command ~1 s of CPU,
    most of which need neither (tests/learn/test_lmca.py checks them against ``inspect.signature``).
    """
    import ast

    from affordlearn.evaluation.protocol import LMCA_CONFIG_KEYS

    tree = ast.parse((Path(__file__).resolve().parents[1] / "learn" / "_path.py").read_text())
    init = next(node for cls in tree.body if isinstance(cls, ast.ClassDef) and cls.name == "LMCACV"
                for node in cls.body if isinstance(node, ast.FunctionDef) and node.name == "__init__")
    named = init.args.args[len(init.args.args) - len(init.args.defaults):]
    defaults = {arg.arg: ast.literal_eval(value) for arg, value in zip(named, init.args.defaults)}
    return {key: list(defaults[key]) if isinstance(defaults[key], tuple) else defaults[key] for key in LMCA_CONFIG_KEYS}


ConfigStore.instance().store(group="lmca", name="default", node=lmca_config_defaults())
