"""Logging routed through tqdm, so progress bars and log lines do not tear each other."""

from __future__ import annotations

import logging
import sys

from tqdm.auto import tqdm

FORMAT = "[%(asctime)s %(name)s %(levelname)s] %(message)s"


class TqdmHandler(logging.StreamHandler):
    """Writes records with ``tqdm.write`` so they appear above any active progress bar."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            tqdm.write(self.format(record), file=sys.stderr)
        except Exception:  # pragma: no cover - logging must never raise
            self.handleError(record)


def setup_logging(level: int = logging.INFO) -> None:
    """Install the tqdm-aware console handler on the ``affordlearn`` logger (idempotent)."""
    logger = logging.getLogger("affordlearn")
    logger.setLevel(level)
    if not any(isinstance(h, TqdmHandler) for h in logger.handlers):
        handler = TqdmHandler()
        handler.setFormatter(logging.Formatter(FORMAT, datefmt="%H:%M:%S"))
        logger.addHandler(handler)
    logger.propagate = False


def progress(iterable=None, **kwargs):
    """A tqdm progress bar on stderr; hidden when stderr is not a terminal unless forced."""
    kwargs.setdefault("file", sys.stderr)
    kwargs.setdefault("dynamic_ncols", True)
    kwargs.setdefault("mininterval", 0.5)
    return tqdm(iterable, **kwargs)
