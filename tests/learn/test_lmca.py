"""LMCA, LMCAClassifier, lmca_path and LMCACV: behaviour on data with known answers."""

import numpy as np
import pytest
from sklearn.metrics import f1_score
from sklearn.model_selection import GroupKFold
from sklearn.neighbors import KNeighborsClassifier
from sklearn.preprocessing import StandardScaler

from affordlearn.learn import LMCA, LMCACV, LMCAClassifier, lmca_lam_max, lmca_objective, lmca_path
from affordlearn.learn import group_soft_threshold
from affordlearn.learn._lmca import LAM_AUTO_FRACTION
from affordlearn.learn._objective import TripletProblem
from affordlearn.learn._solver import pca_components, scale_to_objective
from affordlearn.learn._path import f1_score_index

N_INFORMATIVE = 20
N_NOISE = 214


def planted(n_samples=186, n_positive=75, shift=1.25, seed=3):
    """Positives shifted by `shift` in the first 20 columns; 214 pure-noise columns."""
    rng = np.random.default_rng(seed)
    y = np.zeros(n_samples, dtype=int)
    y[:n_positive] = 1
    rng.shuffle(y)
    X = rng.normal(size=(n_samples, N_INFORMATIVE + N_NOISE))
    X[:, :N_INFORMATIVE] += shift * y[:, None]
    return StandardScaler().fit_transform(X), y


@pytest.fixture(scope="module")
def planted_cv():
    X, y = planted()
    return X, y, LMCACV(random_state=0).fit(X, y)


def test_cv_chosen_lambda_selects_the_planted_features(planted_cv):
    X, y, cv = planted_cv
    selected = cv.selected_features_
    informative = np.sum(selected < N_INFORMATIVE)
    noise = np.sum(selected >= N_INFORMATIVE)
    assert informative >= 0.9 * N_INFORMATIVE
    assert noise <= 0.2 * N_NOISE
    assert cv.best_lam_ > 0


def test_folds_solve_the_grid_as_fractions_of_their_own_lam_max(monkeypatch):
    """lam_max grows with N, so each fold's path solves lams_ scaled by lam_max(fold) / lam_max(all)."""
    from sklearn.datasets import make_classification
    from sklearn.model_selection import StratifiedKFold

    from affordlearn.learn import _path

    X, y = make_classification(90, 12, n_informative=4, random_state=1)
    X = StandardScaler().fit_transform(X)
    solved = []
    real_solve_path = _path.solve_path

    # what each fold's path solves (the refit's fit does not go through _path.solve_path)
    def recording(X_sorted, problem, start, *, c, lams, **kwargs):
        solved.append((len(X_sorted), c, np.sort(lams)))
        return real_solve_path(X_sorted, problem, start, c=c, lams=lams, **kwargs)

    monkeypatch.setattr(_path, "solve_path", recording)
    cv = LMCACV(cs=(1.0, 10.0), n_lams=4, cv=3, random_state=0, cv_max_iter=5, max_iter=5).fit(X, y)
    folds = list(StratifiedKFold(3, shuffle=True, random_state=0).split(X, y))
    assert len(solved) == 3 * 2
    for (n_train, c, lams), (number, c_index) in zip(solved, [(f, i) for f in range(3) for i in range(2)]):
        train = folds[number][0]
        assert n_train == train.size and c == (1.0, 10.0)[c_index]
        ratio = lmca_lam_max(X[train], y[train], c=c) / cv.lam_max_[c_index]
        assert 0.3 < ratio < 1.0  # a fold's lam_max is below the full data's
        np.testing.assert_allclose(lams, np.sort(cv.lams_[c_index]) * ratio, rtol=1e-10)
    # the refit takes the chosen fraction at the full data's scale: a pair of lams_ itself
    assert cv.best_lam_ in cv.lams_[(1.0, 10.0).index(cv.best_c_)]
    # a given lams is the user's own scale: solved as it is in every fold
    solved.clear()
    LMCACV(cs=(1.0,), lams=(5.0, 50.0), cv=3, random_state=0, cv_max_iter=5, max_iter=5).fit(X, y)
    assert all(np.array_equal(lams, [5.0, 50.0]) for _, _, lams in solved)


