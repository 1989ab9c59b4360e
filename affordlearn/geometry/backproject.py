"""Depth image -> point cloud in the camera frame, keeping the pixel of every point."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from affordlearn.errors import AffordlearnError

INTRINSIC_KEYS = ("width", "height", "fx", "fy", "cx", "cy", "depth_scale", "depth_max_m")


def check_intrinsics(intrinsics: Mapping[str, float], source: str = "intrinsics") -> dict[str, float]:
    """Plain dict of the camera intrinsics, or an error naming the first bad value.

    Parameters
    ----------
    intrinsics : mapping
        ``width, height, fx, fy, cx, cy, depth_scale, depth_max_m`` (SPEC section 3).
    source : str
        Where the values came from (used in the error message, e.g. the file path).
    """
    out = {}
    for key in INTRINSIC_KEYS:
        if key not in intrinsics:
            raise AffordlearnError(f"{source}: missing intrinsic '{key}'")
        try:
            value = float(intrinsics[key])
        except (TypeError, ValueError):
            raise AffordlearnError(f"{source}: intrinsic '{key}' is not a number ({intrinsics[key]!r})") from None
        if not math.isfinite(value):
            raise AffordlearnError(f"{source}: intrinsic '{key}' is {value}")
        if key != "cx" and key != "cy" and value <= 0:
            raise AffordlearnError(f"{source}: intrinsic '{key}' must be positive, got {value}")
        out[key] = value
    return out


def valid_depth_m(depth: np.ndarray, depth_scale: float, depth_max_m: float, depth_min_m: float = 0.0) -> np.ndarray:
    """Depth in metres as float32, NaN where missing (0, beyond ``depth_max_m``, nearer than ``depth_min_m``)."""
    z = depth.astype(np.float32) / np.float32(depth_scale)
    z[(depth == 0) | (z > depth_max_m) | (z < depth_min_m)] = np.nan
    return z
