"""LMCA-R: Large Margin Component Analysis with a group-sparsity penalty.

The estimator of Hjelm et al. (2019), section "Learning": a linear map L (d x D)
under which the k nearest same-class neighbours of every point are pulled in and
points of other classes are pushed out of a unit margin, with
``lambda * sum_j ||L[:, j]||_2`` zeroing whole input columns (feature selection).
"""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import (
    BaseEstimator,
    ClassifierMixin,
    ClassNamePrefixFeaturesOutMixin,
    TransformerMixin,
    _fit_context,
)
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from affordlearn.learn._objective import TripletProblem, column_norms, resolve_impostors
from affordlearn.learn._solver import (
    cold_start,
    lam_max_at_start,
    pca_components,
    single_blas_thread,
    solve_path,
)

#: ``lam="auto"`` is this fraction of :func:`~affordlearn.learn.lmca_lam_max`. The column
#: gradients at the start point are far larger than at a solution (the push term falls as
#: impostors leave the margins), so the useful penalties lie 2-3 decades below lam_max. On
#: the issue-15 planted-feature data and the synthetic dataset's affordances (N ~ 190,
#: D = 234) 0.01 kept 25-40 % of the columns at the F1 of the cross-validated choice.
LAM_AUTO_FRACTION = 0.01


def label_text(label):
    """A class label as the user wrote it (``1``, ``'stir'``), not ``np.int64(1)``."""
    return repr(label.item() if isinstance(label, np.generic) else label)


def encode_labels(y, n_neighbors, clip=False):
    """Integer-encode `y` and check every class can have `n_neighbors` targets.

    Parameters
    ----------
    y : ndarray of shape (N,)
        Class labels (validated by scikit-learn).
    n_neighbors : int
        Number of target neighbours k.
    clip : bool, default=False
        Lower k to the smallest class size minus one (with a warning) instead of
        raising; only a class of one sample (no possible target) still raises.

    Returns
    -------
    classes : ndarray
        Sorted unique labels.
    y_index : ndarray of int
        Index of each label in `classes`.
    n_neighbors : int
        The k to use (`n_neighbors`, or the clipped value).

    Raises
    ------
    ValueError
        If there is a single class or a class with at most k members (with `clip`,
        a class of one member).
    """
    # A 1-d integer or boolean y is always binary or multiclass; sklearn's check (a third
    # of a millisecond, 1.5 % of a fit) is needed for the other dtypes and shapes.
    if not (y.ndim == 1 and y.dtype.kind in "biu"):
        check_classification_targets(y)
    classes, y_index = np.unique(y, return_inverse=True)
    if classes.size < 2:
        raise ValueError(
            "LMCA needs at least two classes to pull and push; "
            f"y has only one class ({label_text(classes[0])})"
        )
    counts = np.bincount(y_index)
    smallest = int(np.argmin(counts))
    if counts[smallest] < n_neighbors + 1:
        message = (
            f"class {label_text(classes[smallest])} has {counts[smallest]} samples; "
            f"n_neighbors={n_neighbors} target neighbours need at least {n_neighbors + 1} per class"
        )
        if not clip or counts[smallest] < 2:
            raise ValueError(message)
        warnings.warn(f"{message}: using n_neighbors={counts[smallest] - 1}", UserWarning,
                      stacklevel=3)
        n_neighbors = int(counts[smallest]) - 1
    return classes, y_index, n_neighbors


def check_not_constant(X):
    """Raise if no column of X varies (every pair of points would coincide)."""
    if X.shape[0] > 1 and np.all(X == X[0]):
        raise ValueError(
            "all columns of X are constant: every sample is identical, "
            "so there is no metric to learn"
        )


def check_n_components(n_components, n_features, clip=False):
    """Resolve ``None`` to `n_features`; a d larger than D raises, or with `clip` warns and is D."""
    if n_components is None:
        return n_features
    if n_components > n_features:
        message = (
            f"n_components={n_components} cannot exceed the number of input columns, "
            f"n_features={n_features}"
        )
        if not clip:
            raise ValueError(message)
        warnings.warn(f"{message}: using n_components={n_features}", UserWarning, stacklevel=3)
        return n_features
    return n_components


def sort_by_class(X, y_index):
    """Reorder samples so that every class is a contiguous block (blocks become views)."""
    order = np.argsort(y_index, kind="stable")
    return np.ascontiguousarray(X[order]), y_index[order]


