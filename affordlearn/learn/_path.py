"""Warm-started regularisation path of LMCA-R and the cross-validated wrapper."""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.model_selection import StratifiedKFold, check_cv
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted, check_X_y, validate_data

from affordlearn.learn._lmca import (
    LMCAClassifier,
    check_n_components,
    check_not_constant,
    encode_labels,
    knn_vote_share,
    label_text,
    sort_by_class,
)
from affordlearn.learn._objective import TripletProblem
from affordlearn.learn._solver import (
    cold_start,
    pca_components,
    single_blas_thread,
    solve_path,
)


def _sorted_lams(lams):
    lams = np.asarray(lams, dtype=float).reshape(-1)
    if lams.size == 0 or not np.isfinite(lams).all() or (lams < 0).any():
        raise ValueError(f"lams must be a non-empty sequence of finite values >= 0, got {lams}")
    order = np.argsort(lams, kind="stable")
    return lams, order


def lmca_path(
    X,
    y,
    *,
    lams,
    c=1.0,
    n_components=3,
    n_neighbors=3,
    max_iter=300,
    tol=1e-5,
    init_components=None,
):
    """LMCA-R solutions along a warm-started path over lambda.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_features)
        Standardised samples.
    y : array-like of shape (n_samples,)
        Class labels.
    lams : sequence of float
        Penalty weights; solved in ascending order, each from the previous solution.
    c : float, default=1.0
        Push weight.
    n_components, n_neighbors, max_iter, tol
        As in :class:`LMCA`.
    init_components : ndarray of shape (n_components, n_features), optional
        Start of the path; default: the scaled PCA projection.

    Returns
    -------
    components : ndarray of shape (len(lams), n_components, n_features)
        ``components[i]`` is the solution for ``lams[i]`` (the given order).
    """
    X, y = check_X_y(X, y, dtype=np.float64, ensure_min_samples=2)
    lams, order = _sorted_lams(lams)
    _, y_index = encode_labels(y, n_neighbors)
    n_components = check_n_components(n_components, X.shape[1])
    check_not_constant(X)
    X_sorted, y_sorted = sort_by_class(X, y_index)
    with single_blas_thread():
        problem = TripletProblem(X_sorted, y_sorted, n_neighbors)
        cold = init_components is None
        if cold:
            direction = pca_components(X_sorted, n_components)
            start = cold_start(X_sorted, problem, direction, c=c, lam=lams[order[0]])
        else:
            start = np.asarray(init_components, dtype=float)
            if start.shape != (n_components, X.shape[1]):
                raise ValueError(
                    f"init_components has shape {start.shape}; expected "
                    f"({n_components}, {X.shape[1]})"
                )
        results = solve_path(
            X_sorted, problem, start, c=c, lams=lams[order], max_iter=max_iter, tol=tol,
            cold=cold,
        )
    out = np.empty((lams.size, n_components, X.shape[1]))
    out[order] = np.stack([result.components for result in results])
    return out


def f1_score_index(y_true, y_pred, n_classes):
    """F1 of class 1 for two classes, macro F1 otherwise (integer labels).

    A class that is never predicted nor present scores 0, as does an undefined F1.
    """
    classes = [1] if n_classes == 2 else range(n_classes)
    scores = []
    for label in classes:
        true_pos = np.sum((y_pred == label) & (y_true == label))
        predicted = np.sum(y_pred == label)
        actual = np.sum(y_true == label)
        denom = predicted + actual
        scores.append(2.0 * true_pos / denom if denom > 0 else 0.0)
    return float(np.mean(scores))