def test_cv_results_are_consistent(planted_cv):
    X, y, cv = planted_cv
    results = cv.cv_results_
    n_grid = 2 * 7  # cs=(0.1, 1) x n_lams=7
    assert len(results["params"]) == n_grid
    fold_score = np.column_stack([results[f"split{i}_test_score"] for i in range(5)])
    fold_kept = np.column_stack([results[f"split{i}_kept_share"] for i in range(5)])
    assert np.allclose(results["mean_test_score"], fold_score.mean(axis=1))
    assert np.allclose(results["std_test_score"], fold_score.std(axis=1))
    assert np.allclose(results["mean_kept_share"], fold_kept.mean(axis=1))
    assert ((fold_kept >= 0) & (fold_kept <= 1)).all()
    # along each c's path a larger penalty never keeps more columns on average
    kept = results["mean_kept_share"].reshape(2, 7)
    lams = results["param_lam"].reshape(2, 7)
    for row in range(2):
        order = np.argsort(lams[row])
        assert np.all(np.diff(kept[row, order]) <= 1e-12)
    mean = results["mean_test_score"]
    assert results["rank_test_score"][np.argmax(mean)] == 1
    assert np.all((results["rank_test_score"] == 1) == (mean == mean.max()))
    assert cv.best_index_ == int(np.argmax(mean))  # selection="best": the best mean score
    assert results["params"][cv.best_index_] == cv.best_params_ == {"c": cv.best_c_,
                                                                    "lam": cv.best_lam_}
    assert mean[cv.best_index_] == cv.best_score_
    assert isinstance(cv.best_estimator_, LMCAClassifier)
    assert (cv.best_estimator_.c, cv.best_estimator_.lam) == (cv.best_c_, cv.best_lam_)
    assert np.array_equal(cv.predict(X), cv.best_estimator_.predict(X))
    assert np.array_equal(cv.transform(X), X @ cv.components_.T)
    assert cv.components_.shape == (3, X.shape[1])


def test_cv_grid_is_log_spaced_down_from_lam_max(planted_cv):
    X, y, cv = planted_cv
    assert cv.lams_.shape == (2, 7)
    for c, lam_max, lams in zip(cv.cs, cv.lam_max_, cv.lams_):
        assert lam_max == pytest.approx(lmca_lam_max(X, y, c=c), rel=1e-12)
        assert lams[0] == pytest.approx(lam_max) and lams[-1] == pytest.approx(1e-3 * lam_max)
        assert np.allclose(np.diff(np.log10(lams)), -0.5)


def test_lam_max_zeroes_every_column_and_scales_with_the_inputs():
    X, y = planted(seed=2)
    lam_max = lmca_lam_max(X, y)
    # X -> 2X: the same projections come from L / 2, whose gradient is twice as large
    assert lmca_lam_max(2.0 * X, y) == pytest.approx(2.0 * lam_max, rel=1e-9)
    # the definition, from the public objective: at the start (the PCA directions scaled
    # to the best smooth objective along their ray) a proximal step from L = 0 along the
    # gradient keeps no column exactly when lambda >= lam_max, whatever the step size
    X_sorted, y_sorted = X[np.argsort(y, kind="stable")], np.sort(y)
    problem = TripletProblem(X_sorted, y_sorted, 3)
    start = scale_to_objective(X_sorted, problem, pca_components(X_sorted, 3), c=1.0, lam=0.0)
    _, gradient = lmca_objective(X, y, start, c=1.0, lam=0.0, n_neighbors=3)
    for step in (1e-6, 1.0):
        above = group_soft_threshold(-step * gradient, step * lam_max * (1 + 1e-9))
        below = group_soft_threshold(-step * gradient, step * lam_max * (1 - 1e-6))
        assert not above.any() and np.count_nonzero(np.linalg.norm(below, axis=0)) == 1
    auto = LMCA().fit(X, y)
    assert auto.lam_max_ == pytest.approx(lam_max, rel=1e-12)
    assert auto.lam_ == pytest.approx(LAM_AUTO_FRACTION * lam_max, rel=1e-12)
    assert np.array_equal(auto.components_, LMCA(lam=auto.lam_).fit(X, y).components_)
    assert 0 < auto.selected_features_.size < X.shape[1]


