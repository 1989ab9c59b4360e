"""Accelerated proximal gradient for LMCA-R, and its starting point.

FISTA (Beck and Teboulle 2009) with backtracking on the step size, the group
soft-threshold as proximal step, and an adaptive restart of the momentum whenever
the objective would go up (O'Donoghue and Candes 2015): the push term makes the
objective non-convex, and the restart keeps the iterates monotone.
"""

from dataclasses import dataclass

import numpy as np

from affordlearn.learn._objective import (
    _active_set_kernel,
    _objective_kernel,
    column_norms,
    njit,
    penalty,
)

# Backtracking: shrink the step by this factor until the quadratic upper bound holds;
# after an accepted step, try a slightly longer one next time (the local curvature
# of the objective drops as impostors leave the margins).
_STEP_SHRINK = 0.5
_STEP_GROW = 1.2
_MAX_BACKTRACKS = 60
# With an active set of impostors, it is recomputed in the current map every this many
# accepted iterations, and once more at convergence (which stands only if the set is unchanged).
ACTIVE_SET_REFRESH = 10


@dataclass
class SolverResult:
    """Outcome of :func:`minimize_lmca`."""

    components: np.ndarray
    objective: float
    n_iter: int
    step: float
    converged: bool


def initial_step(X, problem, c):
    """A step size below 1 / (Lipschitz constant of the smooth gradient) at L = 0.

    Near L = 0 the smooth part is the quadratic ``tr(L X^T G X L^T)`` with G the
    Laplacian of pull weights ``w_i`` and push weights ``c w_i`` (every impostor
    active: all N, or the active set's), so ``||X||_2^2 * max degree`` bounds its
    curvature; backtracking corrects it later, and the step grows when the bound
    is pessimistic.
    """
    x_norm_sq = _spectral_norm_sq(X)
    n_neighbors = problem.n_neighbors
    degree = problem.weights * n_neighbors * (1.0 + c * problem.push_degree)
    return 1.0 / (4.0 * x_norm_sq * float(degree.max()) + 1e-12)


def _spectral_norm_sq(X, n_iter=8):
    """Largest eigenvalue of X^T X by power iteration on the smaller Gram side."""
    gram_side = X if X.shape[0] <= X.shape[1] else X.T
    vec = np.ones(gram_side.shape[0]) / np.sqrt(gram_side.shape[0])
    estimate = 0.0
    for _ in range(n_iter):
        nxt = gram_side @ (gram_side.T @ vec)
        estimate = float(np.linalg.norm(nxt))
        if estimate == 0.0:
            return 0.0
        vec = nxt / estimate
    # power iteration underestimates; the factor keeps the step safe
    return 1.5 * estimate


def minimize_lmca(X, problem, L0, *, c, lam, max_iter, tol, step=None):
    """Minimise the LMCA-R objective from `L0` by FISTA with backtracking.

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs, in the sample order `problem` was built with.
    problem : TripletProblem
        Target neighbours and class structure of (X, y).
    L0 : ndarray of shape (d, D)
        Starting point.
    c, lam : float
        Push weight and group-penalty weight.
    max_iter : int
        Maximum number of proximal-gradient iterations.
    tol : float
        Stop when the relative decrease of the objective in one iteration is
        below `tol`.
    step : float, optional
        First step size to try (e.g. the last one of a previous fit on the same
        data); defaults to :func:`initial_step`.

    Returns
    -------
    SolverResult
    """
    if step is None:
        step = initial_step(X, problem, c)
    components, objective, n_iter, step, converged = _fista(
        np.ascontiguousarray(X, dtype=float),
        problem,
        np.array(L0, dtype=float, order="C", copy=True),
        float(c),
        float(lam),
        int(max_iter),
        float(tol),
        float(step),
    )
    return SolverResult(components, float(objective), int(n_iter), float(step), bool(converged))


@njit(cache=True)
def _group_penalty(L):
    total = 0.0
    for col in range(L.shape[1]):
        sq = 0.0
        for row in range(L.shape[0]):
            sq += L[row, col] * L[row, col]
        total += np.sqrt(sq)
    return total


