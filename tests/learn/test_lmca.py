"""LMCA, LMCAClassifier, lmca_path and LMCACV: behaviour on data with known answers."""

import numpy as np
import pytest
from sklearn.metrics import f1_score
from sklearn.neighbors import KNeighborsClassifier
from sklearn.preprocessing import StandardScaler

from affordlearn.learn import LMCA, LMCACV, LMCAClassifier, lmca_objective, lmca_path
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


def test_cv_results_are_consistent(planted_cv):
    X, y, cv = planted_cv
    n_grid = 3 * 3
    assert set(cv.cv_results_) >= {"c", "lam", "mean_f1", "std_f1", "fold_f1"}
    assert cv.cv_results_["fold_f1"].shape == (n_grid, 5)
    assert np.allclose(cv.cv_results_["mean_f1"], cv.cv_results_["fold_f1"].mean(axis=1))
    mean, fold = cv.cv_results_["mean_f1"], cv.cv_results_["fold_f1"]
    standard_error = fold[np.argmax(mean)].std() / np.sqrt(5)
    within = mean >= mean.max() - standard_error - 1e-12
    assert cv.best_score_ >= mean.max() - standard_error - 1e-12
    ratio = cv.cv_results_["lam"] / cv.cv_results_["c"]
    assert cv.best_lam_ / cv.best_c_ == pytest.approx(ratio[within].max())
    chosen = (cv.cv_results_["c"] == cv.best_c_) & (cv.cv_results_["lam"] == cv.best_lam_)
    assert cv.cv_results_["mean_f1"][chosen][0] == cv.best_score_
    assert isinstance(cv.best_estimator_, LMCAClassifier)
    assert (cv.best_estimator_.c, cv.best_estimator_.lam) == (cv.best_c_, cv.best_lam_)
    assert np.array_equal(cv.predict(X), cv.best_estimator_.predict(X))
    assert cv.components_.shape == (3, X.shape[1])


def test_refit_is_a_fresh_fit_at_the_chosen_pair(planted_cv):
    X, y, cv = planted_cv
    fresh = LMCAClassifier(c=cv.best_c_, lam=cv.best_lam_, max_iter=cv.max_iter, tol=cv.tol).fit(X, y)
    assert np.array_equal(cv.components_, fresh.components_)


def test_cv_max_iter_bounds_the_fold_solves_and_max_iter_the_refit(monkeypatch):
    import affordlearn.learn._lmca as lmca_module
    import affordlearn.learn._path as path_module

    budgets = {"cv": set(), "refit": set()}

    def recording(where, solve):
        def wrapper(*args, **kwargs):
            budgets[where].add(kwargs["max_iter"])
            return solve(*args, **kwargs)
        return wrapper

    monkeypatch.setattr(path_module, "solve_path", recording("cv", path_module.solve_path))
    monkeypatch.setattr(lmca_module, "solve_path", recording("refit", lmca_module.solve_path))
    X, y = planted(n_samples=60, n_positive=25)
    LMCACV(cs=[1.0], lams=[10.0, 100.0], cv=3, max_iter=40, cv_max_iter=7, random_state=0).fit(X, y)
    assert budgets == {"cv": {7}, "refit": {40}}
    budgets = {"cv": set(), "refit": set()}
    LMCACV(cs=[1.0], lams=[10.0, 100.0], cv=3, max_iter=40, random_state=0).fit(X, y)
    assert budgets == {"cv": {40}, "refit": {40}}


def test_one_standard_error_rule_prefers_the_sparsest_close_pair():
    cs, lams = np.array([0.1, 1.0]), np.array([10.0, 100.0, 1000.0])
    fold = np.full((2, 3, 4), 0.5)
    fold[1, 0] = [0.90, 0.80, 0.90, 0.80]  # best mean 0.85, standard error 0.025
    fold[1, 1] = [0.84, 0.82, 0.84, 0.82]  # 0.83: within one standard error
    fold[0, 2] = [0.70, 0.90, 0.70, 0.90]  # 0.80: outside, though sparsest (lam/c 1e4)
    assert tuple(LMCACV._choose(fold, cs, lams)) == (1, 1)
    fold[0, 2] = [0.84, 0.84, 0.84, 0.84]
    assert tuple(LMCACV._choose(fold, cs, lams)) == (0, 2)


def test_lambda_zero_zeroes_nothing():
    X, y = planted()
    lmca = LMCA(lam=0.0, max_iter=50).fit(X, y)
    assert np.array_equal(lmca.selected_features_, np.arange(X.shape[1]))