def test_cv_refit_options_scoring_and_parallel_jobs_agree():
    X, y = planted(n_samples=90, n_positive=36, seed=9)
    small = dict(cs=[1.0], n_lams=3, eps=1e-2, cv=3, random_state=0)
    serial = LMCACV(**small).fit(X, y)
    parallel = LMCACV(n_jobs=2, **small).fit(X, y)
    for key in ("mean_test_score", "mean_kept_share", "param_lam"):
        assert np.array_equal(serial.cv_results_[key], parallel.cv_results_[key])
    # F1 by the default scorer is what sklearn's "f1" scorer says for the same solutions
    f1 = LMCACV(scoring="f1", **small).fit(X, y)
    assert np.allclose(f1.cv_results_["mean_test_score"], serial.cv_results_["mean_test_score"])
    accuracy = LMCACV(scoring="accuracy", **small).fit(X, y)
    assert not np.allclose(accuracy.cv_results_["mean_test_score"],
                           serial.cv_results_["mean_test_score"])
    last = LMCACV(refit=lambda results: len(results["params"]) - 1, **small).fit(X, y)
    assert last.best_index_ == 2 and last.best_lam_ == last.lams_[0, -1]
    bare = LMCACV(refit=False, **small).fit(X, y)
    assert bare.best_params_ == serial.best_params_ and not hasattr(bare, "best_estimator_")
    with pytest.raises(AttributeError, match="refit=False"):
        bare.predict(X)


def test_cv_passes_groups_to_a_group_splitter():
    X, y = planted(n_samples=90, n_positive=45, seed=10)
    groups = np.arange(90) // 3  # 30 groups of 3 consecutive samples
    seen = []

    class RecordingGroupKFold(GroupKFold):
        def split(self, X, y=None, groups=None):
            for train, test in super().split(X, y, groups):
                seen.append((set(groups[train]), set(groups[test])))
                yield train, test

    cv = LMCACV(cs=[1.0], n_lams=2, cv=RecordingGroupKFold(3)).fit(X, y, groups=groups)
    assert cv.n_splits_ == 3 and len(seen) == 3
    assert all(not (train & test) for train, test in seen)  # no group on both sides
    with pytest.raises(ValueError, match="groups"):
        LMCACV(cs=[1.0], n_lams=2, cv=GroupKFold(3)).fit(X, y)


def test_multiclass_selects_the_planted_columns_of_every_class():
    rng = np.random.default_rng(11)
    y = np.repeat([0, 1, 2], 50)
    X = rng.normal(size=(150, 60))
    X[:, 0] += 2.5 * (y == 1)  # class 1 differs in column 0, class 2 in column 1
    X[:, 1] += 2.5 * (y == 2)
    X = StandardScaler().fit_transform(X)
    train, test = np.arange(0, 150, 2), np.arange(1, 150, 2)
    cv = LMCACV(cv=3, random_state=0).fit(X[train], y[train])
    assert {0, 1} <= set(cv.selected_features_.tolist())
    assert cv.selected_features_.size <= 0.6 * X.shape[1]
    assert f1_score(y[test], cv.predict(X[test]), average="macro") > 0.7  # chance: 1/3
    proba = cv.predict_proba(X[test])
    assert proba.shape == (75, 3) and np.allclose(proba.sum(axis=1), 1.0)
    clf = LMCAClassifier().fit(X[train], y[train])
    assert set(clf.predict(X[test]).tolist()) == {0, 1, 2}


