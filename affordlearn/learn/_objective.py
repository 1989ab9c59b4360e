"""The LMCA-R objective (SPEC section 5; Hjelm et al. 2019, eq. 1) and its pieces.

The smooth part of the objective only depends on the projected points Z = X L^T
(N x d); D x D matrices are never formed. Its gradient is 2 (G Z)^T X, where G is
the Laplacian of the symmetrised N x N matrix S = A + A^T of pair coefficients
(A_ij = d f / d ||L(x_i - x_j)||^2). G Z is accumulated pair by pair, so not even
G is stored: row p of G Z is sum_q S_pq (z_p - z_q).
"""

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - same code, interpreted (slow but correct)

    def njit(*args, **kwargs):
        """Stand-in for numba.njit when numba is not installed."""
        if args and callable(args[0]):
            return args[0]
        return lambda function: function


def smooth_hinge(z):
    """Smooth hinge loss of Rennie and Srebro (2005).

    ``h(z) = 0`` for ``z <= 0``, ``z**2 / 2`` for ``0 < z < 1`` and ``z - 1/2``
    for ``z >= 1``.

    Parameters
    ----------
    z : array-like
        Margin violations.

    Returns
    -------
    h : ndarray
        The loss, elementwise, same shape as `z`.
    """
    z = np.asarray(z, dtype=float)
    slope = smooth_hinge_derivative(z)
    # slope = clip(z, 0, 1) gives all three branches at once:
    # 0 * (z - 0) = 0, z * (z - z/2) = z^2/2, 1 * (z - 1/2).
    return slope * (z - 0.5 * slope)


def smooth_hinge_derivative(z):
    """Derivative of :func:`smooth_hinge`: ``clip(z, 0, 1)``.

    Parameters
    ----------
    z : array-like
        Margin violations.

    Returns
    -------
    dh : ndarray
        ``h'(z)``, elementwise.
    """
    return np.clip(np.asarray(z, dtype=float), 0.0, 1.0)


def column_norms(L):
    """Euclidean norm of every column of `L` (d x D) -> (D,)."""
    return np.sqrt(np.einsum("ij,ij->j", L, L))


def group_soft_threshold(L, threshold):
    """Proximal operator of ``threshold * sum_j ||L[:, j]||_2``.

    Shrinks every column towards zero: ``L[:, j] *= max(0, 1 - threshold / ||L[:, j]||)``,
    so columns whose norm is at most `threshold` become exactly zero.

    Parameters
    ----------
    L : ndarray of shape (d, D)
        Linear map.
    threshold : float
        Step size times the penalty weight lambda; ``>= 0``.

    Returns
    -------
    L_shrunk : ndarray of shape (d, D)
        A new array; `L` is not modified.
    """
    if threshold < 0:
        raise ValueError(f"threshold must be >= 0, got {threshold}")
    if threshold == 0:
        return np.array(L, dtype=float, copy=True)
    norms = column_norms(L)
    with np.errstate(divide="ignore", invalid="ignore"):
        shrink = np.where(norms > threshold, 1.0 - threshold / norms, 0.0)
    return L * shrink


def target_neighbors(X, y, n_neighbors):
    """The `n_neighbors` nearest same-class points of every point, in input space.

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs (standardised).
    y : ndarray of shape (N,)
        Integer class labels.
    n_neighbors : int
        k.

    Returns
    -------
    targets : ndarray of shape (N, k), int
        Row i holds the indices of the k nearest points j != i with y[j] == y[i],
        nearest first; equal distances are ordered by index, so of several points
        tied with the k-th the lowest indices are kept.
    """
    y = np.asarray(y)
    targets = np.empty((y.shape[0], n_neighbors), dtype=np.int64)
    # Distances only within each class (the others can never be targets): a fraction of the
    # N x N work when one class is small, as for most affordances.
    for label in np.unique(y):
        members = np.flatnonzero(y == label)
        if members.size < n_neighbors + 1:
            raise ValueError(f"a class has fewer than n_neighbors + 1 = {n_neighbors + 1} members")
        block = X[members]
        sq_norms = np.einsum("ij,ij->i", block, block)
        dist = sq_norms[:, None] + sq_norms[None, :] - 2.0 * (block @ block.T)
        np.fill_diagonal(dist, np.inf)
        targets[members] = members[_k_smallest_per_row(dist, n_neighbors)]
    return targets


