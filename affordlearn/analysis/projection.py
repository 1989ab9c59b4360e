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

from affordlearn.features.groups import FeatureGroup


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


def part_lift(importance: np.ndarray, part_labels: np.ndarray, bound: set[int] | frozenset[int]) -> tuple[float, float, float]:
    """How much more importance a part carries than its size: (mass share, point share, lift).

    Parameters
    ----------
    importance : ndarray of shape (n_points,)
        Non-negative importance of each object point (any scale: it cancels).
    part_labels : int ndarray of shape (n_points,)
        The ground-truth part of each point's pixel; negative where the point is not on the
        object (a segmentation leak onto the table), such points are left out.
    bound : set of int
        Labels of the parts the affordance is bound to.

    Returns
    -------
    (mass_share, point_share, lift): the share of the importance on the bound parts, the share of
    the object points on them, and their ratio. NaN when no point lies on a bound part or the
    object carries no importance (the lift is undefined, not 0).
    """
    importance = np.asarray(importance, dtype=np.float64)
    part_labels = np.asarray(part_labels)
    if importance.shape != part_labels.shape or importance.ndim != 1:
        raise ValueError(f"importance {importance.shape} and part labels {part_labels.shape} must be equal 1-d shapes")
    on_object = part_labels >= 0
    on_part = on_object & np.isin(part_labels, sorted(bound))
    n_object, n_part = int(on_object.sum()), int(on_part.sum())
    total = float(importance[on_object].sum())
    if n_part == 0 or total <= 0:
        return float("nan"), (n_part / n_object if n_object else float("nan")), float("nan")
    mass, share = float(importance[on_part].sum()) / total, n_part / n_object
    return mass, share, mass / share


def bootstrap_mean_interval(values: np.ndarray, confidence: float, n_resamples: int,
                            rng: np.random.Generator) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (NaN dropped); NaN below 2 values."""
    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if len(values) < 2:
        return float("nan"), float("nan")
    means = values[rng.integers(0, len(values), size=(int(n_resamples), len(values)))].mean(axis=1)
    tail = (1 - confidence) / 2
    low, high = np.quantile(means, [tail, 1 - tail])
    return float(low), float(high)