@njit(cache=True)
def _prox_step(Y, grad, step, lam, out, kept):
    """out = group_soft_threshold(Y - step * grad, step * lam), column by column.

    Also lists the non-zero columns of `out` in ``kept[:n_kept]`` and returns
    ``(n_kept, penalty, linear, quadratic)``: the group penalty of `out`, and
    ``<grad, out - Y>`` and ``||out - Y||^2`` for the backtracking test, so that
    one pass over the columns serves the whole trial step.
    """
    threshold = step * lam
    n_kept = 0
    total_norm = 0.0
    linear = 0.0
    quadratic = 0.0
    for col in range(Y.shape[1]):
        sq = 0.0
        for row in range(Y.shape[0]):
            value = Y[row, col] - step * grad[row, col]
            out[row, col] = value
            sq += value * value
        norm = np.sqrt(sq)
        shrink = 1.0 - threshold / norm if norm > threshold else 0.0
        if shrink > 0.0:
            kept[n_kept] = col
            n_kept += 1
            total_norm += shrink * norm
        for row in range(Y.shape[0]):
            out[row, col] *= shrink
            delta = out[row, col] - Y[row, col]
            linear += grad[row, col] * delta
            quadratic += delta * delta
    return n_kept, total_norm, linear, quadratic


@njit(cache=True, fastmath=True)
def _project_kept(XT, L, kept, n_kept, ZT, Z):
    """Z = X[:, kept] @ L[:, kept].T from the transposed inputs XT (D x N).

    After a proximal step most columns of L are often zero (a half to three
    quarters at the lambdas `train` chooses): summing only the kept rows of XT
    then reads a fraction of X. Four columns per pass over each row of ZT halve
    the loads and stores of the single-column loop.
    """
    d, n = ZT.shape
    for a in range(d):
        z = ZT[a]
        for i in range(n):
            z[i] = 0.0
        r = 0
        while r + 3 < n_kept:
            c0, c1, c2, c3 = kept[r], kept[r + 1], kept[r + 2], kept[r + 3]
            w0, w1, w2, w3 = L[a, c0], L[a, c1], L[a, c2], L[a, c3]
            x0, x1, x2, x3 = XT[c0], XT[c1], XT[c2], XT[c3]
            for i in range(n):
                z[i] += (w0 * x0[i] + w1 * x1[i]) + (w2 * x2[i] + w3 * x3[i])
            r += 4
        while r < n_kept:
            col = kept[r]
            weight, x = L[a, col], XT[col]
            for i in range(n):
                z[i] += weight * x[i]
            r += 1
    for i in range(n):
        for a in range(d):
            Z[i, a] = ZT[a, i]


@njit(cache=True)
def _fista_iteration(L, L_prev, Z, Z_prev, beta, step, lam, X, XT, Y, ZY, gz, gradY,
                     L_new, Z_new, ZT, kept, targets, weights, class_bounds, row_class,
                     impostor_ptr, impostor_index, impostor_weight, c):
    """One FISTA iteration up to the accepted step; the caller updates the iterates.

    Extrapolates Y = L + beta (L - L_prev) (and, by linearity, ZY = X Y^T from Z
    and Z_prev), takes the smooth gradient ``2 (G ZY)^T X`` at Y, then shrinks
    the step until the proximal step L_new (with Z_new = X L_new^T) satisfies
    the sufficient-decrease test. One compiled call per iteration, because each
    call from Python costs a few microseconds.

    Returns
    -------
    f_Y, f_new, penalty_new, step : float
        Smooth objective at Y and at L_new, group penalty of L_new, and the
        accepted step size.
    """
    for row in range(L.shape[0]):
        for col in range(L.shape[1]):
            Y[row, col] = L[row, col] + beta * (L[row, col] - L_prev[row, col])
    for row in range(Z.shape[0]):
        for col in range(Z.shape[1]):
            ZY[row, col] = Z[row, col] + beta * (Z[row, col] - Z_prev[row, col])
            gz[row, col] = 0.0
    # the two kernels called directly (see TripletProblem._kernel)
    all_pairs = impostor_ptr.shape[0] == 0
    if all_pairs:
        f_Y = _objective_kernel(ZY, targets, weights, class_bounds, row_class, c, True, gz)
    else:
        f_Y = _active_set_kernel(ZY, targets, weights, impostor_ptr, impostor_index,
                                 impostor_weight, c, True, gz)
    for row in range(Z.shape[0]):
        for col in range(Z.shape[1]):
            gz[row, col] *= 2.0
    np.dot(gz.T, X, gradY)
    f_new, penalty_new = np.inf, np.inf
    for _ in range(_MAX_BACKTRACKS):
        n_kept, penalty_new, linear, quadratic = _prox_step(Y, gradY, step, lam, L_new, kept)
        # Z_new from the kept columns alone when they are under half of them, else
        # from BLAS (which reads all of X, but twice as fast per column)
        if 2 * n_kept < L_new.shape[1]:
            _project_kept(XT, L_new, kept, n_kept, ZT, Z_new)
        else:
            np.dot(X, L_new.T, Z_new)
        # value only: gz (already turned into gradY) is not touched
        if all_pairs:
            f_new = _objective_kernel(Z_new, targets, weights, class_bounds, row_class, c, False,
                                      gz)
        else:
            f_new = _active_set_kernel(Z_new, targets, weights, impostor_ptr, impostor_index,
                                       impostor_weight, c, False, gz)
        # sufficient decrease: f below its quadratic upper model at Y
        if f_new <= f_Y + linear + quadratic / (2.0 * step) + 1e-12 * abs(f_Y):
            break
        step *= _STEP_SHRINK
    return f_Y, f_new, penalty_new, step