@njit(cache=True)
def _k_smallest_per_row(dist, k):
    """Column indices of the `k` smallest entries of every row, by (value, index).

    An insertion into a sorted k-list per row: for k = 3 it is a tenth of the
    time of ``argpartition`` followed by a ``lexsort``, which were most of the
    set-up of a fit.
    """
    n_rows, n_cols = dist.shape
    nearest = np.empty((n_rows, k), dtype=np.int64)
    best = np.empty(k)
    for row in range(n_rows):
        filled = 0
        for col in range(n_cols):
            value = dist[row, col]
            if filled == k and value >= best[k - 1]:
                continue  # not better than the k-th (a tie keeps the lower index)
            slot = filled if filled < k else k - 1
            # shift larger entries one place down; equal ones stay ahead (lower index)
            while slot > 0 and best[slot - 1] > value:
                best[slot] = best[slot - 1]
                nearest[row, slot] = nearest[row, slot - 1]
                slot -= 1
            best[slot] = value
            nearest[row, slot] = col
            if filled < k:
                filled += 1
    return nearest


class TripletProblem:
    """Fixed structure of the LMCA-R objective for one training set.

    Holds the target neighbours, the class weights ``w_i = N / N_class(i)`` and the
    class boundaries (samples must be sorted by class, so that the impostor
    candidates of a point are contiguous ranges). The objective and the N x d
    matrix ``G Z`` come from one compiled pass over the (point, impostor) pairs
    (:func:`_objective_kernel`).

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs (standardised), sorted by class.
    y : ndarray of shape (N,)
        Integer class labels, non-decreasing, each class with more than
        `n_neighbors` members.
    n_neighbors : int
        Number of target neighbours k.
    """

    def __init__(self, X, y, n_neighbors):
        y = np.asarray(y)
        if np.any(np.diff(y) < 0):
            raise ValueError("TripletProblem needs samples sorted by class")
        n_samples = y.shape[0]
        self.n_samples = n_samples
        self.n_neighbors = n_neighbors
        self.targets = np.ascontiguousarray(target_neighbors(X, y, n_neighbors), dtype=np.int64)
        _, starts, counts = np.unique(y, return_index=True, return_counts=True)
        self.weights = np.repeat(n_samples / counts, counts).astype(float)
        self.class_bounds = np.append(starts, n_samples).astype(np.int64)
        self.row_class = np.repeat(np.arange(counts.size), counts).astype(np.int64)

    def value(self, Z, c):
        """Smooth part of the objective (pull + c * push) at projection `Z` (N x d)."""
        return _objective_kernel(
            np.ascontiguousarray(Z, dtype=float), self.targets, self.weights,
            self.class_bounds, self.row_class, float(c), False, _EMPTY_GZ,
        )

    def value_and_gz(self, Z, c):
        """Smooth part of the objective and ``G @ Z`` (N x d).

        The gradient with respect to L is ``2 * (G @ Z).T @ X``.
        """
        Z = np.ascontiguousarray(Z, dtype=float)
        gz = np.zeros_like(Z)
        value = _objective_kernel(
            Z, self.targets, self.weights, self.class_bounds, self.row_class, float(c), True, gz
        )
        return value, gz


_EMPTY_GZ = np.zeros((0, 0))


