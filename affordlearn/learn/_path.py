"""Warm-started regularisation path of LMCA-R and the cross-validated wrapper."""

from numbers import Integral, Real

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, ClassifierMixin, TransformerMixin, _fit_context
from sklearn.metrics import check_scoring
from sklearn.model_selection import StratifiedKFold, check_cv
from sklearn.utils._param_validation import Interval, StrOptions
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
from affordlearn.learn._objective import TripletProblem, column_norms, resolve_impostors
from affordlearn.learn._solver import (
    cold_start,
    lam_max_at_start,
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


def _class_sorted_problem(X, y, n_neighbors, n_components, impostors):
    """Validated samples sorted by class, their :class:`TripletProblem` and the checked
    n_components: the common start of :func:`lmca_path` and :func:`lmca_lam_max`."""
    X, y = check_X_y(X, y, dtype=np.float64, ensure_min_samples=2)
    _, y_index, _ = encode_labels(y, n_neighbors)
    n_components = check_n_components(n_components, X.shape[1])
    check_not_constant(X)
    X_sorted, y_sorted = sort_by_class(X, y_index)
    problem = TripletProblem(X_sorted, y_sorted, n_neighbors, resolve_impostors(impostors, X.shape[0]))
    return X_sorted, problem, n_components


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
    impostors="auto",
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
    impostors : "auto", "all" or int, default="auto"
        As in :class:`LMCA`.

    Returns
    -------
    components : ndarray of shape (len(lams), n_components, n_features)
        ``components[i]`` is the solution for ``lams[i]`` (the given order).
    """
    lams, order = _sorted_lams(lams)
    with single_blas_thread():
        X_sorted, problem, n_components = _class_sorted_problem(X, y, n_neighbors, n_components, impostors)
        cold = init_components is None
        if cold:
            direction = pca_components(X_sorted, n_components)
            start = cold_start(X_sorted, problem, direction, c=c, lam=lams[order[0]])
        else:
            start = np.asarray(init_components, dtype=float)
            if start.shape != (n_components, X_sorted.shape[1]):
                raise ValueError(
                    f"init_components has shape {start.shape}; expected "
                    f"({n_components}, {X_sorted.shape[1]})"
                )
        results = solve_path(
            X_sorted, problem, start, c=c, lams=lams[order], max_iter=max_iter, tol=tol,
            cold=cold,
        )
    out = np.empty((lams.size, n_components, X_sorted.shape[1]))
    out[order] = np.stack([result.components for result in results])
    return out


def f1_from_counts(true_pos, false_pos, false_neg):
    """F1 = 2 TP / (2 TP + FP + FN); 0 when that is 0/0 (also the evaluation's F1)."""
    denom = 2 * true_pos + false_pos + false_neg
    return 2.0 * true_pos / denom if denom else 0.0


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
        scores.append(f1_from_counts(true_pos, predicted - true_pos, actual - true_pos))
    return float(np.mean(scores))


def lmca_lam_max(X, y, *, c=1.0, n_components=3, n_neighbors=3, impostors="auto"):
    """The smallest lambda at which LMCA-R zeroes every column at its start point.

    LMCA-R's counterpart of Lasso's ``alpha_max``: the largest column norm of the
    smooth gradient at the PCA start scaled to the best objective along its ray.
    A penalty at least this large leaves no column in use at the start, and the
    useful penalties are fractions of it (``LMCA(lam="auto")``, ``LMCACV``'s grid).

    Parameters
    ----------
    X : array-like of shape (n_samples, n_features)
        Standardised samples.
    y : array-like of shape (n_samples,)
        Class labels.
    c : float, default=1.0
        Push weight.
    n_components, n_neighbors, impostors
        As in :class:`LMCA`.

    Returns
    -------
    lam_max : float
    """
    with single_blas_thread():
        X_sorted, problem, n_components = _class_sorted_problem(X, y, n_neighbors, n_components, impostors)
        direction = pca_components(X_sorted, n_components)
        return lam_max_at_start(X_sorted, problem, direction, c=float(c))


def lam_grid(lam_max, n_lams, eps):
    """``n_lams`` penalties log-spaced from `lam_max` down to ``eps * lam_max``, descending."""
    return lam_max * np.logspace(0.0, np.log10(eps), n_lams)


def fitted_classifier(components, X_train, y_train_index, classes, n_neighbors):
    """An :class:`LMCAClassifier` holding a given map, as if fitted on (X_train, y_train).

    Lets any scikit-learn scorer score a solution of the CV paths without refitting.
    """
    clf = LMCAClassifier(n_components=components.shape[0], n_neighbors=n_neighbors)
    clf.components_ = components
    clf.classes_ = classes
    clf.n_features_in_ = X_train.shape[1]
    clf.n_neighbors_ = n_neighbors
    clf.selected_features_ = np.flatnonzero(column_norms(components) > 0)
    clf._train_projected = X_train @ components.T
    clf._train_labels = y_train_index
    return clf


def _score_path(X_train, y_train, X_test, y_test, c, lams, direction, n_neighbors,
                max_iter, tol, classes, scorer, impostors, lam_max=None):
    """Scores and kept shares of one fold's warm-started path over `lams` (ascending) at `c`.

    ``lam_max`` (the full data's lam_max at `c`): `lams` are the full data's penalties, solved at
    the fold's own scale, ``lams * fold_lam_max / lam_max``, with the fold's lam_max computed on
    the triplet problem the path solves (built once per fold and c). None: `lams` as given.

    Why the fold's scale: the objective sums over triplets, so lam_max grows with N (on
    breast_cancer from 2 900 at N = 100 to 9 600 at N = 569): one absolute lambda is a stronger
    penalty on a fold's 80 % than on all the data, and the refit would be denser than the solution
    the folds chose. The grid is therefore a set of fractions of lam_max, solved in each fold as
    fractions of the fold's lam_max and refitted as fractions of the full data's (``lams_``,
    ``best_lam_``), as Lasso's data-normalised loss lets one alpha carry. A given ``lams`` is taken
    as it is, in folds and refit.
    """
    with single_blas_thread():
        X_sorted, y_sorted = sort_by_class(X_train, y_train)
        problem = TripletProblem(X_sorted, y_sorted, n_neighbors,
                                 resolve_impostors(impostors, X_sorted.shape[0]))
        if lam_max is not None:
            fold_max = lam_max_at_start(X_sorted, problem, direction, c=c)
            lams = lams * (fold_max / lam_max if lam_max > 0 else 1.0)
        start = cold_start(X_sorted, problem, direction, c=c, lam=lams[0])
        path = solve_path(X_sorted, problem, start, c=c, lams=lams, max_iter=max_iter, tol=tol,
                          cold=True)
        scores, kept = np.empty(len(lams)), np.empty(len(lams))
        for position, result in enumerate(path):
            components = result.components
            kept[position] = float(np.mean(column_norms(components) > 0))
            if scorer is None:
                vote = knn_vote_share(X_sorted @ components.T, y_sorted, X_test @ components.T,
                                      n_neighbors, classes.size)
                scores[position] = f1_score_index(y_test, np.argmax(vote, axis=1), classes.size)
            else:
                clf = fitted_classifier(components, X_sorted, y_sorted, classes, n_neighbors)
                scores[position] = scorer(clf, X_test, classes[y_test])
    return scores, kept


#: A refit keeping under this share of the columns its folds kept (mean) steps down the grid.
REFIT_MIN_KEPT_RATIO = 0.5


class LMCACV(TransformerMixin, ClassifierMixin, BaseEstimator):
    """LMCA-R with ``c`` and ``lam`` chosen by cross-validation, with GridSearchCV's habits.

    For every ``c`` the penalties form a log grid down from ``lam_max(c)`` (the
    smallest lambda that zeroes every column at the start, computed on all the
    data, as LassoCV's ``alpha_max``) to ``eps * lam_max(c)``, unless ``lams`` is
    given. The objective sums over triplets, so lam_max grows with N; each fold
    solves the same fractions of its own lam_max (``_score_path``), so that the
    refit on all the data is as sparse as the solution the folds chose. In every
    fold the target neighbours and the PCA start are computed
    once, the penalties of each ``c`` are solved as one warm-started path
    (ascending) and every solution is scored on the held-out part: by default the
    F1 of k-NN in its projected space (F1 of the second class for binary labels,
    macro F1 otherwise), else by ``scoring``. The chosen pair is the one with the
    best mean score (``selection="best"``, as GridSearchCV) or the most regularised
    one within one standard error of it (``"one_se"``, see ``_choose``), unless
    ``refit`` is a callable; it is refitted on all the data by a fresh
    :class:`LMCAClassifier` (``best_estimator_``).

    Default grid. ``lam_max`` at the start point is 2-3 decades above the useful
    penalties, because the push term falls sharply as the map separates the
    classes; ``n_lams=7`` and ``eps=1e-3`` cover that range in half decades (on the
    synthetic dataset, N ~ 150 per inner fold, it spans lambda ~ 30-30 000 at
    ``c = 1``: the earlier hand grid 10-300 is its lower end). Penalties near
    ``lam_max`` zero every column within a few iterations, so the top of the grid
    costs little.

    Parameters
    ----------
    cs : sequence of float, default=(0.1, 1.0)
        Push weights to try (see :class:`LMCA` for why ``c`` has no units). A weaker
        push than the earlier (1, 10): on breast_cancer (25 splits, paired with NCA) the
        grid (0.1, 1) scored -0.0006 (SE 0.0028) against NCA where (1, 10) scored -0.0031
        (0.0021), wine and digits gained 0.004-0.005, and on the synthetic dataset the
        best fixed pair of a 7 x 6 grid already had c = 0.1 (README, bench_lmca).
    lams : sequence of float or None, default=None
        Penalty weights to try for every ``c``; None: the grid from ``lam_max``.
    n_lams : int, default=7
        Number of penalties per ``c`` when ``lams`` is None.
    eps : float, default=1e-3
        Smallest penalty of the grid as a fraction of ``lam_max``.
    cv : int, cross-validation generator or iterable, default=5
        An int means ``StratifiedKFold(cv, shuffle=True, random_state=random_state)``;
        any scikit-learn splitter or iterable of (train, test) indices is accepted
        (``groups`` of :meth:`fit` is passed to it, as for ``GroupKFold``).
    scoring : str, callable or None, default=None
        A scikit-learn scorer (name or ``scorer(estimator, X, y)``) applied to an
        :class:`LMCAClassifier` holding each solution; None: the F1 described above.
    selection : {"best", "one_se"}, default="best"
        How the pair is chosen from the mean scores: the best (GridSearchCV's and
        LassoCV's rule), or the most regularised within one standard error of the
        best (ESL 7.10: sparser maps). On the paper's 23 affordances x 25 splits the
        best mean kept 37 % of the columns at mean F1 0.762, the one-SE rule 23 % at
        0.754 (SVM 0.757): the rule traded accuracy for sparsity the folds cannot
        tell apart.
    refit : bool or callable, default=True
        Refit the chosen pair on all the data. A callable takes ``cv_results_`` and
        returns the index of the pair to choose (GridSearchCV's convention). With
        False, the choice is made but nothing is refitted (no predict / transform).
    n_jobs : int or None, default=None
        Parallel (fold, c) paths via joblib; None means 1.
    n_components, n_neighbors, max_iter, tol, impostors
        As in :class:`LMCA`; ``max_iter`` bounds the refit.
    cv_max_iter : int or None, default=30
        Iterations per solve of the cross-validation paths (None: ``max_iter``).
        The folds only rank the grid and every solve starts from its neighbour's
        solution, so a small budget suffices: on the synthetic dataset 30 chose
        pairs whose refits scored as well as with 100, at half the cost.
    random_state : int, RandomState instance or None, default=None
        Shuffling of the folds when ``cv`` is an int.

    Attributes
    ----------
    best_params_ : dict
        ``{"c": ..., "lam": ...}`` of the chosen pair.
    best_index_ : int
        Its index in ``cv_results_``.
    best_c_, best_lam_ : float
        The chosen parameters.
    best_score_ : float
        Mean cross-validated score of the chosen pair.
    lam_max_ : ndarray of shape (len(cs),)
        ``lam_max`` per ``c`` on all the data (NaN when ``lams`` is given).
    lams_ : ndarray of shape (len(cs), n_lams)
        The penalties tried for each ``c``.
    cv_results_ : dict of ndarray
        One entry per (c, lam) pair, c-major: ``params``, ``param_c``, ``param_lam``,
        ``split<i>_test_score``, ``mean_test_score``, ``std_test_score``,
        ``rank_test_score``, ``split<i>_kept_share``, ``mean_kept_share`` and
        ``std_kept_share`` (share of the columns the fold's solution keeps).
    best_estimator_ : LMCAClassifier
        Refitted on all the data with the chosen pair (when ``refit``).
    refit_steps_ : int
        How many penalties the refit stepped down the grid because it kept under
        ``REFIT_MIN_KEPT_RATIO`` of the columns its folds kept (``_sparser_than_its_folds``).
    n_splits_ : int
    classes_ : ndarray
    components_ : ndarray of shape (n_components, n_features)
    selected_features_ : ndarray of int
    """

    _parameter_constraints: dict = {
        "cs": ["array-like"],
        "lams": ["array-like", None],
        "n_lams": [Interval(Integral, 1, None, closed="left")],
        "eps": [Interval(Real, 0, 1, closed="neither")],
        "cv": ["cv_object"],
        "scoring": [str, callable, None],
        "selection": [StrOptions({"best", "one_se"})],
        "refit": ["boolean", callable],
        "n_jobs": [Integral, None],
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "cv_max_iter": [Interval(Integral, 1, None, closed="left"), None],
        "tol": [Interval(Real, 0, None, closed="left")],
        "impostors": [StrOptions({"auto", "all"}), Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        cs=(0.1, 1.0),
        lams=None,
        n_lams=7,
        eps=1e-3,
        cv=5,
        scoring=None,
        selection="best",
        refit=True,
        n_jobs=None,
        n_components=3,
        n_neighbors=3,
        max_iter=100,
        cv_max_iter=30,
        tol=1e-5,
        impostors="auto",
        random_state=None,
    ):
        self.cs = cs
        self.lams = lams
        self.n_lams = n_lams
        self.eps = eps
        self.cv = cv
        self.scoring = scoring
        self.selection = selection
        self.refit = refit
        self.n_jobs = n_jobs
        self.n_components = n_components
        self.n_neighbors = n_neighbors
        self.max_iter = max_iter
        self.cv_max_iter = cv_max_iter
        self.tol = tol
        self.impostors = impostors
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, groups=None):
        """Cross-validate the grid, then refit the chosen pair on all the data.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Standardised samples.
        y : array-like of shape (n_samples,)
            Class labels.
        groups : array-like of shape (n_samples,), optional
            Group labels for a group-aware splitter (``GroupKFold``, ...).

        Returns
        -------
        self : LMCACV
        """
        X, y = validate_data(self, X, y, ensure_min_samples=2, dtype=np.float64)
        classes, y_index, _ = encode_labels(y, self.n_neighbors)
        n_components = check_n_components(self.n_components, X.shape[1])
        check_not_constant(X)
        cs = np.asarray(self.cs, dtype=float).reshape(-1)
        if cs.size == 0 or not np.isfinite(cs).all() or (cs < 0).any():
            raise ValueError(f"cs must be a non-empty sequence of finite values >= 0, got {cs}")
        if isinstance(self.cv, Integral):
            splitter = StratifiedKFold(self.cv, shuffle=True, random_state=self.random_state)
        else:
            splitter = check_cv(self.cv, y_index, classifier=True)
        folds = list(splitter.split(X, y_index, groups))
        for number, (train, _) in enumerate(folds):
            counts = np.bincount(y_index[train], minlength=classes.size)
            if counts.min() < self.n_neighbors + 1:
                smallest = label_text(classes[np.argmin(counts)])
                raise ValueError(
                    f"cross-validation fold {number} trains on {counts.min()} samples of class "
                    f"{smallest}; n_neighbors={self.n_neighbors} needs at least "
                    f"{self.n_neighbors + 1}: use fewer folds or more samples"
                )
        self.lam_max_, self.lams_ = self._grid(X, y_index, cs, n_components)
        scorer = None if self.scoring is None else check_scoring(self, self.scoring)
        budget = self.max_iter if self.cv_max_iter is None else self.cv_max_iter
        order = np.argsort(self.lams_, axis=1, kind="stable")
        jobs = [(number, c_index) for number in range(len(folds)) for c_index in range(cs.size)]
        with single_blas_thread():  # a fold's PCA start serves every c
            directions = [pca_components(sort_by_class(X[train], y_index[train])[0], n_components)
                          for train, _ in folds]
        outputs = Parallel(n_jobs=self.n_jobs)(
            delayed(_score_path)(
                X[folds[number][0]], y_index[folds[number][0]],
                X[folds[number][1]], y_index[folds[number][1]],
                float(cs[c_index]), self.lams_[c_index, order[c_index]], directions[number],
                self.n_neighbors, budget, self.tol, classes, scorer, self.impostors,
                lam_max=None if self.lams is not None else float(self.lam_max_[c_index]),
            )
            for number, c_index in jobs
        )
        fold_score = np.empty((cs.size, self.lams_.shape[1], len(folds)))
        fold_kept = np.empty_like(fold_score)
        for (number, c_index), (scores, kept) in zip(jobs, outputs):
            fold_score[c_index, order[c_index], number] = scores
            fold_kept[c_index, order[c_index], number] = kept
        self.cv_results_ = self._results(cs, fold_score, fold_kept)
        if callable(self.refit):
            best = int(self.refit(self.cv_results_))
        else:
            best = int(np.ravel_multi_index(self._choose(fold_score, cs, self.lams_, self.selection),
                                            fold_score.shape[:2]))
        self.best_index_ = best
        self.best_params_ = dict(self.cv_results_["params"][best])
        self.best_c_, self.best_lam_ = self.best_params_["c"], self.best_params_["lam"]
        self.best_score_ = float(self.cv_results_["mean_test_score"][best])
        self.n_splits_ = len(folds)
        self.classes_ = classes
        self.refit_steps_ = 0
        if self.refit:
            # A fresh estimator with the chosen pair, as GridSearchCV refits: the same fit as
            # LMCAClassifier(c=best_c, lam=best_lam).fit(X, y), so the map of a chosen pair
            # can be reproduced (or refitted at another n_components) without the grid.
            while True:
                self.best_estimator_ = LMCAClassifier(
                    n_components=n_components, n_neighbors=self.n_neighbors, c=self.best_c_,
                    lam=self.best_lam_, max_iter=self.max_iter, tol=self.tol,
                    impostors=self.impostors,
                ).fit(X, y)
                lower = self._sparser_than_its_folds(best, X.shape[1], fold_score.shape[:2])
                if lower is None or callable(self.refit):
                    break
                best, self.refit_steps_ = lower, self.refit_steps_ + 1
                self.best_index_ = best
                self.best_params_ = dict(self.cv_results_["params"][best])
                self.best_c_, self.best_lam_ = self.best_params_["c"], self.best_params_["lam"]
                self.best_score_ = float(self.cv_results_["mean_test_score"][best])
        return self

    def _sparser_than_its_folds(self, best, n_features, grid_shape):
        """The next smaller penalty at the same c when the refit keeps under REFIT_MIN_KEPT_RATIO
        of the columns its folds kept, else None.

        Near lam_max a solution is the few columns that enter first, and which those are can
        differ between the folds and all the data (on a planted 3-class set, the folds kept 4-5
        of 60 columns at lam_max, both planted ones among them; the refit kept one planted and
        one noise column). The folds' score then says nothing about the refit's map, so the
        refit steps down the grid to a penalty whose map the folds did represent. Only for the
        grid from lam_max (``lams=None``).
        """
        if self.lams is not None:
            return None
        c_index, lam_index = np.unravel_index(best, grid_shape)
        kept = self.best_estimator_.selected_features_.size / n_features
        if kept >= REFIT_MIN_KEPT_RATIO * self.cv_results_["mean_kept_share"][best] or lam_index + 1 >= grid_shape[1]:
            return None
        return int(np.ravel_multi_index((c_index, lam_index + 1), grid_shape))

    def _grid(self, X, y_index, cs, n_components):
        """(lam_max per c, penalties per c) on all the data."""
        if self.lams is not None:
            lams = np.asarray(self.lams, dtype=float).reshape(-1)
            if lams.size == 0 or not np.isfinite(lams).all() or (lams < 0).any():
                raise ValueError(
                    f"lams must be a non-empty sequence of finite values >= 0, got {lams}"
                )
            return np.full(cs.size, np.nan), np.tile(lams, (cs.size, 1))
        X_sorted, y_sorted = sort_by_class(X, y_index)
        with single_blas_thread():
            problem = TripletProblem(X_sorted, y_sorted, self.n_neighbors,
                                     resolve_impostors(self.impostors, X_sorted.shape[0]))
            direction = pca_components(X_sorted, n_components)
            lam_max = np.array([lam_max_at_start(X_sorted, problem, direction, c=float(c))
                                for c in cs])
        return lam_max, np.stack([lam_grid(value, self.n_lams, self.eps) for value in lam_max])

    def _results(self, cs, fold_score, fold_kept):
        """``cv_results_`` in GridSearchCV's layout, plus the share of columns kept."""
        n_pairs, n_folds = fold_score.shape[0] * fold_score.shape[1], fold_score.shape[2]
        grid_c = np.repeat(cs, fold_score.shape[1])
        grid_lam = self.lams_.reshape(-1)
        score = fold_score.reshape(n_pairs, n_folds)
        kept = fold_kept.reshape(n_pairs, n_folds)
        mean = score.mean(axis=1)
        results = {
            "params": [{"c": float(c), "lam": float(lam)} for c, lam in zip(grid_c, grid_lam)],
            "param_c": grid_c.copy(),
            "param_lam": grid_lam.copy(),
        }
        for number in range(n_folds):
            results[f"split{number}_test_score"] = score[:, number]
        results["mean_test_score"] = mean
        results["std_test_score"] = score.std(axis=1)
        # rank 1 is the best mean; ties share the lowest rank, as in GridSearchCV
        results["rank_test_score"] = (
            np.searchsorted(np.sort(-mean), -mean, side="left") + 1
        ).astype(np.int32)
        for number in range(n_folds):
            results[f"split{number}_kept_share"] = kept[:, number]
        results["mean_kept_share"] = kept.mean(axis=1)
        results["std_kept_share"] = kept.std(axis=1)
        return results

    @staticmethod
    def _choose(fold_score, cs, lams, selection):
        """The pair with the best mean score (``selection="best"``; of equal means the
        first in grid order: the first c, then down from lam_max), or by the one-standard-error
        rule (Hastie et al., ESL 7.10), towards sparsity (``"one_se"``).

        One SE: among the pairs whose mean score is within one standard error (over folds)
        of the best mean score, take the most regularised: the largest lam / c,
        then the largest lam, then the smallest c. Mean scores of neighbouring grid
        points differ by less than their fold-to-fold noise, and the point of
        LMCA-R is the features it keeps. `lams` is (len(cs), n_lams), or one
        sequence shared by every c.
        """
        lams = np.broadcast_to(np.asarray(lams, dtype=float), fold_score.shape[:2])
        mean = fold_score.mean(axis=2)
        best = np.unravel_index(np.argmax(mean), mean.shape)
        if selection == "best":
            return tuple(int(v) for v in best)
        standard_error = fold_score[best].std() / np.sqrt(fold_score.shape[2])
        candidates = np.argwhere(mean >= mean[best] - standard_error - 1e-12)

        def preference(pair):
            c, lam = cs[pair[0]], lams[pair[0], pair[1]]
            ratio = lam / c if c > 0 else np.inf
            return (-ratio, -lam, c)

        return tuple(int(v) for v in min(candidates, key=preference))

    def _fitted_estimator(self):
        check_is_fitted(self)
        if not hasattr(self, "best_estimator_"):
            raise AttributeError("LMCACV was fitted with refit=False: there is no best_estimator_")
        return self.best_estimator_

    def predict(self, X):
        """Predict with ``best_estimator_``."""
        return self._fitted_estimator().predict(X)

    def predict_proba(self, X):
        """k-NN vote shares of ``best_estimator_``."""
        return self._fitted_estimator().predict_proba(X)

    def transform(self, X):
        """Project X with ``best_estimator_``'s map: ``X @ components_.T``."""
        estimator = self._fitted_estimator()
        X = validate_data(estimator, X, reset=False)
        return X @ estimator.components_.T

    @property
    def components_(self):
        """The map of ``best_estimator_``."""
        return self._fitted_estimator().components_

    @property
    def selected_features_(self):
        """Non-zero columns of ``best_estimator_``'s map."""
        return self._fitted_estimator().selected_features_

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        return tags