@pytest.mark.parametrize("estimator", [LMCA(), LMCAClassifier(), LMCACV(cv=2)])
def test_degenerate_inputs_give_clear_errors(estimator):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20, 5))
    with pytest.raises(ValueError, match="class 1 has 1 samples.*at least 4"):
        estimator.fit(X, np.array([0] * 19 + [1]))
    with pytest.raises(ValueError, match="only one class"):
        estimator.fit(X, np.zeros(20, dtype=int))
    with pytest.raises(ValueError, match="all columns of X are constant"):
        estimator.fit(np.ones((20, 5)), np.arange(20) % 2)
    X_nan = X.copy()
    X_nan[2, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        estimator.fit(X_nan, np.arange(20) % 2)


@pytest.mark.parametrize("estimator", [LMCA(), LMCAClassifier()])
def test_too_few_columns_or_class_members_are_clipped_with_a_warning(estimator):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20, 5))
    X[17:, 0] += 4.0
    y = np.array([0] * 17 + [1] * 3)
    with pytest.warns(UserWarning, match="class 1 has 3 samples.*using n_neighbors=2"):
        estimator.fit(X, y)
    assert estimator.n_neighbors_ == 2
    with pytest.warns(UserWarning, match="n_components=3 cannot exceed.*using n_components=2"):
        estimator.fit(X[:, :2], np.arange(20) % 2)
    assert estimator.components_.shape == (2, 2)


def test_cv_refuses_what_a_fold_cannot_fit():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20, 5))
    with pytest.raises(ValueError, match="class 1 has 3 samples.*at least 4"):
        LMCACV(cv=2).fit(X, np.array([0] * 17 + [1] * 3))
    with pytest.raises(ValueError, match="n_components=3 cannot exceed.*n_features=2"):
        LMCACV(cv=2).fit(X[:, :2], np.arange(20) % 2)


def test_cv_fold_too_small_is_refused():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(30, 5))
    y = np.array([0] * 26 + [1] * 4)  # enough for one fit, not once a fold holds one out
    with pytest.raises(ValueError, match="fold .* needs at least 4"):
        LMCACV(cv=4).fit(X, y)


def test_path_rejects_bad_lams():
    X, y = planted(n_samples=40, n_positive=20)
    with pytest.raises(ValueError, match="lams"):
        lmca_path(X, y, lams=[-1.0])


def test_active_set_fit_is_within_001_f1_of_the_exact_solver():
    # N = 560 training points, far more impostors per point inside the margin than the
    # active set's 50: the sampled rest (stride 2 over the other class) carries the push term.
    from sklearn.datasets import make_classification
    from sklearn.model_selection import train_test_split

    X, y = make_classification(800, 20, n_informative=6, class_sep=1.0, weights=[0.7],
                               random_state=0)
    X_train, X_test, y_train, y_test = train_test_split(X, y, test_size=0.3, random_state=0,
                                                        stratify=y)
    scaler = StandardScaler().fit(X_train)
    X_train, X_test = scaler.transform(X_train), scaler.transform(X_test)
    exact = LMCAClassifier(impostors="all").fit(X_train, y_train)
    active = LMCAClassifier(impostors=50).fit(X_train, y_train)
    f1_exact = f1_score(y_test, exact.predict(X_test), average="macro")
    f1_active = f1_score(y_test, active.predict(X_test), average="macro")
    assert f1_exact > 0.85  # a problem the map solves, not two failures that agree
    assert abs(f1_active - f1_exact) <= 0.01
    assert active.n_iter_ < 140  # converged on its final active set, not stopped by max_iter