def _fista(X, problem, L, c, lam, max_iter, tol, step):
    """The FISTA loop of :func:`minimize_lmca` around :func:`_fista_iteration`.

    The loop itself stays in Python: compiled as one function it took numba
    ~30 s to build on a first run, for ~20 us per iteration saved.

    With an active set of impostors (``problem.n_impostors``) the objective changes
    at every refresh of the set: the momentum is then reset and the objective taken
    afresh at L, so each stretch between refreshes is a monotone descent of its own.
    """
    targets, weights = problem.targets, problem.weights
    class_bounds, row_class = problem.class_bounds, problem.row_class
    active = problem.n_impostors is not None
    n, d = X.shape[0], L.shape[0]
    XT = np.ascontiguousarray(X.T)
    gz = np.zeros((n, d))
    gradY = np.empty_like(L)
    Y = np.empty_like(L)
    ZY = np.empty((n, d))
    ZT_work = np.empty((d, n))
    kept = np.empty(L.shape[1], dtype=np.int64)
    Z = np.empty((n, d))
    Z_new = np.empty((n, d))
    np.dot(X, L.T, out=Z)
    if active:
        problem.refresh(Z)
    since_refresh = 0
    objective = np.inf  # set at the first iteration, which has no momentum
    L_prev = L.copy()
    Z_prev = Z.copy()
    L_new = np.empty_like(L)
    momentum_t = 1.0
    converged = False
    n_iter = 0
    fresh = True  # the objective at L is not known yet (first iteration, or a new active set)
    while n_iter < max_iter:
        if active and since_refresh >= ACTIVE_SET_REFRESH:
            since_refresh = 0
            if problem.refresh(Z):
                momentum_t, fresh = 1.0, True  # a new objective: no momentum from the old one
        n_iter += 1
        next_t = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * momentum_t * momentum_t))
        beta = max((momentum_t - 1.0) / next_t, 0.0)
        fY, f_new, penalty_new, step = _fista_iteration(
            L, L_prev, Z, Z_prev, beta, step, lam, X, XT, Y, ZY, gz, gradY,
            L_new, Z_new, ZT_work, kept, targets, weights, class_bounds, row_class,
            problem.impostor_ptr, problem.impostor_index, problem.impostor_weight, c,
        )
        if fresh:
            # beta is 0 here (momentum_t = 1), so Y = L and fY is the objective at L
            objective = fY + lam * _group_penalty(L)
            fresh = False
        objective_new = f_new + lam * penalty_new
        if objective_new > objective and beta > 0.0:
            # Momentum overshot: restart from L without it (the same iteration again).
            momentum_t = 1.0
            L_prev[:] = L
            Z_prev[:] = Z
            continue
        decrease = objective - objective_new
        L_prev, L, L_new = L, L_new, L_prev
        Z_prev, Z, Z_new = Z, Z_new, Z_prev
        objective = objective_new
        momentum_t = next_t
        step *= _STEP_GROW
        since_refresh += 1
        if decrease <= tol * max(abs(objective), 1e-300):
            if active and problem.refresh(Z):
                # converged on the set of an earlier map: it stands if the current map's set
                # gives the same objective (the pairs that changed have a zero hinge), else
                # the descent goes on with the new set
                since_refresh = 0
                refreshed = problem.value(Z, c) + lam * _group_penalty(L)
                if abs(refreshed - objective) > tol * max(abs(objective), 1e-300):
                    momentum_t, fresh = 1.0, True
                    continue
                objective = refreshed
            converged = True
            break
    return L, objective, n_iter, step, converged


