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
        if members.size * members.size <= _DISTANCE_BLOCK:
            dist = sq_norms[:, None] + sq_norms[None, :] - 2.0 * (block @ block.T)
            np.fill_diagonal(dist, np.inf)
            targets[members] = members[_k_smallest_per_row(dist, n_neighbors)]
            continue
        # a large class: rows in blocks of about _ROW_BLOCK distances, so that memory stays
        # linear in N (a class of 25 000 would need a 5 GB matrix at once); in place, as
        # the temporaries of the expression above would be several such blocks
        rows_per_block = max(1, _ROW_BLOCK // members.size)
        block32 = block.astype(np.float32)
        for first in range(0, members.size, rows_per_block):
            rows = np.arange(first, min(first + rows_per_block, members.size))
            # in single precision: the product is most of a large fit's set-up (8.5e11 flops
            # for a class of 42 500), and the targets only need the order of the distances
            dist = (block32[rows] @ block32.T).astype(float)
            dist *= -2.0
            dist += sq_norms[rows, None]
            dist += sq_norms[None, :]
            dist[np.arange(rows.size), rows] = np.inf
            targets[members[rows]] = members[_k_smallest_per_row(dist, n_neighbors)]
    return targets


# Largest number of distances target_neighbors computes at once (128 MB): every class of up
# to 4096 members in one block, as before blocks existed, so small fits are unchanged.
_DISTANCE_BLOCK = 1 << 24
# Distances per block of rows for larger classes (32 MB).
_ROW_BLOCK = 1 << 22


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


#: Up to this many samples the push term runs over every (point, impostor) pair: exact, and
#: at these sizes faster than keeping an active set. Above it, ``impostors="auto"`` keeps an
#: active set of :data:`ACTIVE_IMPOSTORS` per point. The all-pairs pass costs N^2 per
#: iteration (0.33 s per fit at N = 1 000, D = 234; 7.5 s at 8 000).
EXACT_MAX_SAMPLES = 2000
#: Size of each point's active set under ``impostors="auto"`` above EXACT_MAX_SAMPLES.
ACTIVE_IMPOSTORS = 20
#: Where classes overlap in the map, a point can have far more impostors inside its margin
#: than its active set holds. The rest is estimated from a systematic sample of about this
#: many points of the other classes per point: every s-th point of each other class from a
#: per-point offset (s = ceil(points of other classes / IMPOSTOR_SAMPLE); s = 1, all of
#: them, for small N). Each sampled point outside the active set stands for
#: ``(N_b - active in b) / (sampled in b - active and sampled in b)`` of class b's points
#: outside it. Where the active set holds every impostor inside the margin, the sampled
#: ones outside it have a zero hinge and the objective is exact. The offsets differ from
#: point to point, so that the sampling errors of the points average out instead of
#: pulling every point towards the same few sampled positions.
IMPOSTOR_SAMPLE = 128
#: The active set of point i holds its nearest differently-labelled points (at most
#: ``n_impostors``) whose squared distance in the current map is below this factor times
#: i's largest target threshold ``max_j ||z_i - z_j||^2 + 1``. Farther ones have a zero
#: hinge by a wide margin and stay so until the next refresh; a factor above 1 leaves room
#: for the map to move between refreshes.
ACTIVE_RADIUS_FACTOR = 2.0


def resolve_impostors(impostors, n_samples):
    """``impostors`` ("auto", "all" or an int >= 1) -> None (all pairs) or the active-set size."""
    if isinstance(impostors, str):
        if impostors == "all":
            return None
        if impostors == "auto":
            return None if n_samples <= EXACT_MAX_SAMPLES else ACTIVE_IMPOSTORS
        raise ValueError(f"impostors must be 'auto', 'all' or an int >= 1, got {impostors!r}")
    if int(impostors) != impostors or impostors < 1:
        raise ValueError(f"impostors must be 'auto', 'all' or an int >= 1, got {impostors!r}")
    return int(impostors)


class TripletProblem:
    """Fixed structure of the LMCA-R objective for one training set.

    Holds the target neighbours, the class weights ``w_i = N / N_class(i)`` and the
    class boundaries (samples must be sorted by class, so that the impostor
    candidates of a point are contiguous ranges). The objective and the N x d
    matrix ``G Z`` come from one compiled pass over the (point, impostor) pairs
    (:func:`_objective_kernel`, or :func:`_active_set_kernel`).

    With ``n_impostors`` set, the push term runs over an active set instead of all
    pairs: for every point its nearest differently-labelled points in a given map
    (:meth:`refresh`), as large-scale LMNN does (Weinberger and Saul 2008). The
    objective is then the exact one restricted to those pairs, and equals it
    whenever the set holds every impostor with a non-zero hinge. Time and memory
    per evaluation are linear in N.

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs (standardised), sorted by class.
    y : ndarray of shape (N,)
        Integer class labels, non-decreasing, each class with more than
        `n_neighbors` members.
    n_neighbors : int
        Number of target neighbours k.
    n_impostors : int or None, default=None
        Active-set size per point; None: all pairs (exact).
    """

    def __init__(self, X, y, n_neighbors, n_impostors=None):
        y = np.asarray(y)
        if np.any(np.diff(y) < 0):
            raise ValueError("TripletProblem needs samples sorted by class")
        n_samples = y.shape[0]
        self.n_samples = n_samples
        self.n_neighbors = n_neighbors
        self.n_impostors = n_impostors
        self.targets = np.ascontiguousarray(target_neighbors(X, y, n_neighbors), dtype=np.int64)
        _, starts, counts = np.unique(y, return_index=True, return_counts=True)
        self.weights = np.repeat(n_samples / counts, counts).astype(float)
        self.class_bounds = np.append(starts, n_samples).astype(np.int64)
        self.row_class = np.repeat(np.arange(counts.size), counts).astype(np.int64)
        # The (point, impostor) pairs of the push term in CSR form: those of i are
        # impostor_index[ptr[i]:ptr[i + 1]], each with its weight impostor_weight (1 in the
        # active set, the sample's weight outside it). An empty ptr means all pairs.
        self.impostor_ptr = np.zeros(0, dtype=np.int64)
        self.impostor_index = np.zeros(0, dtype=np.int64)
        self.impostor_weight = np.zeros(0)
        self._active_ptr = self._active_index = None

    @property
    def push_degree(self):
        """Most impostor pairs a point takes part in, for the step-size bound."""
        return self.n_samples if self.n_impostors is None else 2 * self.n_impostors

    def refresh(self, Z):
        """Recompute the active set in the map `Z` (N x d); returns whether it changed.

        A no-op (False) for the all-pairs objective.
        """
        if self.n_impostors is None:
            return False
        ptr, index = active_impostors(Z, self.targets, self.class_bounds, self.n_impostors)
        changed = not (np.array_equal(ptr, self._active_ptr)
                       and np.array_equal(index, self._active_index))
        if changed or self.impostor_ptr.size == 0:
            self._active_ptr, self._active_index = ptr, index
            self.impostor_ptr, self.impostor_index, self.impostor_weight = _with_sample(
                ptr, index, self.row_class, self.class_bounds, IMPOSTOR_SAMPLE)
        return changed

    def value(self, Z, c, refresh=False):
        """Smooth part of the objective (pull + c * push) at projection `Z` (N x d).

        With `refresh`, the active set (if any) is first recomputed at `Z`.
        """
        Z = np.ascontiguousarray(Z, dtype=float)
        return self._kernel(Z, float(c), refresh, False, _EMPTY_GZ)

    def value_and_gz(self, Z, c, refresh=False):
        """Smooth part of the objective and ``G @ Z`` (N x d).

        The gradient with respect to L is ``2 * (G @ Z).T @ X``. With `refresh`, the
        active set (if any) is first recomputed at `Z`.
        """
        Z = np.ascontiguousarray(Z, dtype=float)
        gz = np.zeros_like(Z)
        return self._kernel(Z, float(c), refresh, True, gz), gz

    def _kernel(self, Z, c, refresh, want_grad, gz):
        # The two compiled kernels are called from here and from the solver's iteration
        # directly: behind one compiled dispatcher LLVM inlined the all-pairs kernel
        # differently, and fits moved in the last bits.
        if self.n_impostors is None:
            return _objective_kernel(Z, self.targets, self.weights, self.class_bounds,
                                     self.row_class, c, want_grad, gz)
        if refresh or self.impostor_ptr.size == 0:
            self.refresh(Z)
        return _active_set_kernel(Z, self.targets, self.weights, self.impostor_ptr,
                                  self.impostor_index, self.impostor_weight, c, want_grad, gz)


_EMPTY_GZ = np.zeros((0, 0))


def active_impostors(Z, targets, class_bounds, n_impostors):
    """The active set of every point in the map `Z`, in CSR form ``(ptr, index)``.

    For point i: its at most `n_impostors` nearest points of other classes whose squared
    distance is below ``ACTIVE_RADIUS_FACTOR * (max_j ||z_i - z_j||^2 + 1)`` (j its
    targets), nearest first. One k-d tree per class over the points of the other classes
    (the map has d dimensions, 3 by default), queried on one thread: time ~N log N, memory
    ~N * n_impostors, and the same result whatever the thread count.
    """
    from scipy.spatial import cKDTree

    Z = np.ascontiguousarray(Z, dtype=float)
    n = Z.shape[0]
    target_sq = np.einsum("imd,imd->im", Z[:, None, :] - Z[targets], Z[:, None, :] - Z[targets])
    radius_sq = ACTIVE_RADIUS_FACTOR * (target_sq.max(axis=1) + 1.0)
    counts = np.zeros(n, dtype=np.int64)
    found = []
    for b in range(class_bounds.size - 1):
        start, stop = int(class_bounds[b]), int(class_bounds[b + 1])
        others = np.concatenate([np.arange(start), np.arange(stop, n)])
        k = min(n_impostors, others.size)
        tree = cKDTree(Z[others])
        dist, nearest = tree.query(Z[start:stop], k=k, workers=1,
                                   distance_upper_bound=float(np.sqrt(radius_sq[start:stop].max())))
        dist, nearest = dist.reshape(stop - start, k), nearest.reshape(stop - start, k)
        keep = dist * dist < radius_sq[start:stop, None]  # also drops the misses (inf)
        counts[start:stop] = keep.sum(axis=1)
        found.append(others[nearest[keep]])  # row-major: by point, nearest first
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=ptr[1:])
    return ptr, np.concatenate(found).astype(np.int64)