def test_selection_best_takes_the_best_mean_and_one_se_the_sparsest_within_one_se():
    # 1 c x 3 lambdas (descending, as the grid), 4 folds: lambda 100 is best on average, 1000 is
    # within one SE of it, 10 000 is not
    fold_score = np.array([[[0.70, 0.74, 0.76, 0.72],     # lam 1000: mean 0.73
                            [0.76, 0.72, 0.78, 0.74],     # lam 100: mean 0.75 (best), SE 0.0129
                            [0.60, 0.62, 0.61, 0.63]]])   # lam 10: mean 0.615
    lams = np.array([[1000.0, 100.0, 10.0]])
    assert LMCACV._choose(fold_score, np.array([1.0]), lams, "best") == (0, 1)
    assert LMCACV._choose(fold_score, np.array([1.0]), lams, "one_se") == (0, 1)  # 0.73 < 0.75 - 0.0129
    wider = fold_score.copy()
    wider[0, 1] = [0.80, 0.68, 0.82, 0.70]  # same mean 0.75, SE 0.0300: lam 1000 is now within one SE
    assert LMCACV._choose(wider, np.array([1.0]), lams, "best") == (0, 1)
    assert LMCACV._choose(wider, np.array([1.0]), lams, "one_se") == (0, 0)
    with pytest.raises(ValueError, match="selection"):
        LMCACV(selection="median").fit(np.eye(8), np.repeat([0, 1], 4))


def test_a_refit_much_sparser_than_its_folds_steps_down_the_grid():
    """The multiclass planted data: at lam_max the refit keeps 2 columns (one of them noise)
    where its folds kept 4-5, so the refit steps to the next smaller penalty. The grid of
    c = (1, 10) is pinned: with it the chosen pair is at lam_max, where the guard acts."""
    from affordlearn.learn._path import REFIT_MIN_KEPT_RATIO

    rng = np.random.default_rng(11)
    y = np.repeat([0, 1, 2], 50)
    X = rng.normal(size=(150, 60))
    X[:, 0] += 2.5 * (y == 1)
    X[:, 1] += 2.5 * (y == 2)
    X = StandardScaler().fit_transform(X)[::2]
    y = y[::2]
    cv = LMCACV(cs=(1.0, 10.0), cv=3, random_state=0).fit(X, y)
    assert cv.refit_steps_ >= 1
    c_index, lam_index = np.unravel_index(cv.best_index_, cv.lams_.shape)
    assert lam_index == cv.refit_steps_  # stepped down from the top of the grid, one penalty at a time
    assert cv.best_lam_ == cv.lams_[c_index, lam_index] and cv.best_params_["lam"] == cv.best_lam_
    kept = cv.best_estimator_.selected_features_.size / X.shape[1]
    assert kept >= REFIT_MIN_KEPT_RATIO * cv.cv_results_["mean_kept_share"][cv.best_index_]
    assert {0, 1} <= set(cv.selected_features_.tolist())
    # the refit at lam_max alone is the sparse map the guard refused
    top = LMCAClassifier(c=cv.best_c_, lam=float(cv.lams_[c_index, 0])).fit(X, y)
    assert top.selected_features_.size < REFIT_MIN_KEPT_RATIO * cv.cv_results_["mean_kept_share"][
        np.ravel_multi_index((c_index, 0), cv.lams_.shape)] * X.shape[1]
    # a given grid is the user's: no steps
    assert LMCACV(cs=(1.0, 10.0), cv=3, random_state=0, lams=(10.0, 100.0)).fit(X, y).refit_steps_ == 0


def test_the_lmca_config_group_is_lmcacv_s_own_defaults():
    """stages/_common reads them from LMCACV's source (no import of scikit-learn at start-up)."""
    import inspect

    from affordlearn.evaluation.protocol import LMCA_CONFIG_KEYS
    from affordlearn.stages._common import lmca_config_defaults

    parameters = inspect.signature(LMCACV).parameters
    expected = {key: list(parameters[key].default) if isinstance(parameters[key].default, tuple)
                else parameters[key].default for key in LMCA_CONFIG_KEYS}
    assert lmca_config_defaults() == expected