# Directions of no variance carry no information; when a start needs more directions than
# X has, fixed random ones fill up (fixed: the start is part of the method, not of a seed).
_FILL_SEED = 1


def principal_axes(X, n_components):
    """Mean, leading principal axes (rows, orthonormal) and their variances of X: exact PCA.

    The one PCA of the package: LMCA-R's start (:func:`pca_components`) and the evaluation's
    PCA + kNN / SVM baselines both use it. With fewer samples than features (a CV fold of the
    paper's data: ~150 x 234, or x 1280 for the CNN embedding) the axes come from the
    eigenvectors of the N x N Gram matrix of the centred data, ``axis = Xc^T u / sqrt(eigenvalue)``:
    a fifth of the cost of the thin SVD at 150 x 1280, and as accurate for axes whose eigenvalue is
    far above rounding (otherwise, and when N >= D, the thin SVD is used). Signs follow
    scikit-learn's ``svd_flip``: each axis's largest |loading| is positive.

    Returns
    -------
    mean : ndarray of shape (D,)
    components : ndarray of shape (q, D), q = min(n_components, N, D)
    variances : ndarray of shape (q,), the squared singular values of the centred data
    """
    X = np.asarray(X, dtype=float)
    mean = X.mean(axis=0)
    centred = X - mean
    q = min(int(n_components), *centred.shape)
    components = None
    if 0 < q and centred.shape[0] < centred.shape[1]:
        eigenvalues, eigenvectors = np.linalg.eigh(centred @ centred.T)
        eigenvalues, eigenvectors = eigenvalues[::-1][:q], eigenvectors[:, ::-1][:, :q]
        if eigenvalues[-1] > 1e-8 * eigenvalues[0]:
            components = (eigenvectors.T @ centred) / np.sqrt(eigenvalues)[:, None]
            variances = eigenvalues
    if components is None:
        _, singular, vt = np.linalg.svd(centred, full_matrices=False)
        components, variances = vt[:q], singular[:q] ** 2
    signs = np.sign(components[np.arange(q), np.argmax(np.abs(components), axis=1)])
    signs[signs == 0] = 1.0
    return mean, components * signs[:, None], variances


def pca_components(X, n_components):
    """LMCA-R's start direction: the leading principal axes of X (:func:`principal_axes`).

    Axes of (numerically) no variance are replaced, as are the ones X is too small to have, by
    fixed random unit directions, so the start always has ``n_components`` rows.
    """
    _, components, variances = principal_axes(X, n_components)
    components = components[variances > 1e-16 * max(float(variances.max(initial=0.0)), 1e-300)]
    if components.shape[0] < n_components:
        extra = np.random.RandomState(_FILL_SEED).standard_normal(
            (n_components - components.shape[0], X.shape[1])
        )
        components = np.vstack([components, extra / np.linalg.norm(extra, axis=1, keepdims=True)])
    return components


def scale_to_objective(X, problem, direction, *, c, lam):
    """Scale `direction` (d x D) by the factor, from a log grid, that minimises E.

    Distances scale with the square of the factor, so the objective along the
    ray is cheap to scan; the margin of 1 in the objective fixes the natural
    scale, which PCA does not know.
    """
    Z = X @ direction.T
    target = Z[:, None, :] - Z[problem.targets]
    typical = float(np.median(np.einsum("imd,imd->im", target, target)))
    if typical <= 0.0:
        typical = float(np.mean(column_norms(direction) ** 2)) or 1.0
    pen = penalty(direction)
    best_scale, best_value = 1.0, np.inf
    sq_scales = np.logspace(-3.0, 1.0, 17) / typical
    # An active set (if any) for the whole ray: the nearest impostors are the same at every
    # scale, and the margin, which grows relative to the distances as the scale falls, admits
    # the most of them at the smallest; at larger scales the extra pairs have a zero hinge.
    problem.refresh(np.sqrt(sq_scales[0]) * Z)
    for sq_scale in sq_scales:
        scale = np.sqrt(sq_scale)
        value = problem.value(scale * Z, c) + lam * scale * pen
        if value < best_value:
            best_scale, best_value = scale, value
    return best_scale * direction


