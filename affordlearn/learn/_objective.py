"""The LMCA-R objective (SPEC section 5; Hjelm et al. 2019, eq. 1) and its pieces.

The smooth part of the objective only depends on the projected points Z = X L^T
(N x d), so everything here works on N x N and N x d arrays; D x D matrices are
never formed. Its gradient is 2 (G Z)^T X, where G is the Laplacian of the
symmetrised N x N matrix A of pair coefficients (A_ij = d f / d ||L(x_i - x_j)||^2).
"""

import numpy as np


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
        nearest first (ties broken by index, so the result is deterministic).
    """
    sq_norms = np.einsum("ij,ij->i", X, X)
    dist = sq_norms[:, None] + sq_norms[None, :] - 2.0 * (X @ X.T)
    other_class = y[:, None] != y[None, :]
    dist[other_class] = np.inf
    np.fill_diagonal(dist, np.inf)
    targets = np.argsort(dist, axis=1, kind="stable")[:, :n_neighbors]
    if not np.isfinite(np.take_along_axis(dist, targets, axis=1)).all():
        raise ValueError(f"a class has fewer than n_neighbors + 1 = {n_neighbors + 1} members")
    return targets


class TripletProblem:
    """Fixed structure of the LMCA-R objective for one training set.

    Holds the target neighbours, the class weights ``w_i = N / N_class(i)`` and the
    members of every class, so that the objective at any projection Z is a few array
    operations per pair of classes instead of a triple loop. Only the distances the
    objective uses are computed: target pairs (N x k) and, per pair of classes, the
    cross-class block (which serves both directions: the impostors of class a are
    points of class b and vice versa). When `y` is sorted the class members are
    slices, which keeps every block a view.

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs (standardised).
    y : ndarray of shape (N,)
        Integer class labels 0 .. n_classes - 1, each class with more than
        `n_neighbors` members.
    n_neighbors : int
        Number of target neighbours k.
    """

    def __init__(self, X, y, n_neighbors):
        y = np.asarray(y)
        n_samples = y.shape[0]
        self.n_samples = n_samples
        self.n_neighbors = n_neighbors
        self.targets = target_neighbors(X, y, n_neighbors)
        counts = np.bincount(y)
        self.weights = n_samples / counts[y]
        self._pull_coef = np.repeat(self.weights[:, None], n_neighbors, axis=1)
        self._members = []
        self._class_weight = []
        for label in np.flatnonzero(counts):
            index = np.flatnonzero(y == label)
            contiguous = index[-1] - index[0] + 1 == index.size
            self._members.append(slice(index[0], index[-1] + 1) if contiguous else index)
            self._class_weight.append(n_samples / index.size)

    def value(self, Z, c):
        """Smooth part of the objective (pull + c * push) at projection `Z` (N x d)."""
        return self._evaluate(Z, c, want_grad=False)[0]

    def value_and_gz(self, Z, c):
        """Smooth part of the objective and ``G @ Z`` (N x d).

        The gradient with respect to L is ``2 * (G @ Z).T @ X``.
        """
        return self._evaluate(Z, c, want_grad=True)

    def _evaluate(self, Z, c, want_grad):
        n, k = self.targets.shape
        target_diff = Z[:, None, :] - Z[self.targets]  # (N, k, d)
        target_dist = np.einsum("imd,imd->im", target_diff, target_diff)
        value = float(np.vdot(self._pull_coef, target_dist))
        gz = np.zeros_like(Z) if want_grad else None
        target_coef = self._pull_coef.copy() if want_grad else None
        push = 0.0
        if c != 0:
            sq_norms = np.einsum("ij,ij->i", Z, Z)
            n_classes = len(self._members)
            for a in range(n_classes):
                for b in range(a + 1, n_classes):
                    push += self._cross_block(Z, sq_norms, target_dist, a, b, c, gz, target_coef)
        value += c * push
        if not want_grad:
            return value, None
        # Target pairs (i, T[i, m]) with coefficient a_im: gz_i += a (z_i - z_j), gz_j -= it.
        weighted = target_coef[:, :, None] * target_diff
        gz += weighted.sum(axis=1)
        d = Z.shape[1]
        scatter = (self.targets[:, :, None] * d + np.arange(d)).reshape(-1)
        gz -= np.bincount(scatter, weights=weighted.reshape(-1), minlength=n * d).reshape(n, d)
        return value, gz

    def _cross_block(self, Z, sq_norms, target_dist, a, b, c, gz, target_coef):
        """Push term between classes a and b (both directions); accumulates gradient.

        Only impostors inside the margin of at least one target neighbour
        contribute, so the triples are built for those (row, impostor) pairs only;
        after a few iterations most pairs are outside every margin.
        """
        rows_a, rows_b = self._members[a], self._members[b]
        z_a, z_b = Z[rows_a], Z[rows_b]
        cross = sq_norms[rows_a][:, None] + sq_norms[rows_b][None, :] - 2.0 * (z_a @ z_b.T)
        want_grad = gz is not None
        if want_grad:
            cross_coef = np.zeros_like(cross)
        push = 0.0
        k = self.n_neighbors
        for rows, weight, row_axis in (
            (rows_a, self._class_weight[a], 0),
            (rows_b, self._class_weight[b], 1),
        ):
            # threshold[i, m] = ||L(x_i - x_T[i,m])||^2 + 1; impostor l is active when
            # its distance is below the largest threshold of its row.
            threshold = target_dist[rows] + 1.0
            widest = threshold.max(axis=1)
            if row_axis == 0:
                row, imp = np.nonzero(cross < widest[:, None])
            else:
                imp, row = np.nonzero(cross < widest[None, :])
            if row.size == 0:
                continue
            margin = threshold[row] - cross[row, imp][:, None] if row_axis == 0 else (
                threshold[row] - cross[imp, row][:, None])
            slope = np.maximum(margin, 0.0)
            np.minimum(slope, 1.0, out=slope)
            # sum h = sum slope * (margin - slope / 2)
            push += weight * (float(np.vdot(slope, margin)) - 0.5 * float(np.vdot(slope, slope)))
            if want_grad:
                scale = c * weight
                n_rows = threshold.shape[0]
                per_target = np.bincount(
                    (row[:, None] * k + np.arange(k)).reshape(-1),
                    weights=slope.reshape(-1),
                    minlength=n_rows * k,
                )
                target_coef[rows] += scale * per_target.reshape(n_rows, k)
                pair_coef = slope.sum(axis=1)
                pair_coef *= -scale
                if row_axis == 0:
                    cross_coef[row, imp] += pair_coef
                else:
                    cross_coef[imp, row] += pair_coef
        if want_grad:
            # Pairs (i in a, l in b) with symmetrised coefficient C_il.
            gz[rows_a] += cross_coef.sum(axis=1)[:, None] * z_a - cross_coef @ z_b
            gz[rows_b] += cross_coef.sum(axis=0)[:, None] * z_b - cross_coef.T @ z_a
        return push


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
        Precomputed structure for (X, y, n_neighbors).

    Returns
    -------
    value : float
        E(L).
    smooth_gradient : ndarray of shape (d, D)
        Gradient of the smooth part (pull + c * push), ``2 (G Z)^T X``.
    """
    if problem is None:
        problem = TripletProblem(X, y, n_neighbors)
    value, gz = problem.value_and_gz(X @ L.T, c)
    return value + lam * penalty(L), 2.0 * gz.T @ X
