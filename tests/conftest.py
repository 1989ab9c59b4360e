"""Shared fixtures: a tiny capture folder in SPEC section 3 format, config composition."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
DOA = SHARED / "data" / "doa-rgbd"
CORNELL = SHARED / "data" / "cornell-rgbd"
TRASHNET = SHARED / "data" / "materials-trashnet"
SHARED_MODEL = SHARED / "models" / "mobilenetv2-12-int8.onnx"

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def need_shared(path: Path) -> Path:
    """Skip the test with a clear reason when the shared data is not beside the checkout."""
    if not path.exists():
        pytest.skip(f"needs {path} (the shared data beside the checkout), which is absent")
    return path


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