def lam_max_at_start(X, problem, direction, *, c):
    """The smallest lambda at which every column is zero at the start point.

    The start is `direction` scaled to the best smooth objective along its ray
    (:func:`scale_to_objective` with no penalty). Column j of L is zero at a
    minimiser of the first-order model of E around it exactly when
    ``lambda >= ||grad_j||_2``, so this is ``max_j ||grad_j||_2`` of the smooth
    gradient there: LMCA-R's counterpart of Lasso's ``alpha_max = max_j |x_j^T y| / n``.
    It grows with N (and with ``c``) as the objective's sums do, which is what
    makes a penalty expressed as a fraction of it carry from one data set to another.
    """
    start = scale_to_objective(X, problem, direction, c=c, lam=0.0)
    _, gz = problem.value_and_gz(X @ start.T, c, refresh=True)
    return float(column_norms(2.0 * (gz.T @ X)).max())


_BLAS_CONTROLLER = None


def single_blas_thread():
    """Context manager limiting BLAS to one thread (a fit is too small to share).

    The controller is built once: inspecting the loaded libraries costs more than
    a warm-started fit.
    """
    global _BLAS_CONTROLLER
    if _BLAS_CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _BLAS_CONTROLLER = ThreadpoolController()
    return _BLAS_CONTROLLER.limit(limits=1, user_api="blas")


# Penalty weights, as fractions of the first lambda, solved before it when a fit
# starts cold: L = 0 is a local minimum for every lambda > 0, and a strong
# penalty applied at once to the (non-discriminative) PCA start collapses it.
CONTINUATION = (1e-2, 1e-1)
# The warm-up solutions are discarded and only need to bring L near a
# discriminative map, so they are solved loosely and briefly (on the benchmark
# data, 20 iterations per stage gave the same F1 and support as 300. With 10, the synthetic
# dataset's Table 1 kept 40 % of the features instead of 37 % at the same F1).
_WARMUP_TOL = 1e-3
_WARMUP_MAX_ITER = 20


def solve_path(X, problem, start, *, c, lams, max_iter, tol, cold):
    """Solve `lams` (ascending) in turn, each from the previous solution.

    Small to large: L = 0 is a local minimum for every lambda > 0, so a path
    that started at a large lambda would stay at zero.

    Parameters
    ----------
    X : ndarray of shape (N, D)
        Inputs, in the sample order `problem` was built with.
    problem : TripletProblem
    start : ndarray of shape (d, D)
        Starting map.
    c : float
        Push weight.
    lams : sequence of float
        Penalty weights, ascending.
    max_iter, tol
        Per solve, as in :func:`minimize_lmca`.
    cold : bool
        `start` is not a solution of anything (PCA or random direction): the
        first lambda is then preceded by the :data:`CONTINUATION` warm-up.

    Returns
    -------
    results : list of SolverResult
        One per lambda; ``n_iter`` of the first includes the warm-up iterations.
    """
    components, step, warmup_iter = start, None, 0
    if cold and lams[0] > 0:
        for fraction in CONTINUATION:
            result = minimize_lmca(
                X, problem, components, c=c, lam=lams[0] * fraction,
                max_iter=min(max_iter, _WARMUP_MAX_ITER), tol=max(tol, _WARMUP_TOL), step=step,
            )
            components, step = result.components, result.step
            warmup_iter += result.n_iter
    results = []
    for lam in lams:
        result = minimize_lmca(
            X, problem, components, c=c, lam=lam, max_iter=max_iter, tol=tol, step=step
        )
        components, step = result.components, result.step
        results.append(result)
    results[0].n_iter += warmup_iter
    return results


def cold_start(X, problem, direction, *, c, lam):
    """The scaled starting map for a cold path whose first penalty is `lam`."""
    first = lam * CONTINUATION[0] if lam > 0 else 0.0
    return scale_to_objective(X, problem, direction, c=c, lam=first)