class LMCACV(ClassifierMixin, BaseEstimator):
    """LMCA-R with ``c`` and ``lam`` chosen by stratified k-fold cross-validated F1.

    For every fold the target neighbours and the PCA start are computed once; for
    every ``c`` the ``lams`` are solved as one warm-started path (ascending), and
    each solution is scored by the F1 of k-NN in its projected space on the
    held-out fold (F1 of the second class for binary labels, macro F1 otherwise).
    The chosen pair is the most regularised one (largest ``lam / c``) whose mean
    F1 is within one standard error of the best (see ``_choose``).
    The chosen pair is then refitted on all the data by a fresh
    :class:`LMCAClassifier` (``best_estimator_``), whose cold start already
    continues from smaller penalties (on the synthetic dataset its test F1 and
    sparsity matched a refit along the CV path, at a third of the cost).

    Default grids. What sets the sparsity is mainly ``lam / c``: the push term
    sums ``w_i h(.)`` over ``N k N_other`` triples (tens of thousands at N ~ 150-190,
    the inner folds of a 70/30 split of ~266 captures), so on standardised inputs
    the column gradients at a solution are of order 10^2-10^4 per unit of ``c``.
    ``lams = (100, 1000, 10000)`` with ``cs = (0.1, 1, 10)`` covers ``lam / c``
    from 10 (most columns kept) to 10^5 (every column removed) in decades, while
    ``c`` also moves the pull/push balance. Smaller penalties are left out: with
    N < D the lightly penalised objective keeps decreasing as the map overfits,
    so those solves run to ``max_iter`` (a third of the CV time for ``lam = 10``)
    and on the benchmark data they were never better.

    Parameters
    ----------
    cs : sequence of float, default=(0.1, 1.0, 10.0)
        Push weights to try.
    lams : sequence of float, default=(100.0, 1000.0, 10000.0)
        Penalty weights to try.
    cv : int or cross-validation splitter, default=5
        An int means ``StratifiedKFold(cv, shuffle=True, random_state=random_state)``.
    n_components, n_neighbors, max_iter, tol
        As in :class:`LMCA`; ``max_iter`` bounds the refit.
    cv_max_iter : int or None, default=None
        Iterations per solve of the cross-validation paths (None: ``max_iter``).
        The folds only rank the grid and every solve starts from its neighbour's
        solution, so a small budget suffices: on the synthetic dataset 30 chose
        pairs whose refits scored as well as with 100, at half the cost.
    random_state : int, RandomState instance or None, default=None
        Shuffling of the folds.

    Attributes
    ----------
    best_c_, best_lam_ : float
        The chosen parameters.
    best_score_ : float
        Mean cross-validated F1 of the chosen pair (within one standard error of
        the highest mean F1 of the grid).
    cv_results_ : dict of ndarray
        ``c``, ``lam``, ``mean_f1``, ``std_f1`` (one entry per grid pair) and
        ``fold_f1`` (pairs x folds).
    best_estimator_ : LMCAClassifier
        Refitted on all the data with the chosen pair.
    classes_ : ndarray
    components_ : ndarray of shape (n_components, n_features)
    selected_features_ : ndarray of int
    """

    _parameter_constraints: dict = {
        "cs": ["array-like"],
        "lams": ["array-like"],
        "cv": ["cv_object"],
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "cv_max_iter": [Interval(Integral, 1, None, closed="left"), None],
        "tol": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        cs=(0.1, 1.0, 10.0),
        lams=(100.0, 1000.0, 10000.0),
        cv=5,
        n_components=3,
        n_neighbors=3,
        max_iter=300,
        cv_max_iter=None,
        tol=1e-5,
        random_state=None,
    ):
        self.cs = cs
        self.lams = lams
        self.cv = cv
        self.n_components = n_components
        self.n_neighbors = n_neighbors
        self.max_iter = max_iter
        self.cv_max_iter = cv_max_iter
        self.tol = tol
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Cross-validate the grid, then refit the best pair on all the data.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Standardised samples.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : LMCACV
        """
        X, y = validate_data(self, X, y, ensure_min_samples=2, dtype=np.float64)
        classes, y_index = encode_labels(y, self.n_neighbors)
        n_components = check_n_components(self.n_components, X.shape[1])
        check_not_constant(X)
        cs = np.asarray(self.cs, dtype=float).reshape(-1)
        if cs.size == 0 or not np.isfinite(cs).all() or (cs < 0).any():
            raise ValueError(f"cs must be a non-empty sequence of finite values >= 0, got {cs}")
        lams, lam_order = _sorted_lams(self.lams)
        if isinstance(self.cv, Integral):
            splitter = StratifiedKFold(self.cv, shuffle=True, random_state=self.random_state)
        else:
            splitter = check_cv(self.cv, y_index, classifier=True)
        folds = list(splitter.split(X, y_index))
        for number, (train, _) in enumerate(folds):
            counts = np.bincount(y_index[train], minlength=classes.size)
            if counts.min() < self.n_neighbors + 1:
                smallest = label_text(classes[np.argmin(counts)])
                raise ValueError(
                    f"cross-validation fold {number} trains on {counts.min()} samples of class "
                    f"{smallest}; n_neighbors={self.n_neighbors} needs at least "
                    f"{self.n_neighbors + 1}: use fewer folds or more samples"
                )
        fold_f1 = np.empty((cs.size, lams.size, len(folds)))
        with single_blas_thread():
            for number, (train, test) in enumerate(folds):
                fold_f1[:, :, number] = self._score_fold(
                    X[train], y_index[train], X[test], y_index[test], cs, lams, lam_order,
                    n_components, classes.size,
                )
            mean_f1 = fold_f1.mean(axis=2)
            best_c_index, best_lam_index = self._choose(fold_f1, cs, lams)
        best_c, best_lam = float(cs[best_c_index]), float(lams[best_lam_index])
        # A fresh estimator with the chosen pair, as GridSearchCV refits: the same fit as
        # LMCAClassifier(c=best_c, lam=best_lam).fit(X, y), so the map of a chosen pair
        # can be reproduced (or refitted at another n_components) without the grid.
        self.best_estimator_ = LMCAClassifier(
            n_components=n_components,
            n_neighbors=self.n_neighbors,
            c=best_c,
            lam=best_lam,
            max_iter=self.max_iter,
            tol=self.tol,
        ).fit(X, y)
        grid_c, grid_lam = np.meshgrid(cs, lams, indexing="ij")
        self.cv_results_ = {
            "c": grid_c.reshape(-1),
            "lam": grid_lam.reshape(-1),
            "mean_f1": mean_f1.reshape(-1),
            "std_f1": fold_f1.std(axis=2).reshape(-1),
            "fold_f1": fold_f1.reshape(cs.size * lams.size, len(folds)),
        }
        self.best_c_, self.best_lam_ = best_c, best_lam
        self.best_score_ = float(mean_f1[best_c_index, best_lam_index])
        self.classes_ = classes
        return self

    def _score_fold(self, X_train, y_train, X_test, y_test, cs, lams, lam_order, n_components,
                    n_classes):
        """F1 on the held-out part for every (c, lam); shape (len(cs), len(lams))."""
        X_sorted, y_sorted = sort_by_class(X_train, y_train)
        problem = TripletProblem(X_sorted, y_sorted, self.n_neighbors)
        direction = pca_components(X_sorted, n_components)
        scores = np.empty((cs.size, lams.size))
        for c_index, c in enumerate(cs):
            start = cold_start(X_sorted, problem, direction, c=c, lam=lams[lam_order[0]])
            path = solve_path(
                X_sorted, problem, start, c=c, lams=lams[lam_order],
                max_iter=self.max_iter if self.cv_max_iter is None else self.cv_max_iter,
                tol=self.tol, cold=True,
            )
            for lam_index, result in zip(lam_order, path):
                components = result.components
                vote = knn_vote_share(
                    X_sorted @ components.T, y_sorted, X_test @ components.T,
                    self.n_neighbors, n_classes,
                )
                scores[c_index, lam_index] = f1_score_index(y_test, np.argmax(vote, axis=1),
                                                            n_classes)
        return scores

    @staticmethod
    def _choose(fold_f1, cs, lams):
        """The one-standard-error rule (Hastie et al., ESL 7.10), towards sparsity.

        Among the pairs whose mean F1 is within one standard error (over folds)
        of the best mean F1, take the most regularised: the largest lam / c, then
        the largest lam, then the smallest c. Mean F1s of neighbouring grid points
        differ by less than their fold-to-fold noise, and the point of LMCA-R is
        the features it keeps.
        """
        mean_f1 = fold_f1.mean(axis=2)
        best = np.unravel_index(np.argmax(mean_f1), mean_f1.shape)
        standard_error = fold_f1[best].std() / np.sqrt(fold_f1.shape[2])
        candidates = np.argwhere(mean_f1 >= mean_f1[best] - standard_error - 1e-12)

        def preference(pair):
            c, lam = cs[pair[0]], lams[pair[1]]
            ratio = lam / c if c > 0 else np.inf
            return (-ratio, -lam, c)

        return min(candidates, key=preference)

    def predict(self, X):
        """Predict with ``best_estimator_``."""
        check_is_fitted(self)
        return self.best_estimator_.predict(X)

    def predict_proba(self, X):
        """k-NN vote shares of ``best_estimator_``."""
        check_is_fitted(self)
        return self.best_estimator_.predict_proba(X)

    @property
    def components_(self):
        """The map of ``best_estimator_``."""
        check_is_fitted(self)
        return self.best_estimator_.components_

    @property
    def selected_features_(self):
        """Non-zero columns of ``best_estimator_``'s map."""
        check_is_fitted(self)
        return self.best_estimator_.selected_features_

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        return tags
