"""Feature projection: where on an object the selected features lie (the paper's Fig. 5).

Point-based feature groups (gradient and brightness histograms, colour quantisation, FPFH
bag-of-words) are histograms over the object's points: each point falls in one bin or codeword
of each group. Weighting every bin by its learned importance and summing over groups gives each
point an importance ``c_j = sum_f w_f[f(p_j)]`` (the paper's equation in section "Feature
Projection"), which is divided by its maximum over the object's points.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from affordlearn.analysis.selection import FeatureGroup

__all__ = ["point_group_weights", "point_importance", "normalise_by_max"]


def point_group_weights(weights: np.ndarray, groups: list[FeatureGroup]) -> dict[str, np.ndarray]:
    """The weights of the point-based groups, renormalised to sum 1 over that subset.

    Parameters
    ----------
    weights : ndarray of shape (D,)
        Mean normalised column magnitudes (see :func:`~affordlearn.analysis.selection.mean_normalised_weights`).
    groups : list of FeatureGroup
        All groups; only those with ``point_based`` are used.

    Returns
    -------
    dict
        Group name -> weight per bin/codeword (length = group width). All zeros when the
        transform dropped every point-based column.
    """
    weights = np.asarray(weights, dtype=np.float64)
    point_groups = [g for g in groups if g.point_based]
    if not point_groups:
        raise ValueError("no point-based feature groups")
    total = sum(weights[g.start : g.stop].sum() for g in point_groups)
    scale = 1.0 / total if total > 0 else 0.0
    return {g.name: weights[g.start : g.stop] * scale for g in point_groups}


def point_importance(codes: Mapping[str, np.ndarray], group_weights: Mapping[str, np.ndarray]) -> np.ndarray:
    """Raw importance of every point: the sum over groups of the weight of its bin or codeword.

    Parameters
    ----------
    codes : mapping of group name -> int array of shape (n_points,)
        Bin/codeword index of each point in that group, -1 where undefined (contributes 0).
    group_weights : mapping of group name -> float array
        From :func:`point_group_weights`. Every group here must have codes.

    Returns
    -------
    ndarray of shape (n_points,)
    """
    missing = sorted(set(group_weights) - set(codes))
    if missing:
        raise ValueError(f"no per-point codes for point-based group(s) {', '.join(missing)}")
    sizes = {np.asarray(codes[name]).shape for name in group_weights}
    if len(sizes) != 1 or len(next(iter(sizes))) != 1:
        raise ValueError(f"per-point codes must be 1-d arrays of one length, got shapes {sorted(sizes)}")
    n_points = next(iter(sizes))[0]
    importance = np.zeros(n_points)
    for name, w in group_weights.items():
        index = np.asarray(codes[name]).astype(np.int64)
        if index.size and (index.max() >= w.size or index.min() < -1):
            raise ValueError(
                f"group {name}: codes span [{index.min()}, {index.max()}], expected -1 or 0..{w.size - 1}"
            )
        defined = index >= 0
        importance[defined] += w[index[defined]]
    return importance


def normalise_by_max(importance: np.ndarray) -> np.ndarray:
    """Divide by the maximum, giving values in [0, 1]; all zeros stay zeros."""
    importance = np.asarray(importance, dtype=np.float64)
    if importance.size == 0:
        return importance.copy()
    peak = importance.max()
    if not np.isfinite(peak) or peak <= 0:
        return np.zeros_like(importance)
    return np.clip(importance / peak, 0.0, 1.0)
