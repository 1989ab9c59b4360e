"""Affordance association: KL divergence between Gaussians over magnitude vectors (Table 2).

The paper treats the 25 column-magnitude vectors of an affordance's transforms (one per split)
as samples of a multivariate Gaussian and compares affordances with the KL divergence. With 25
samples in 234 dimensions the sample covariance has rank <= 24 and is singular, so we shrink it
towards a scaled identity (Oracle Approximating Shrinkage by default; Ledoit-Wolf optional).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import cho_factor, cho_solve, LinAlgError

#: divergence name -> what it is (Table 2 ranks neighbours by it; copied into the manifest).
DIVERGENCES = {
    "kl": "KL(P_a || P_b), as in the paper: asymmetric; a broad P_b (few positives, high variance) is near many a",
    "symmetric_kl": ("(KL(P_a || P_b) + KL(P_b || P_a)) / 2 (Jeffreys): symmetric, so a broad distribution pays for "
                     "the narrow ones it would approximate and is not rewarded for its breadth"),
}

#: The neighbours the paper's text singles out (row affordance -> listed neighbours in its Table 2).
PAPER_CLAIMED_NEIGHBOURS: dict[str, tuple[str, ...]] = {
    "handle_grasping": ("tool", "scraping", "stirring"),
    "loop_grasping": ("hanging", "drinking"),
    "containing": ("shaking", "opening"),
}

#: estimator name -> why it is a sensible choice (copied into the manifest).
SHRINKAGE_ESTIMATORS = {
    "oas": (
        "Oracle Approximating Shrinkage (Chen et al. 2010) towards mu*I: derived for Gaussian "
        "samples, which is exactly the paper's model, and has lower error than Ledoit-Wolf when "
        "n << p (25 splits, 234 features); the shrinkage intensity is computed from the data, no "
        "tuning parameter"
    ),
    "ledoit_wolf": (
        "Ledoit-Wolf (2004) shrinkage towards mu*I: distribution-free optimal intensity, "
        "well-conditioned for n << p"
    ),
}

#: The paper's Table 2: the three nearest affordances of each, nearest first.
PAPER_TABLE2: dict[str, tuple[str, str, str]] = {
    "containing": ("shaking", "opening", "squeezing"),
    "cutting": ("tool", "hammering", "stirring"),
    "drinking": ("putting", "loop_grasping", "tool"),
    "eating_from": ("putting", "loop_grasping", "drinking"),
    "hammering": ("tool", "stirring", "scraping"),
    "handle_grasping": ("tool", "scraping", "stirring"),
    "hanging": ("loop_grasping", "drinking", "spraying"),
    "lifting_top": ("opening", "squeezing", "containing"),
    "loop_grasping": ("hanging", "drinking", "rolling"),
    "opening": ("containing", "shaking", "lifting_top"),
    "playing": ("pounding", "shaking", "spraying"),
    "pounding": ("rolling", "squeezing", "drinking"),
    "pouring": ("shaking", "containing", "opening"),
    "putting": ("drinking", "loop_grasping", "hanging"),
    "rolling": ("pounding", "lifting_top", "squeezing"),
    "scraping": ("tool", "stirring", "handle_grasping"),
    "shaking": ("containing", "opening", "squeezing"),
    "spraying": ("hanging", "squeezing_out", "squeezing"),
    "squeezing": ("containing", "shaking", "lifting_top"),
    "squeezing_out": ("spraying", "squeezing", "lifting_top"),
    "stacking": ("lifting_top", "squeezing", "putting"),
    "stirring": ("scraping", "tool", "hammering"),
    "tool": ("handle_grasping", "scraping", "stirring"),
}


@dataclass(frozen=True)
class Gaussian:
    """A multivariate normal with a Cholesky factor of its covariance kept for reuse."""

    mean: np.ndarray
    cov: np.ndarray
    shrinkage: float
    n_samples: int

    @property
    def dim(self) -> int:
        return self.mean.size

    @cached_property
    def _factor(self) -> tuple[np.ndarray, bool]:
        try:
            return cho_factor(self.cov, lower=True)
        except LinAlgError as err:
            raise ValueError("covariance is not positive definite") from err

    def cholesky(self) -> tuple[np.ndarray, bool]:
        """Lower Cholesky factor of the covariance (computed once), as ``cho_factor`` returns it."""
        return self._factor

    def logdet(self) -> float:
        factor, _ = self.cholesky()
        return float(2.0 * np.log(np.diag(factor)).sum())


def shrunk_gaussian(samples: np.ndarray, estimator: str = "oas") -> Gaussian:
    """Fit a Gaussian to ``samples`` (n x p) with a shrinkage covariance.

    Parameters
    ----------
    samples : ndarray of shape (n_samples, n_features)
        Needs at least 2 samples that are not all identical.
    estimator : {"oas", "ledoit_wolf"}

    Returns
    -------
    Gaussian
    """
    from sklearn.covariance import OAS, LedoitWolf

    samples = np.asarray(samples, dtype=np.float64)
    if samples.ndim != 2 or samples.shape[0] < 2:
        raise ValueError(f"need at least 2 samples as an (n, p) array, got shape {samples.shape}")
    if not np.all(np.isfinite(samples)):
        raise ValueError("samples contain NaN or infinity")
    if estimator not in SHRINKAGE_ESTIMATORS:
        raise ValueError(f"unknown shrinkage estimator {estimator!r}; choose one of {sorted(SHRINKAGE_ESTIMATORS)}")
    model = (OAS if estimator == "oas" else LedoitWolf)(assume_centered=False).fit(samples)
    gaussian = Gaussian(
        mean=np.asarray(model.location_, dtype=np.float64),
        cov=np.asarray(model.covariance_, dtype=np.float64),
        shrinkage=float(model.shrinkage_),
        n_samples=samples.shape[0],
    )
    gaussian.cholesky()  # identical samples give a zero covariance: fail here, not later
    return gaussian


def gaussian_kl(p: Gaussian, q: Gaussian) -> float:
    """KL(p || q) between multivariate normals, in nats.

    ``0.5 * [tr(S_q^-1 S_p) + (m_q - m_p)^T S_q^-1 (m_q - m_p) - k + ln det S_q - ln det S_p]``,
    with every inverse applied through a Cholesky solve (no explicit inverse).
    """
    if p.dim != q.dim:
        raise ValueError(f"dimensions differ: {p.dim} vs {q.dim}")
    q_factor = q.cholesky()
    diff = q.mean - p.mean
    trace_term = float(np.trace(cho_solve(q_factor, p.cov)))
    mahalanobis = float(diff @ cho_solve(q_factor, diff))
    kl = 0.5 * (trace_term + mahalanobis - p.dim + q.logdet() - p.logdet())
    # Rounding can leave a tiny negative value for (nearly) identical distributions.
    return max(kl, 0.0)


def kl_matrix(gaussians: list[Gaussian]) -> np.ndarray:
    """``K[a, b] = KL(P_a || P_b)`` for every ordered pair; the diagonal is 0 by definition."""
    n = len(gaussians)
    matrix = np.zeros((n, n))
    for a in range(n):
        for b in range(n):
            if a != b:
                matrix[a, b] = gaussian_kl(gaussians[a], gaussians[b])
    return matrix


def divergence_matrix(gaussians: list[Gaussian], divergence: str = "kl") -> np.ndarray:
    """``D[a, b]`` for every ordered pair under one of :data:`DIVERGENCES`."""
    if divergence not in DIVERGENCES:
        raise ValueError(f"unknown divergence {divergence!r}: choose one of {', '.join(DIVERGENCES)}")
    kl = kl_matrix(gaussians)
    return kl if divergence == "kl" else (kl + kl.T) / 2


def nearest_affordances(matrix: np.ndarray, names: list[str], k: int = 3) -> list[list[tuple[str, float]]]:
    """For each row ``a``, the ``k`` affordances ``b != a`` with the smallest ``KL(P_a || P_b)``.

    Row ``a`` is the "true" distribution and ``b`` the one that approximates it: the nearest
    affordances are those whose feature weighting loses least information about ``a``'s. Ties
    are broken by name order so the table is deterministic.
    """
    matrix = np.asarray(matrix, dtype=np.float64)
    n = len(names)
    if matrix.shape != (n, n):
        raise ValueError(f"matrix shape {matrix.shape} does not match {n} names")
    order_by_name = np.argsort(np.asarray(names), kind="stable")
    rank_of = np.empty(n, dtype=int)
    rank_of[order_by_name] = np.arange(n)
    result = []
    for a in range(n):
        others = [b for b in range(n) if b != a]
        others.sort(key=lambda b: (matrix[a, b], rank_of[b]))
        result.append([(names[b], float(matrix[a, b])) for b in others[:k]])
    return result
