"""Shared fixtures: a tiny capture folder in SPEC section 3 format, config composition."""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

# One BLAS/OpenMP thread, as `make test` and the CLI set it: before numpy (which cv2 imports) loads
# OpenBLAS, which reads these once. Set after it, a plain `pytest` ran every BLAS call on all cores,
# busy-waiting threads on a shared machine.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
DOA = SHARED / "data" / "doa-rgbd"
CORNELL = SHARED / "data" / "cornell-rgbd"
TRASHNET = SHARED / "data" / "materials-trashnet"
SHARED_MODEL = SHARED / "models" / "mobilenetv2-12-int8.onnx"


def need_shared(path: Path) -> Path:
    """Skip the test with a clear reason when the shared data is not beside the checkout."""
    if not path.exists():
        pytest.skip(f"needs {path} (the shared data beside the checkout), which is absent")
    return path


def affordlearn(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """``affordlearn <args>`` run through the command line's entry point (``affordlearn.cli.main``) in
    this process, in ``cwd`` when given: its exit status, stdout and stderr. No Python and open3d
    import per command; tests/test_cli.py runs the entry point as a process."""
    from affordlearn.cli import main

    out, err = io.StringIO(), io.StringIO()
    here, argv = os.getcwd(), sys.argv
    if cwd is not None:
        os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as stop:
                code = stop.code if isinstance(stop.code, int) else int(stop.code is not None)
    finally:
        os.chdir(here)
        sys.argv = argv
    return subprocess.CompletedProcess(["affordlearn", *args], code, out.getvalue(), err.getvalue())


AFFORDANCES = ["containing", "cutting", "pouring"]


def write_tiny_dataset(root: Path, width: int = 64, height: int = 48) -> Path:
    """Two objects x two captures, random colour and 16-bit depth, valid labels."""
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    (root / "intrinsics.json").write_text(json.dumps({
        "width": width, "height": height, "fx": 57.0, "fy": 57.0, "cx": width / 2, "cy": height / 2,
        "depth_scale": 1000.0, "depth_max_m": 1.5,
    }))
    (root / "labels.csv").write_text(
        "object,category,material," + ",".join(AFFORDANCES) + "\n"
        "Cup,cup,porcelain,1,0,1\n"
        "Knife,knife,metal,0,1,0\n"
    )
    for obj in ("Cup", "Knife"):
        (root / obj).mkdir(exist_ok=True)
        for i in (1, 2):
            rgb = rng.integers(0, 255, (height, width, 3), dtype=np.uint8)
            depth = rng.integers(500, 1500, (height, width)).astype(np.uint16)
            cv2.imwrite(str(root / obj / f"{obj}{i:03d}_rgb.png"), rgb)
            cv2.imwrite(str(root / obj / f"{obj}{i:03d}_depth.png"), depth)
    return root


@pytest.fixture
def tiny_dataset(tmp_path) -> Path:
    return write_tiny_dataset(tmp_path / "data")


@pytest.fixture
def compose_cfg():
    """compose_cfg(stage, overrides) -> DictConfig, via Hydra's compose API."""
    from hydra import compose, initialize_config_dir

    from affordlearn.stages._common import CONF_DIR

    def _compose(stage: str, overrides: list[str] | None = None):
        with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
            return compose(config_name=stage, overrides=list(overrides or []))

    return _compose
