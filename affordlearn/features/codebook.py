"""Bag-of-words codebooks shared by the FPFH and HoG groups.

Codebooks are fitted by k-means on the captures' descriptors without labels (the paper's
unsupervised vocabulary), so a codebook never leaks the affordance labels into the features.
"""

from __future__ import annotations

import numpy as np
from sklearn.cluster import MiniBatchKMeans


def fit_codebook(
    descriptors: np.ndarray, n_words: int, seed: int, max_descriptors: int = 20000
) -> np.ndarray:
    """k-means centres (``n_words`` x dim) of a descriptor pool, subsampled to ``max_descriptors``.

    Parameters
    ----------
    descriptors : ndarray (n, dim)
        Pooled descriptors of all captures.
    n_words : int
        Codebook size (the width of the group's histogram).
    seed : int
        Seeds both the subsample and k-means.
    """
    descriptors = np.asarray(descriptors, dtype=np.float64)
    if descriptors.ndim != 2 or len(descriptors) < n_words:
        raise ValueError(
            f"need at least {n_words} descriptors to fit a {n_words}-word codebook, got {len(descriptors)}"
        )
    rng = np.random.default_rng(seed)
    if len(descriptors) > max_descriptors:
        descriptors = descriptors[np.sort(rng.choice(len(descriptors), max_descriptors, replace=False))]
    km = MiniBatchKMeans(
        n_clusters=n_words, random_state=seed, n_init=3, batch_size=2048, max_iter=100
    ).fit(descriptors)
    return km.cluster_centers_.astype(np.float64)


def assign_words(descriptors: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Index of the nearest centre for every descriptor (int16; empty input gives empty output)."""
    descriptors = np.asarray(descriptors, dtype=np.float64)
    if len(descriptors) == 0:
        return np.zeros(0, dtype=np.int16)
    # ||a-b||^2 = ||a||^2 - 2ab + ||b||^2; the ||a||^2 term does not change the argmin.
    d2 = -2.0 * descriptors @ centers.T + np.einsum("ij,ij->i", centers, centers)[None, :]
    return np.argmin(d2, axis=1).astype(np.int16)


def bow_histogram(words: np.ndarray, n_words: int) -> np.ndarray:
    """Normalised word histogram (sums to 1; all zeros when there are no words)."""
    hist = np.bincount(np.asarray(words, dtype=np.int64), minlength=n_words).astype(np.float64)
    total = hist.sum()
    return hist / total if total > 0 else hist
