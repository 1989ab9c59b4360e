"""The paper's baselines: kNN and linear SVM with the PCA dimension chosen by cross-validation.

Paper, Experiments/Classification: "For the kNN and SVMs, we also cross-validate against a PCA
projection between 0-min(dim(X), 20) dimensions where 0 means no PCA is performed", k = 3, and a
linear-kernel LibSVM. The grid is p in {0, 1, ..., p_max}, so a naive search refits 21 models per
fold. Two facts make the whole grid cost about one fit per fold:

- PCA to p components is the first p columns of PCA to p_max components (same SVD), so PCA is
  fitted once per fold and sliced;
- squared distances and linear kernels are sums over the projected coordinates, so the p-th
  distance / Gram matrix is the (p-1)-th plus one rank-one term. kNN then needs only a sort per p.

The SVM is an L2-loss SVM by Newton steps (default) or LibSVM's hinge-loss C-SVC (``svm_loss=hinge``,
the paper's, slower when classes overlap) on the precomputed linear kernel. The L2-loss SVM is solved
on the N x N kernel without PCA (D > N there: :func:`l2svm_fit_kernel`) and on the p projected
coordinates with it (:func:`l2svm_fit_primal`: a (p + 1)-square system per step where the kernel's is
N-square): the same Newton iterates, so the same optimum, for a fifth of the cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.svm import SVC

from affordlearn.evaluation.metrics import f1_score
# one kNN vote: LMCAClassifier's neighbour order (distance, then index) and tally
from affordlearn.learn._lmca import distance_vote_shares
from affordlearn.learn._solver import principal_axes  # one PCA: LMCA-R's start uses it too


def pca_grid(n_features: int, max_components: int) -> list[int]:
    """The paper's grid {0 (no PCA), 1, ..., min(D, max_components)}."""
    return list(range(0, min(int(n_features), int(max_components)) + 1))


def squared_distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    sq = (A * A).sum(1)[:, None] + (B * B).sum(1)[None, :] - 2.0 * A @ B.T
    return np.maximum(sq, 0.0)


try:  # LibSVM itself, as SVC calls it: SVC's input validation costs more than the fit at N ~ 150
    from sklearn.svm import _libsvm

    _libsvm.set_verbosity_wrap(0)  # SVC does this before every fit; LibSVM prints otherwise
except ImportError:  # pragma: no cover - a future scikit-learn without the private module
    _libsvm = None

_NO_WEIGHTS = np.empty(0, dtype=np.float64)


def _fit_predict_libsvm(K_train: np.ndarray, y_train: np.ndarray, K_query: np.ndarray, C: float) -> np.ndarray:
    """Hinge-loss SVM via LibSVM on a precomputed kernel: ``SVC(kernel="precomputed", C=C)``."""
    if _libsvm is None:  # pragma: no cover
        return SVC(kernel="precomputed", C=C).fit(K_train, y_train.astype(int)).predict(K_query).astype(bool)
    K_train = np.ascontiguousarray(K_train, dtype=np.float64)
    K_query = np.ascontiguousarray(K_query, dtype=np.float64)
    support, sv, n_class_sv, dual, intercept, prob_a, prob_b, _, _ = _libsvm.fit(
        K_train, y_train.astype(np.float64), svm_type=0, kernel="precomputed", C=float(C), tol=1e-3,
        class_weight=_NO_WEIGHTS, sample_weight=_NO_WEIGHTS, shrinking=1, probability=0, cache_size=200.0,
        max_iter=-1, random_seed=0,
    )
    pred = _libsvm.predict(K_query, support, sv, n_class_sv, dual, intercept, prob_a, prob_b,
                           svm_type=0, kernel="precomputed", class_weight=_NO_WEIGHTS)
    return pred > 0.5


