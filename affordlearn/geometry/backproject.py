"""The camera and the depth image in metres, as segmentation reads them (the back-projection itself:
geometry/segment.py)."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from affordlearn.capture.dataset import intrinsics_from_dict


def check_intrinsics(intrinsics: Mapping[str, float], source: str = "intrinsics") -> dict[str, float]:
    """The camera intrinsics (SPEC section 3) as a plain dict of floats, checked as ingest checks
    intrinsics.json (:func:`affordlearn.capture.dataset.intrinsics_from_dict`; ``source`` names them
    in the error)."""
    return {k: float(v) for k, v in intrinsics_from_dict(dict(intrinsics), source).as_dict().items()}


def valid_depth_m(depth: np.ndarray, depth_scale: float, depth_max_m: float, depth_min_m: float = 0.0) -> np.ndarray:
    """Depth in metres as float32, NaN where missing (0, beyond ``depth_max_m``, nearer than ``depth_min_m``)."""
    z = depth.astype(np.float32) / np.float32(depth_scale)
    z[(depth == 0) | (z > depth_max_m) | (z < depth_min_m)] = np.nan
    return z