@njit(cache=True)
def _with_sample(active_ptr, active_index, row_class, class_bounds, sample_size):
    """The pairs of the push term: each point's active set, then its systematic sample of
    the other classes outside it, each weighted by the share of its class it stands for
    (see :data:`IMPOSTOR_SAMPLE`)."""
    n = active_ptr.shape[0] - 1
    n_classes = class_bounds.shape[0] - 1
    active_of = np.full(n, -1, dtype=np.int64)  # active_of[l] == i: l in i's active set
    in_active = np.zeros(n_classes, dtype=np.int64)
    sampled_active = np.zeros(n_classes, dtype=np.int64)
    strides = np.empty(n_classes, dtype=np.int64)
    for b in range(n_classes):
        others = n - (class_bounds[b + 1] - class_bounds[b])
        strides[b] = max(1, (others + sample_size - 1) // sample_size)
    capacity = active_index.shape[0]
    for i in range(n):
        b = row_class[i]
        capacity += (n - (class_bounds[b + 1] - class_bounds[b])) // strides[b] + n_classes
    ptr = np.zeros(n + 1, dtype=np.int64)
    index = np.empty(capacity, dtype=np.int64)
    weight = np.empty(capacity)
    count = 0
    for i in range(n):
        stride = strides[row_class[i]]
        offset = (i * 2654435761) % stride  # Knuth's multiplicative hash: offsets spread out
        in_active[:] = 0
        sampled_active[:] = 0
        for p in range(active_ptr[i], active_ptr[i + 1]):
            l = active_index[p]
            b = row_class[l]
            active_of[l] = i
            in_active[b] += 1
            if (l - class_bounds[b]) % stride == offset:
                sampled_active[b] += 1
            index[count] = l
            weight[count] = 1.0
            count += 1
        for b in range(n_classes):
            if b == row_class[i]:
                continue
            size = class_bounds[b + 1] - class_bounds[b]
            n_sampled = (size - offset + stride - 1) // stride if offset < size else 0
            if n_sampled - sampled_active[b] <= 0:
                continue
            share = (size - in_active[b]) / (n_sampled - sampled_active[b])
            for l in range(class_bounds[b] + offset, class_bounds[b + 1], stride):
                if active_of[l] == i:
                    continue
                index[count] = l
                weight[count] = share
                count += 1
        ptr[i + 1] = count
    return ptr, index[:count].copy(), weight[:count].copy()


@njit(cache=True, fastmath=True)
def _pull_and_thresholds(Z, targets, weights, threshold):
    """The pull term ``sum_i w_i sum_m ||z_i - z_targets[i, m]||^2``; fills
    ``threshold[i, m]`` with that squared distance + 1 (an impostor closer than it
    violates the margin). Compiled into both objective kernels."""
    n, d = Z.shape
    pull = 0.0
    for i in range(n):
        for m in range(targets.shape[1]):
            j = targets[i, m]
            dist = 0.0
            for a in range(d):
                diff = Z[i, a] - Z[j, a]
                dist += diff * diff
            pull += weights[i] * dist
            threshold[i, m] = dist + 1.0
    return pull


@njit(cache=True, fastmath=True)
def _add_target_pairs(Z, targets, weights, target_coef, gz):
    """Add the target pairs' part of ``G @ Z`` into `gz`: pair (i, targets[i, m]) has
    coefficient ``w_i + target_coef[i, m]`` (the pull and the hinges it is the margin of)."""
    n, d = Z.shape
    for i in range(n):
        for m in range(targets.shape[1]):
            j = targets[i, m]
            coef = weights[i] + target_coef[i, m]
            for a in range(d):
                g = coef * (Z[i, a] - Z[j, a])
                gz[i, a] += g
                gz[j, a] -= g


# The two objective kernels are compiled for one signature each, eagerly. Called with a constant
# flag from the solver's compiled iteration, numba would otherwise build literal-specialised
# overloads (want_grad Literal[True] and Literal[False]) beside the Python callers' plain bool;
# with fastmath those rounded differently, and which of them a process ran depended on whether
# numba's cache was cold or warm: a fresh clone's fits differed from a warm one's in the 9th digit.
_F2, _I2 = "float64[:, ::1]", "int64[:, ::1]"
_ACTIVE_SET_SIGNATURE = (f"float64({_F2}, {_I2}, float64[::1], int64[::1], int64[::1], float64[::1], "
                         f"float64, boolean, {_F2})")
_ALL_PAIRS_SIGNATURE = f"float64({_F2}, {_I2}, float64[::1], int64[::1], int64[::1], float64, boolean, {_F2})"


@njit(_ACTIVE_SET_SIGNATURE, cache=True, fastmath=True)
def _active_set_kernel(Z, targets, weights, impostor_ptr, impostor_index, impostor_weight, c,
                       want_grad, gz):
    """:func:`_objective_kernel` with the push term over the listed (point, impostor) pairs:
    pair p = (i, l) contributes ``v_p w_i sum_j h(||z_i - z_j||^2 + 1 - ||z_i - z_l||^2)``
    (v_p its ``impostor_weight``).
    """
    n, d = Z.shape
    k = targets.shape[1]
    threshold = np.empty((n, k))
    target_coef = np.zeros((n, k))
    pull = _pull_and_thresholds(Z, targets, weights, threshold)
    push = 0.0
    if c != 0.0:
        slopes_m = np.empty(k)  # sum over i's impostors of v_p h'(margin_m), per target m
        for i in range(n):
            w_i = weights[i]
            # beyond the farthest target's threshold every hinge of the pair is zero: most
            # of the sampled pairs, skipped after their distance
            reach = threshold[i, 0]
            for m in range(1, k):
                reach = max(reach, threshold[i, m])
            slopes_m[:] = 0.0
            loss = 0.0
            for p in range(impostor_ptr[i], impostor_ptr[i + 1]):
                l = impostor_index[p]
                dist = 0.0
                for a in range(d):
                    diff = Z[i, a] - Z[l, a]
                    dist += diff * diff
                if dist >= reach:
                    continue
                v = impostor_weight[p]
                slopes = 0.0
                for m in range(k):
                    margin = threshold[i, m] - dist
                    slope = min(max(margin, 0.0), 1.0)
                    loss += v * slope * (margin - 0.5 * slope)
                    slopes += slope
                    slopes_m[m] += v * slope
                if want_grad:
                    coef = -c * w_i * v * slopes
                    for a in range(d):
                        g = coef * (Z[i, a] - Z[l, a])
                        gz[i, a] += g
                        gz[l, a] -= g
            push += w_i * loss
            for m in range(k):
                target_coef[i, m] = c * w_i * slopes_m[m]
    if want_grad:
        _add_target_pairs(Z, targets, weights, target_coef, gz)
    return pull + c * push


@njit(_ALL_PAIRS_SIGNATURE, cache=True, fastmath=True)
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
    threshold_nk = np.empty((n, k))
    pull = _pull_and_thresholds(Z, targets, weights, threshold_nk)
    threshold = np.ascontiguousarray(threshold_nk.T)
    target_coef = np.zeros((k, n))  # c * sum_l w_i h'(margin) per target pair
    gzT = np.zeros((d, n))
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
            for a in range(d):
                gz[i, a] += gzT[a, i]
        _add_target_pairs(Z, targets, weights, np.ascontiguousarray(target_coef.T), gz)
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
    # the active set (if the problem has one) is the one it holds; its first use sets it at L
    value, gz = problem.value_and_gz(X @ L.T, c)
    return value + lam * penalty(L), 2.0 * gz.T @ X