def knn_vote_share(Z_train, y_train, Z_query, n_neighbors, n_classes):
    """Share of the `n_neighbors` nearest training points (projected space) per class.

    Distances are computed row by row (no Gram-matrix trick) so that a query's
    result does not depend on which other queries come with it.

    Parameters
    ----------
    Z_train : ndarray of shape (n_train, d)
    y_train : ndarray of shape (n_train,), int in [0, n_classes)
    Z_query : ndarray of shape (n_query, d)
    n_neighbors : int
    n_classes : int

    Returns
    -------
    share : ndarray of shape (n_query, n_classes)
        Rows sum to one.
    """
    n_query = Z_query.shape[0]
    # queries in blocks of about 2^22 distances, so memory stays linear in N
    block = max(1, (1 << 22) // max(Z_train.shape[0] * max(Z_train.shape[1], 1), 1))
    share = np.empty((n_query, n_classes))
    for start in range(0, n_query, block):
        diff = Z_query[start:start + block, None, :] - Z_train[None, :, :]
        share[start:start + block] = distance_vote_shares(np.einsum("qtd,qtd->qt", diff, diff), y_train,
                                                          n_neighbors, n_classes)
    return share


def distance_vote_shares(dist, y_train, n_neighbors, n_classes=2):
    """The k-NN vote over given distances (rows: queries, columns: training points): the share of
    each class among the `n_neighbors` nearest, ties in distance broken by training index. The one
    k-NN vote: LMCA-R's (:func:`knn_vote_share`) and the kNN baseline's (on squared distances)."""
    k = min(int(n_neighbors), dist.shape[1])
    labels = np.asarray(y_train).astype(np.int64)[k_nearest_by_distance_then_index(dist, k)]
    return nearest_vote_shares(labels, n_classes)


def nearest_vote_shares(labels, n_classes):
    """Share of each class among every row of `labels` (n_query x k, int in [0, n_classes)):
    the k-NN vote once the neighbours are found (also the evaluation's kNN baselines' vote)."""
    n_query, k = labels.shape
    flat = (np.arange(n_query)[:, None] * n_classes + labels).reshape(-1)
    votes = np.bincount(flat, minlength=n_query * n_classes).reshape(n_query, n_classes)
    return votes / k


def k_nearest_by_distance_then_index(dist, k):
    """Column indices of the `k` smallest entries of every row, ordered by (value, index).

    The order of a stable full sort, without sorting whole rows: only the entries
    at most each row's k-th smallest value are sorted (a few per row unless many tie).
    """
    if k >= dist.shape[1]:
        return np.argsort(dist, axis=1, kind="stable")[:, :k]
    kth = np.partition(dist, k - 1, axis=1)[:, k - 1 : k]
    rows, cols = np.nonzero(dist <= kth)
    order = np.lexsort((cols, dist[rows, cols], rows))
    rows, cols = rows[order], cols[order]
    first = np.searchsorted(rows, np.arange(dist.shape[0]))
    return cols[first[:, None] + np.arange(k)[None, :]]


class _BaseLMCA(BaseEstimator):
    """Parameters, validation and optimisation shared by LMCA and LMCAClassifier."""

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "c": [Interval(Real, 0, None, closed="left")],
        "lam": [Interval(Real, 0, None, closed="left"), StrOptions({"auto"})],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
        "init": [StrOptions({"pca", "random"}), np.ndarray],
        "warm_start": ["boolean"],
        "impostors": [StrOptions({"auto", "all"}), Interval(Integral, 1, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        n_components=3,
        n_neighbors=3,
        c=1.0,
        lam="auto",
        max_iter=100,
        tol=1e-5,
        init="pca",
        warm_start=False,
        impostors="auto",
        random_state=None,
    ):
        self.n_components = n_components
        self.n_neighbors = n_neighbors
        self.c = c
        self.lam = lam
        self.max_iter = max_iter
        self.tol = tol
        self.init = init
        self.warm_start = warm_start
        self.impostors = impostors
        self.random_state = random_state

    def _fit_components(self, X, y):
        """Validate, optimise, set the fitted attributes; return (X, classes, y_index)."""
        X, y = validate_data(self, X, y, ensure_min_samples=2, dtype=np.float64)
        classes, y_index, n_neighbors = encode_labels(y, self.n_neighbors, clip=True)
        n_components = check_n_components(self.n_components, X.shape[1], clip=True)
        check_not_constant(X)
        X_sorted, y_sorted = sort_by_class(X, y_index)
        with single_blas_thread():
            problem = TripletProblem(X_sorted, y_sorted, n_neighbors,
                                     resolve_impostors(self.impostors, X.shape[0]))
            direction = self._initial_direction(X_sorted, n_components)
            if self.lam == "auto":
                pca = direction if direction is not None else pca_components(X_sorted,
                                                                              n_components)
                self.lam_max_ = lam_max_at_start(X_sorted, problem, pca, c=self.c)
                lam = LAM_AUTO_FRACTION * self.lam_max_
            else:
                lam = float(self.lam)
            if direction is None:
                start, cold = self._given_start(n_components, X.shape[1]), False
            else:
                # L = 0 is a stationary point of E, so start away from it, at the best scale.
                start, cold = cold_start(X_sorted, problem, direction, c=self.c, lam=lam), True
            (result,) = solve_path(
                X_sorted, problem, start, c=self.c, lams=[lam],
                max_iter=self.max_iter, tol=self.tol, cold=cold,
            )
        self.lam_ = lam
        self.n_neighbors_ = n_neighbors
        self.components_ = result.components
        self.n_iter_ = result.n_iter
        self.objective_ = result.objective
        self.selected_features_ = np.flatnonzero(column_norms(result.components) > 0)
        return X, classes, y_index

    def _initial_direction(self, X, n_components):
        """The unit direction of a cold start ("pca", "random"), or None for a given start."""
        if (self.warm_start and hasattr(self, "components_")) or isinstance(self.init, np.ndarray):
            return None
        if self.init == "pca":
            return pca_components(X, n_components)
        rng = check_random_state(self.random_state)
        direction = rng.standard_normal((n_components, X.shape[1]))
        return direction / np.linalg.norm(direction, axis=1, keepdims=True)

    def _given_start(self, n_components, n_features):
        """The previous map (warm_start) or the `init` array, checked."""
        if self.warm_start and hasattr(self, "components_"):
            if self.components_.shape != (n_components, n_features):
                raise ValueError(
                    f"warm_start: the previous components_ have shape {self.components_.shape}, "
                    f"but this fit needs ({n_components}, {n_features})"
                )
            return self.components_
        init = np.asarray(self.init, dtype=float)
        if init.shape != (n_components, n_features):
            raise ValueError(
                f"init has shape {init.shape}; expected (n_components, n_features) = "
                f"({n_components}, {n_features})"
            )
        if not np.isfinite(init).all():
            raise ValueError("init contains NaN or infinity")
        return init

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        return tags


class LMCA(ClassNamePrefixFeaturesOutMixin, TransformerMixin, _BaseLMCA):
    """Large Margin Component Analysis with group-sparse columns (LMCA-R).

    Learns a linear map ``L`` (``n_components x n_features``) minimising

    ``E(L) = sum_i sum_{j in T(i)} w_i ||L(x_i - x_j)||^2
    + c sum_i sum_{j in T(i)} sum_{l: y_l != y_i} w_i h(||L(x_i - x_j)||^2 - ||L(x_i - x_l)||^2 + 1)
    + lam sum_col ||L[:, col]||_2``

    where ``T(i)`` are the `n_neighbors` nearest same-class points of ``x_i`` in the
    input space (fixed), ``w_i = N / N_class(i)`` and ``h`` is the smooth hinge.
    The penalty sets whole columns of ``L`` to zero: those input features are not
    used. Inputs are expected standardised; LMCA does not scale them.

    Optimisation: accelerated proximal gradient (FISTA with backtracking and
    adaptive restart), group soft-thresholding as proximal step, from the PCA
    projection scaled to the best objective along its ray; one BLAS thread.

    Parameters
    ----------
    n_components : int or None, default=3
        Dimension d of the projected space; ``None`` means ``n_features``. A d
        larger than the number of columns is lowered to it, with a warning.
    n_neighbors : int, default=3
        Number k of target neighbours (also the k of the k-NN classifier). If the
        smallest class has k or fewer samples, k is lowered to its size minus one,
        with a warning (``n_neighbors_``); a class of one sample is refused.
    c : float, default=1.0
        Weight of the push (impostor) term per (point, target, impostor) triple,
        against 1 per (point, target) pull pair: LMNN's equal weighting (its
        ``mu = 0.5``). Both terms are sums of squared distances measured against
        the unit margin, so ``c`` has no units and needs no rescaling with the data.
    lam : float or "auto", default="auto"
        Weight of the group penalty on the columns of ``L``. "auto" is
        ``LAM_AUTO_FRACTION`` (0.01) times ``lam_max_``, the smallest lambda at
        which every column is zero at the start point (see
        :func:`~affordlearn.learn.lmca_lam_max`), so that it follows the scale of
        the objective, which grows with N.
    max_iter : int, default=100
        Maximum number of proximal-gradient iterations (of the main solve; a cold
        start adds two short warm-up solves at 1 % and 10 % of ``lam``).
    tol : float, default=1e-5
        Stop when one iteration lowers the objective by less than ``tol`` times its value.
    init : {"pca", "random"} or ndarray of shape (n_components, n_features), default="pca"
        Starting map. "pca" and "random" directions are rescaled to the best
        objective along their ray; an array is used as given.
    warm_start : bool, default=False
        Start from the previous ``components_`` when refitting.
    impostors : "auto", "all" or int, default="auto"
        Which impostors the push term sums over. "all": every differently-labelled
        point (exact; time and memory per iteration ~N^2). An int m: an active set of
        each point's at most m nearest differently-labelled points in the current map
        that lie within twice its margin, recomputed every 10 iterations and at
        convergence, as large-scale LMNN does (time and memory ~N m). "auto": "all"
        up to ``EXACT_MAX_SAMPLES`` (2000) samples, else m = ``ACTIVE_IMPOSTORS`` (20).
    random_state : int, RandomState instance or None, default=None
        Used only by ``init="random"``.

    Attributes
    ----------
    components_ : ndarray of shape (n_components, n_features)
        The learned map ``L``.
    n_iter_ : int
        Number of iterations run.
    objective_ : float
        Final value of ``E(L)``.
    selected_features_ : ndarray of int
        Indices of the non-zero columns of ``L``.
    lam_ : float
        The penalty weight used (``lam``, or its "auto" value).
    lam_max_ : float
        With ``lam="auto"``: the smallest lambda that zeroes every column at the start.
    n_neighbors_ : int
        The k used (``n_neighbors``, or lower for a small class).
    n_features_in_ : int
        Number of input features.
    feature_names_in_ : ndarray of str
        Input feature names, when X has them.

    See Also
    --------
    LMCAClassifier : LMCA followed by k-NN in the projected space.
    LMCACV : chooses ``c`` and ``lam`` by cross-validated F1.
    sklearn.neighbors.NeighborhoodComponentsAnalysis : a related metric learner.

    References
    ----------
    .. [1] M. Hjelm, C. H. Ek, R. Detry, D. Kragic. "Invariant Feature Mappings for
       Generalizing Affordance Understanding Using Regularized Metric Learning".
       arXiv:1901.10673, 2019.
    .. [2] L. Torresani, K. Lee. "Large Margin Component Analysis". NIPS 2006.

    Examples
    --------
    >>> import numpy as np
    >>> from affordlearn.learn import LMCA
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1], 20)
    >>> X = rng.normal(size=(40, 6))
    >>> X[:, 0] += 3.0 * y
    >>> lmca = LMCA(n_components=2).fit(X, y)
    >>> lmca.transform(X).shape
    (40, 2)
    >>> 0 in lmca.selected_features_
    True
    """

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Learn the map from training data.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Standardised training samples.
        y : array-like of shape (n_samples,)
            Class labels; every class needs at least ``n_neighbors + 1`` samples.

        Returns
        -------
        self : LMCA
        """
        self._fit_components(X, y)
        return self

    def transform(self, X):
        """Project X with the learned map: ``X @ components_.T``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        X_projected : ndarray of shape (n_samples, n_components)
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        return X @ self.components_.T

    @property
    def _n_features_out(self):
        return self.components_.shape[0]


class LMCAClassifier(ClassifierMixin, _BaseLMCA):
    """LMCA-R followed by k-NN (k = ``n_neighbors``) in the projected space.

    The paper's classifier: the metric is evaluated directly by the k-NN vote
    among the projected training points. Parameters are those of :class:`LMCA`.

    Attributes
    ----------
    classes_ : ndarray
        Class labels.
    components_ : ndarray of shape (n_components, n_features)
    n_iter_ : int
    objective_ : float
    selected_features_ : ndarray of int
    n_features_in_ : int

    See Also
    --------
    LMCA : the transformer alone.

    Examples
    --------
    >>> import numpy as np
    >>> from affordlearn.learn import LMCAClassifier
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1], 20)
    >>> X = rng.normal(size=(40, 6))
    >>> X[:, 0] += 3.0 * y
    >>> clf = LMCAClassifier(n_components=2).fit(X, y)
    >>> float(clf.score(X, y)) > 0.9
    True
    """

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Learn the map and keep the projected training set for the k-NN vote.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Standardised training samples.
        y : array-like of shape (n_samples,)
            Class labels; every class needs at least ``n_neighbors + 1`` samples.

        Returns
        -------
        self : LMCAClassifier
        """
        X, classes, y_index = self._fit_components(X, y)
        self.classes_ = classes
        self._train_projected = X @ self.components_.T
        self._train_labels = y_index
        return self

    def predict_proba(self, X):
        """k-NN vote share of every class.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        return knn_vote_share(
            self._train_projected,
            self._train_labels,
            X @ self.components_.T,
            self.n_neighbors_,
            self.classes_.size,
        )

    def predict(self, X):
        """Majority class among the k nearest projected training points.

        Ties go to the class that sorts first, as in scikit-learn's k-NN.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
        """
        check_is_fitted(self)
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]
