"""What every stage shares: the Hydra entry point and the error boundary."""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Callable

import hydra
from omegaconf import DictConfig

from affordlearn.errors import AffordlearnError
from affordlearn.logs import setup_logging

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")

log = logging.getLogger("affordlearn")


def hydra_stage(name: str, run: Callable[[DictConfig], object]) -> Callable[[], None]:
    """Wrap ``run(cfg)`` as the stage's ``@hydra.main`` (config name = stage name).

    An :class:`AffordlearnError` becomes one line on stderr and exit status 2: users see the
    file and the reason, never a traceback.
    """

    @hydra.main(version_base="1.3", config_path=CONF_DIR, config_name=name)
    def main(cfg: DictConfig) -> None:
        setup_logging()
        try:
            run(cfg)
        except AffordlearnError as err:
            print(f"affordlearn {name}: error: {err}", file=sys.stderr, flush=True)
            sys.exit(2)

    main.__name__ = f"{name}_main"
    return main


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