def test_larger_lambda_keeps_fewer_columns_along_the_path():
    X, y = planted()
    lams = [10.0, 10000.0, 1000.0]
    path = lmca_path(X, y, lams=lams, c=1.0)
    kept = (np.linalg.norm(path, axis=1) > 0).sum(axis=1)
    assert kept[0] > kept[2] > kept[1] > 0


def test_path_returns_the_given_order_and_starts_like_a_single_fit():
    X, y = planted(seed=5)
    forward = lmca_path(X, y, lams=[100.0, 1000.0], c=1.0)
    backward = lmca_path(X, y, lams=[1000.0, 100.0], c=1.0)
    assert np.array_equal(forward, backward[::-1])
    single = LMCA(c=1.0, lam=100.0).fit(X, y)
    assert np.allclose(forward[0], single.components_)


def test_fit_is_deterministic_and_reports_its_objective():
    X, y = planted(seed=4)
    first = LMCA(lam=1000.0).fit(X, y)
    second = LMCA(lam=1000.0).fit(X, y)
    assert np.array_equal(first.components_, second.components_)
    value, _ = lmca_objective(X, y, first.components_, c=1.0, lam=1000.0, n_neighbors=3)
    assert first.objective_ == pytest.approx(value, rel=1e-10)
    assert 1 <= first.n_iter_
    assert first.transform(X).shape == (X.shape[0], 3)
    assert first.get_feature_names_out().tolist() == ["lmca0", "lmca1", "lmca2"]


def test_warm_start_continues_from_previous_solution():
    X, y = planted(seed=4)
    lmca = LMCA(lam=1000.0, warm_start=True).fit(X, y)
    cold_iter = lmca.n_iter_
    lmca.fit(X, y)
    assert lmca.n_iter_ < cold_iter / 5


def test_constant_columns_are_never_selected():
    X, y = planted(seed=6)
    X[:, [3, 50]] = 0.0  # what StandardScaler makes of a constant column
    lmca = LMCA(lam=100.0).fit(X, y)
    assert np.all(lmca.components_[:, [3, 50]] == 0.0)
    assert 3 not in lmca.selected_features_ and 50 not in lmca.selected_features_


def test_classifier_votes_like_knn_in_the_projected_space():
    X, y = planted(seed=7)
    train, test = np.arange(0, 150), np.arange(150, 186)
    clf = LMCAClassifier(lam=1000.0).fit(X[train], y[train])
    knn = KNeighborsClassifier(n_neighbors=3).fit(X[train] @ clf.components_.T, y[train])
    expected = knn.predict(X[test] @ clf.components_.T)
    assert np.array_equal(clf.predict(X[test]), expected)
    proba = clf.predict_proba(X[test])
    assert np.allclose(proba.sum(axis=1), 1.0)
    assert np.allclose(proba * 3, np.round(proba * 3))
    assert clf.score(X[test], y[test]) > 0.9
    assert np.array_equal(clf.classes_, [0, 1])


def test_string_labels_round_trip():
    X, y = planted(seed=8)
    labels = np.where(y == 1, "stir", "other")
    clf = LMCAClassifier(lam=1000.0).fit(X, labels)
    assert set(clf.predict(X)) <= {"stir", "other"}


def test_f1_matches_scikit_learn():
    rng = np.random.default_rng(0)
    y_true, y_pred = rng.integers(0, 2, 50), rng.integers(0, 2, 50)
    assert f1_score_index(y_true, y_pred, 2) == pytest.approx(f1_score(y_true, y_pred))
    y_true, y_pred = rng.integers(0, 3, 50), rng.integers(0, 3, 50)
    assert f1_score_index(y_true, y_pred, 3) == pytest.approx(
        f1_score(y_true, y_pred, average="macro")
    )


@pytest.mark.parametrize("estimator", [LMCA(), LMCAClassifier(), LMCACV(cv=2)])
def test_degenerate_inputs_give_clear_errors(estimator):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20, 5))
    with pytest.raises(ValueError, match="class 1 has 3 samples.*at least 4"):
        estimator.fit(X, np.array([0] * 17 + [1] * 3))
    with pytest.raises(ValueError, match="only one class"):
        estimator.fit(X, np.zeros(20, dtype=int))
    with pytest.raises(ValueError, match="all columns of X are constant"):
        estimator.fit(np.ones((20, 5)), np.arange(20) % 2)
    X_nan = X.copy()
    X_nan[2, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        estimator.fit(X_nan, np.arange(20) % 2)
    with pytest.raises(ValueError, match="n_components=3 cannot exceed.*n_features=2"):
        estimator.fit(X[:, :2], np.arange(20) % 2)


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
