"""Feature selection: which features the learned transforms keep (the paper's Fig. 3-4).

LMCA-R's group-sparse penalty drives whole columns of ``L`` to zero, so the norm of column ``j``
says how much input feature ``j`` moves the projected space. Because ``L`` acts on *standardised*
features, these norms are comparable across features: they are the paper's "magnitudes".
"""

from __future__ import annotations

import numpy as np

from affordlearn.features.groups import FeatureGroup


def column_magnitudes(transforms: np.ndarray) -> np.ndarray:
    """Column norms of every split's transform.

    Parameters
    ----------
    transforms : ndarray of shape (n_splits, d, D)
        One learned ``L`` per split.

    Returns
    -------
    ndarray of shape (n_splits, D)
        ``||L[:, j]||_2`` for each split and column.
    """
    transforms = np.asarray(transforms, dtype=np.float64)
    if transforms.ndim == 2:
        transforms = transforms[None]
    if transforms.ndim != 3:
        raise ValueError(f"expected transforms of shape (n_splits, d, D), got {transforms.shape}")
    return np.linalg.norm(transforms, axis=1)


def mean_normalised_weights(magnitudes: np.ndarray) -> np.ndarray:
    """Mean over splits of the column magnitudes, normalised to sum 1 (the paper's weights).

    The paper averages the magnitudes over the 25 runs first and normalises afterwards, so a
    split whose ``L`` is entirely zero contributes zeros rather than being dropped.

    Parameters
    ----------
    magnitudes : ndarray of shape (n_splits, D)

    Returns
    -------
    ndarray of shape (D,)
        Non-negative weights summing to 1; all zeros when every column of every split is zero.
    """
    magnitudes = np.asarray(magnitudes, dtype=np.float64)
    if magnitudes.ndim != 2:
        raise ValueError(f"expected magnitudes of shape (n_splits, D), got {magnitudes.shape}")
    mean = magnitudes.mean(axis=0)
    total = mean.sum()
    return mean / total if total > 0 else np.zeros_like(mean)


def per_split_normalised_weights(magnitudes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each split's magnitude vector normalised to sum 1, dropping all-zero splits.

    Returns
    -------
    weights : ndarray of shape (n_kept, D)
    kept : bool ndarray of shape (n_splits,)
        Which splits had a non-zero transform.
    """
    magnitudes = np.asarray(magnitudes, dtype=np.float64)
    totals = magnitudes.sum(axis=1)
    kept = totals > 0
    return magnitudes[kept] / totals[kept, None], kept


def kl_to_uniform(weights: np.ndarray) -> float:
    """KL(p || uniform) of non-negative ``weights`` normalised to a distribution p, in nats.

    Equals ``log(n) - H(p)``: 0 when the weight is spread evenly over the ``n`` bins, ``log(n)``
    when it sits on one bin. NaN when every weight is zero (no distribution to compare).
    """
    weights = np.asarray(weights, dtype=np.float64)
    total = weights.sum()
    if weights.size == 0 or total <= 0:
        return float("nan")
    p = weights / total
    nz = p > 0
    return float(np.sum(p[nz] * np.log(p[nz] * p.size)))


def group_sums(weights: np.ndarray, groups: list[FeatureGroup]) -> np.ndarray:
    """Sum of the weights in each group (left axis of the paper's barplots)."""
    weights = np.asarray(weights, dtype=np.float64)
    return np.array([weights[g.start : g.stop].sum() for g in groups])


def group_kl_to_uniform(weights: np.ndarray, groups: list[FeatureGroup]) -> np.ndarray:
    """KL(within-group normalised weights || uniform) per group (right axis of the barplots)."""
    weights = np.asarray(weights, dtype=np.float64)
    return np.array([kl_to_uniform(weights[g.start : g.stop]) for g in groups])