def _l2svm_objective(K: np.ndarray, y: np.ndarray, beta: np.ndarray, b: float, C: float) -> float:
    f = K @ beta + b
    slack = np.maximum(0.0, 1.0 - y * f)
    return 0.5 * float(beta @ K @ beta) + C * float(slack @ slack)


def l2svm_fit_kernel(
    K: np.ndarray, y: np.ndarray, C: float, max_iter: int = 100, active: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Squared-hinge (L2-loss) SVM with an unregularised bias, solved in the primal by Newton steps.

    Minimises ``1/2 ||w||^2 + C sum_i max(0, 1 - y_i (w.x_i + b))^2`` with ``w = sum_i beta_i x_i``
    (Chapelle 2007, "Training a support vector machine in the primal"): for the current set S of
    margin violators the optimum solves ``[[K_SS + I / 2C, 1], [1^T, 0]] [beta_S; b] = [y_S; 0]``;
    each such solution is a Newton step, taken with a backtracking line search, until S is stable.
    The objective is a convex piecewise quadratic, so this converges, in a handful of steps at
    N ~ 150: far fewer than the SMO iterations LibSVM needs when the classes overlap.

    Parameters
    ----------
    K : ndarray (n, n), the linear kernel (Gram matrix) of the training samples
    y : ndarray (n,) of {-1, +1}
    C : float > 0
    active : ndarray of bool (n,), optional
        First guess of the margin violators (e.g. those of a nearby problem); default: all.

    Returns
    -------
    beta : ndarray (n,), b : float — decision function ``K_query @ beta + b``.
    """
    n = K.shape[0]
    beta, b = np.zeros(n), 0.0
    active = np.ones(n, dtype=bool) if active is None or not np.any(active) else np.asarray(active, dtype=bool)
    objective = _l2svm_objective(K, y, beta, b, C)
    for _ in range(max_iter):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        system = np.zeros((idx.size + 1, idx.size + 1))
        system[:-1, :-1] = K[np.ix_(idx, idx)] + np.eye(idx.size) / (2.0 * C)
        system[:-1, -1] = 1.0
        system[-1, :-1] = 1.0
        try:
            solution = np.linalg.solve(system, np.r_[y[idx], 0.0])
        except np.linalg.LinAlgError:
            solution = np.linalg.lstsq(system, np.r_[y[idx], 0.0], rcond=None)[0]
        target = np.zeros(n)
        target[idx] = solution[:-1]
        step_beta, step_b = target - beta, solution[-1] - b
        t = 1.0
        while True:
            candidate = _l2svm_objective(K, y, beta + t * step_beta, b + t * step_b, C)
            if candidate <= objective + 1e-12 * max(1.0, abs(objective)) or t < 1e-6:
                break
            t *= 0.5
        beta, b, objective = beta + t * step_beta, b + t * step_b, candidate
        new_active = y * (K @ beta + b) < 1.0
        if t == 1.0 and np.array_equal(new_active, active):
            break
        active = new_active
    return beta, float(b)


def l2svm_fit_primal(
    Z: np.ndarray, y: np.ndarray, C: float, max_iter: int = 100, active: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """:func:`l2svm_fit_kernel`'s SVM and Newton steps on the coordinates ``Z`` (n x p) themselves.

    For the margin violators S the optimum solves ``[[Z_S^T Z_S + I / 2C, Z_S^T 1], [1^T Z_S, |S|]]
    [w; b] = [Z_S^T y_S; 1^T y_S]``, the kernel form's system with ``w = Z^T beta``; each solution is
    a Newton step with the same backtracking line search and stopping rule. Returns (w (p,), b).
    """
    n, p = Z.shape
    w, b = np.zeros(p), 0.0
    active = np.ones(n, dtype=bool) if active is None or not np.any(active) else np.asarray(active, dtype=bool)

    def objective(w: np.ndarray, b: float) -> tuple[float, np.ndarray]:
        f = Z @ w + b
        slack = np.maximum(0.0, 1.0 - y * f)
        return 0.5 * float(w @ w) + C * float(slack @ slack), f

    value, f = objective(w, b)
    for _ in range(max_iter):
        if not active.any():
            break
        Z_s, y_s = Z[active], y[active]
        system = np.empty((p + 1, p + 1))
        system[:p, :p] = Z_s.T @ Z_s
        system[:p, :p].flat[:: p + 1] += 1.0 / (2.0 * C)
        system[:p, p] = system[p, :p] = Z_s.sum(axis=0)
        system[p, p] = Z_s.shape[0]
        rhs = np.r_[Z_s.T @ y_s, y_s.sum()]
        try:
            solution = np.linalg.solve(system, rhs)
        except np.linalg.LinAlgError:
            solution = np.linalg.lstsq(system, rhs, rcond=None)[0]
        step_w, step_b = solution[:p] - w, solution[p] - b
        t = 1.0
        while True:
            candidate, f_candidate = objective(w + t * step_w, b + t * step_b)
            if candidate <= value + 1e-12 * max(1.0, abs(value)) or t < 1e-6:
                break
            t *= 0.5
        w, b, value, f = w + t * step_w, b + t * step_b, candidate, f_candidate
        new_active = y * f < 1.0
        if t == 1.0 and np.array_equal(new_active, active):
            break
        active = new_active
    return w, float(b)


def _fit_predict_svm(
    K_train: np.ndarray,
    y_train: np.ndarray,
    K_query: np.ndarray,
    C: float,
    loss: str = "squared_hinge",
    warm: dict | None = None,
) -> np.ndarray:
    """Linear SVM on a precomputed linear kernel; one-class training predicts that class.

    ``loss="squared_hinge"``: the L2-loss SVM (as scikit-learn's ``LinearSVC``, bias not
    penalised) by primal Newton steps; ``loss="hinge"``: LibSVM's C-SVC, as the paper used.
    ``warm`` (a dict kept by the caller across a sequence of related kernels) carries the margin
    violators of the last solution into the next as the Newton start: the PCA grid's kernels
    differ by one rank-one term each.
    """
    y_train = np.asarray(y_train, dtype=bool)
    if y_train.all() or not y_train.any():
        return np.full(K_query.shape[0], bool(y_train[0]))
    if loss == "hinge":
        return _fit_predict_libsvm(K_train, y_train, K_query, C)
    if loss != "squared_hinge":
        raise ValueError(f"unknown SVM loss {loss!r}; expected 'squared_hinge' or 'hinge'")
    y_pm = np.where(y_train, 1.0, -1.0)
    K_train = np.asarray(K_train, dtype=np.float64)
    beta, b = l2svm_fit_kernel(K_train, y_pm, float(C), active=None if warm is None else warm.get("active"))
    if warm is not None:
        warm["active"] = y_pm * (K_train @ beta + b) < 1.0
    return np.asarray(K_query) @ beta + b > 0.0


def predictions_over_pca_grid(
    method: str,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_query: np.ndarray,
    ps: list[int],
    *,
    k: int = 3,
    C: float = 1.0,
    loss: str = "squared_hinge",
) -> np.ndarray:
    """Predictions on ``X_query`` of ``method`` ("knn" or "svm") for every PCA dimension in ``ps``.

    PCA is fitted on ``X_train`` only. p = 0 means the original features. A p larger than the
    rank available (N - 1 or D) uses all available components.

    Returns
    -------
    pred : ndarray of bool, shape (len(ps), n_query)
    """
    if method not in ("knn", "svm"):
        raise ValueError(f"unknown baseline method {method!r}; expected 'knn' or 'svm'")
    ps = [int(p) for p in ps]
    y_train = np.asarray(y_train, dtype=bool)
    out = np.zeros((len(ps), X_query.shape[0]), dtype=bool)
    p_max = max(ps)
    warm: dict = {}  # Newton start carried from one PCA dimension to the next

    def predict(M_train: np.ndarray, M_query: np.ndarray) -> np.ndarray:
        # M_* is a squared-distance matrix for kNN, a Gram matrix for the SVM.
        if method == "knn":
            return distance_vote_shares(M_query, y_train, k)[:, 1] * k > k / 2.0
        return _fit_predict_svm(M_train, y_train, M_query, C, loss, warm)

    def predict_primal(p: int) -> np.ndarray:  # the L2 SVM on the first p coordinates
        if y_train.all() or not y_train.any():
            return np.full(X_query.shape[0], bool(y_train[0]))
        y_pm = np.where(y_train, 1.0, -1.0)
        w, b = l2svm_fit_primal(Z_train[:, :p], y_pm, float(C), active=warm.get("active"))
        warm["active"] = y_pm * (Z_train[:, :p] @ w + b) < 1.0
        return Z_query[:, :p] @ w + b > 0.0

    if 0 in ps:
        if method == "knn":
            full = predict(None, squared_distances(X_query, X_train))
        else:
            full = predict(X_train @ X_train.T, X_query @ X_train.T)
        out[[i for i, p in enumerate(ps) if p == 0]] = full
    if p_max == 0:
        return out
    mean, components, _ = principal_axes(X_train, p_max)
    Z_train = (X_train - mean) @ components.T
    Z_query = (X_query - mean) @ components.T
    q = components.shape[0]
    primal = method == "svm" and loss == "squared_hinge"
    M_train = np.zeros((X_train.shape[0], X_train.shape[0]))
    M_query = np.zeros((X_query.shape[0], X_train.shape[0]))
    by_p: dict[int, np.ndarray] = {}
    for p in range(1, p_max + 1):
        if p <= q and not primal:
            zt, zq = Z_train[:, p - 1], Z_query[:, p - 1]
            if method == "knn":
                M_query += (zq[:, None] - zt[None, :]) ** 2
            else:
                M_train += np.outer(zt, zt)
                M_query += np.outer(zq, zt)
        if p in ps:
            if p > q and p - 1 in by_p:
                by_p[p] = by_p[p - 1]
            else:
                by_p[p] = predict_primal(min(p, q)) if primal else predict(M_train, M_query)
    for i, p in enumerate(ps):
        if p > 0:
            out[i] = by_p[p]
    return out


@dataclass(frozen=True)
class BaselineResult:
    """Outcome of one baseline on one split: chosen PCA dimension, CV F1 per p, test predictions."""

    p: int
    cv_f1: np.ndarray
    y_pred: np.ndarray


def cross_validated_baseline(
    method: str,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_test: np.ndarray,
    folds: list[tuple[np.ndarray, np.ndarray]],
    ps: list[int],
    *,
    k: int = 3,
    C: float = 1.0,
    loss: str = "squared_hinge",
) -> BaselineResult:
    """Choose p by mean F1 over the CV folds (the smallest p on ties), refit, predict the test split.

    Parameters
    ----------
    method : {"knn", "svm"}
    X_train, y_train : standardised training split and its labels
    X_test : standardised test split (same scaler)
    folds : list of (train indices, validation indices) into the training split
    ps : PCA dimensions to try (0 = none)
    """
    y_train = np.asarray(y_train, dtype=bool)
    cv_f1 = np.zeros(len(ps))
    for tr, va in folds:
        pred = predictions_over_pca_grid(method, X_train[tr], y_train[tr], X_train[va], ps, k=k, C=C, loss=loss)
        cv_f1 += np.array([f1_score(y_train[va], row) for row in pred])
    cv_f1 /= max(len(folds), 1)
    best = int(np.argmax(cv_f1))  # argmax returns the first maximum: the smallest p on ties
    p = int(ps[best])
    y_pred = predictions_over_pca_grid(method, X_train, y_train, X_test, [p], k=k, C=C, loss=loss)[0]
    return BaselineResult(p=p, cv_f1=cv_f1, y_pred=y_pred)