@njit(cache=True, fastmath=True)
def _objective_kernel(Z, targets, weights, class_bounds, row_class, c, want_grad, gz):
    """Pull + c * push at Z; with `want_grad`, add ``G @ Z`` into `gz`.

    Every pair term a_pq ||z_p - z_q||^2 of the smooth objective contributes
    a_pq (z_p - z_q) to row p of G Z and the opposite to row q, where a_pq is
    its coefficient: w_i (1 + c sum_l h') for target pairs and -c w_i sum_j h'
    for impostor pairs (SPEC section 5).

    Each cross-class pair (i, l) is visited once and serves both directions (l as
    impostor of i, i as impostor of l). For every point i of the smaller class
    the work is a few branch-free passes over the contiguous block of the other
    class, which the compiler turns into SIMD loops. Arrays are kept transposed
    (d x N, k x N) and every pass reads 1-d row slices: indexing the 2-d arrays
    inside the passes kept LLVM from vectorising them (2.5x slower).
    """
    n, d = Z.shape
    k = targets.shape[1]
    n_classes = class_bounds.shape[0] - 1
    ZT = np.ascontiguousarray(Z.T)
    # threshold[m, i] = ||z_i - z_T[i,m]||^2 + 1: impostor l violates it by
    # threshold - ||z_i - z_l||^2 when that is positive.
    threshold = np.empty((k, n))
    target_coef = np.zeros((k, n))  # c * sum_l w_i h'(margin) per target pair
    gzT = np.zeros((d, n))
    pull = 0.0
    for i in range(n):
        for m in range(k):
            j = targets[i, m]
            dist = 0.0
            for a in range(d):
                diff = ZT[a, i] - ZT[a, j]
                dist += diff * diff
            pull += weights[i] * dist
            threshold[m, i] = dist + 1.0
    push = 0.0
    if c != 0.0:
        longest = 0
        for b in range(n_classes):
            longest = max(longest, class_bounds[b + 1] - class_bounds[b])
        dist = np.empty(longest)
        pair_coef = np.empty(longest)
        for class_a in range(n_classes):
            for class_b in range(class_a + 1, n_classes):
                # rows from the smaller class, inner passes over the larger one
                small, large = class_a, class_b
                if class_bounds[small + 1] - class_bounds[small] > (
                    class_bounds[large + 1] - class_bounds[large]
                ):
                    small, large = large, small
                start, stop = class_bounds[large], class_bounds[large + 1]
                width = stop - start
                weights_l = weights[start:stop]
                for i in range(class_bounds[small], class_bounds[small + 1]):
                    w_i = weights[i]
                    # squared distances from z_i to the whole block
                    z, row = ZT[0, i], ZT[0, start:stop]
                    for q in range(width):
                        diff = z - row[q]
                        dist[q] = diff * diff
                    for a in range(1, d):
                        z, row = ZT[a, i], ZT[a, start:stop]
                        for q in range(width):
                            diff = z - row[q]
                            dist[q] += diff * diff
                    if want_grad:
                        for q in range(width):
                            pair_coef[q] = 0.0
                    for m in range(k):
                        # l in the block as impostor of i (margin_i) and i as impostor
                        # of l (margin_l); smooth hinge h = slope * (margin - slope / 2)
                        t_i = threshold[m, i]
                        t_l = threshold[m, start:stop]
                        loss = 0.0
                        if not want_grad:
                            for q in range(width):
                                margin_i = t_i - dist[q]
                                slope_i = min(max(margin_i, 0.0), 1.0)
                                margin_l = t_l[q] - dist[q]
                                slope_l = min(max(margin_l, 0.0), 1.0)
                                loss += (w_i * slope_i * (margin_i - 0.5 * slope_i)
                                         + weights_l[q] * slope_l * (margin_l - 0.5 * slope_l))
                            push += loss
                            continue
                        coef_l = target_coef[m, start:stop]
                        slopes_i = 0.0
                        for q in range(width):
                            margin_i = t_i - dist[q]
                            slope_i = min(max(margin_i, 0.0), 1.0)
                            margin_l = t_l[q] - dist[q]
                            slope_l = min(max(margin_l, 0.0), 1.0)
                            weighted_l = weights_l[q] * slope_l
                            loss += (w_i * slope_i * (margin_i - 0.5 * slope_i)
                                     + weighted_l * (margin_l - 0.5 * slope_l))
                            slopes_i += slope_i
                            coef_l[q] += c * weighted_l
                            pair_coef[q] += w_i * slope_i + weighted_l
                        target_coef[m, i] += c * w_i * slopes_i
                        push += loss
                    if want_grad:
                        for a in range(d):
                            z, row, gz_row = ZT[a, i], ZT[a, start:stop], gzT[a, start:stop]
                            total = 0.0
                            for q in range(width):
                                g = -c * pair_coef[q] * (z - row[q])
                                total += g
                                gz_row[q] -= g
                            gzT[a, i] += total
    if want_grad:
        for i in range(n):
            for m in range(k):
                j = targets[i, m]
                coef = weights[i] + target_coef[m, i]
                for a in range(d):
                    g = coef * (ZT[a, i] - ZT[a, j])
                    gzT[a, i] += g
                    gzT[a, j] -= g
        for i in range(n):
            for a in range(d):
                gz[i, a] += gzT[a, i]
    return pull + c * push


def penalty(L):
    """The group penalty ``sum_j ||L[:, j]||_2`` (without lambda)."""
    return float(column_norms(L).sum())


def lmca_objective(X, y, L, *, c, lam, n_neighbors, problem=None):
    """The full LMCA-R objective E(L) of SPEC section 5.

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs (standardised).
    y : ndarray of shape (N,)
        Integer class labels.
    L : ndarray of shape (d, D)
        Linear map.
    c : float
        Weight of the push (impostor) term.
    lam : float
        Weight of the group penalty.
    n_neighbors : int
        Number of target neighbours k.
    problem : TripletProblem, optional
        Precomputed structure for (X, y, n_neighbors); then X must be in the
        sample order it was built with.

    Returns
    -------
    value : float
        E(L).
    smooth_gradient : ndarray of shape (d, D)
        Gradient of the smooth part (pull + c * push), ``2 (G Z)^T X``.
    """
    if problem is None:
        order = np.argsort(y, kind="stable")
        X, y = X[order], np.asarray(y)[order]
        problem = TripletProblem(X, y, n_neighbors)
    value, gz = problem.value_and_gz(X @ L.T, c)
    return value + lam * penalty(L), 2.0 * gz.T @ X
