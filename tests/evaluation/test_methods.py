"""The method registry: fitted states score as the fits they record (known answers, invariants)."""

from __future__ import annotations

import numpy as np
import pytest

from affordlearn.evaluation import methods as mt
from affordlearn.evaluation import transfer as tr
from affordlearn.evaluation.baselines import pca_grid, predictions_over_pca_grid
from affordlearn.evaluation.protocol import soft_vote_share
from affordlearn.evaluation.splits import stratified_folds

PARAMS = {"knn_neighbors": 3, "svm_c": 1.0, "svm_loss": "squared_hinge", "pca_max_components": 4}


def test_registry_names_and_thresholds():
    assert list(mt.METHODS) == ["lmca", "knn", "svm", "cnn_svm", "lmca_shared"]
    assert mt.names(mt.TABLE1) == {"knn": "kNN", "lmca": "LMCA-R", "svm": "SVM", "cnn_svm": "CNN-SVM"}
    assert {m: mt.METHODS[m].threshold for m in mt.METHODS} == {"lmca": 0.5, "knn": 0.5, "svm": 0.0,
                                                                "cnn_svm": 0.0, "lmca_shared": 0.5}
    assert tr.TRANSFER_METHODS["lmca_shared"] == "LMCA-R shared"  # one name: id, config group, tables
    with pytest.raises(ValueError, match="methods: unknown method lda, qda; choose from lmca, knn"):
        mt.check_methods(["knn", "lda", "qda"], "methods")


def test_lmca_state_scores_by_the_soft_vote_in_the_split_s_learnt_space():
    rng = np.random.default_rng(3)
    X, X_new = rng.normal(size=(12, 4)), rng.normal(size=(5, 4))
    y = np.arange(12) % 3 == 0
    train = np.arange(12) < 9
    L = rng.normal(size=(2, 4))
    mean, scale = X[train].mean(0), np.r_[1.0, 2.0, 0.0, 0.5]  # a constant column has scale 0: left as is
    model = {"train": train[None], "y": y, "L": L[None], "scaler_mean": mean[None], "scaler_scale": scale[None]}
    use = np.where(scale == 0, 1.0, scale)
    Z_train, Z_new = ((X[train] - mean) / use) @ L.T, ((X_new - mean) / use) @ L.T
    sq = ((Z_new[:, None, :] - Z_train[None]) ** 2).sum(-1)
    state = mt.lmca_state(X, model, 0)
    np.testing.assert_allclose(mt.score("lmca", state, X_new, None), soft_vote_share(sq, y[train]), rtol=1e-12)
    # the rows outside the split's training captures never enter its state
    X_other = X.copy()
    X_other[~train] += 100.0
    np.testing.assert_array_equal(mt.score("lmca", mt.lmca_state(X_other, model, 0), X_new, None),
                                  mt.score("lmca", state, X_new, None))


def test_knn_state_scores_the_balanced_share_of_the_three_nearest():
    # 1-d, no PCA: training points 0, 1, 2 (positive) and 10, 11, 12, 13, 14, 15 (negative)
    X = np.r_[0.0, 1.0, 2.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0][:, None]
    y = np.r_[True, True, True, False, False, False, False, False, False]
    state = mt._baseline_state("knn", X, y, 0, C=1.0, loss="squared_hinge")
    state.update(scaler_mean=np.zeros(1), scaler_scale=np.ones(1), k=np.asarray(3))
    # a query at 5.4: nearest 2 (pos), 1 (pos), 10 (neg): plain share 2/3; balanced (3 pos, 6 neg) = 0.8
    got = mt.score("knn", state, np.array([[5.4], [-5.0], [20.0]]), None)
    np.testing.assert_allclose(got, [(2 / 3 / 3) / (2 / 3 / 3 + 1 / 3 / 6), 1.0, 0.0])


@pytest.mark.parametrize("method", ["knn", "svm"])
def test_baseline_states_call_as_the_pca_grid_predicts(method):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(40, 6))
    y = X[:, 0] + 0.5 * rng.normal(size=40) > 0
    Q = rng.normal(size=(15, 6))
    for p in pca_grid(6, 4):
        state = mt._baseline_state(method, X, y, p, C=1.0, loss="squared_hinge")
        state.update(scaler_mean=np.zeros(6), scaler_scale=np.ones(6), k=np.asarray(3))
        called = mt.score(method, state, Q, None) >= (0.5 if method == "knn" else 0.0)
        # kNN: balanced 0.5 is the plain majority only at equal class sizes, so compare the plain vote
        if method == "knn":
            from affordlearn.learn._lmca import distance_vote_shares
            from affordlearn.evaluation.baselines import squared_distances

            Z = Q if p == 0 else (Q - state["pca_mean"]) @ state["pca_components"].T
            called = distance_vote_shares(squared_distances(Z, state["Z_train"]), y, 3)[:, 1] > 0.5
        assert np.array_equal(called, predictions_over_pca_grid(method, X, y, Q, [p], k=3)[0]), p
    one_class = mt._baseline_state("svm", X, np.ones(40, bool), 2, C=1.0, loss="squared_hinge")
    one_class.update(scaler_mean=np.zeros(6), scaler_scale=np.ones(6))
    assert np.all(mt.score("svm", one_class, Q, None) == 1.0)


def test_fit_baseline_chooses_p_by_cv_and_its_state_is_the_fit_at_p():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(60, 8)) * np.r_[5.0, np.ones(7)]
    y = X[:, 0] > 0
    train = np.arange(60) < 45
    fold = np.full(60, -1)
    fold[train] = stratified_folds(y[train], 3, np.random.default_rng(0))
    state, info = mt.fit_baseline("svm", X, y, train, fold, PARAMS)
    assert 0 <= info["p"] <= 4 and int(state["p"]) == info["p"]
    assert state["pca_components"].shape == (info["p"], 8)
    # the test rows are called by the state as the CV refit called them (Table 1's predictions)
    np.testing.assert_array_equal(mt.score("svm", state, X[~train], None) > 0.0, info["y_pred"])
    assert info["scores"]["f1"] > 0.8
    # the scaler is the training rows': shifting the test rows' features moves only their scores
    np.testing.assert_allclose(state["scaler_mean"], X[train].mean(0))


def test_lmca_shared_takes_the_kept_columns_and_cnn_axes_of_the_training_rows():
    rng = np.random.default_rng(0)
    X, E = rng.normal(size=(10, 3)), rng.normal(size=(10, 6))
    train = np.arange(10) < 7
    keep = np.array([True, False, True])
    mean, components = mt.cnn_components(E[train], 2)
    inputs = mt.shared_inputs(X, E, {"keep": keep, "cnn_mean": mean, "cnn_components": components})
    assert inputs.shape == (10, 4)
    np.testing.assert_array_equal(inputs[:, :2], X[:, keep])
    Z = inputs[train, 2:]  # principal components: centred and uncorrelated on the training rows
    np.testing.assert_allclose(Z.mean(0), 0, atol=1e-12)
    np.testing.assert_allclose((Z.T @ Z)[0, 1], 0, atol=1e-10)
    E2 = E.copy()
    E2[~train] += 100.0  # rows outside the split never move the axes
    np.testing.assert_allclose(mt.cnn_components(E2[train], 2)[1], components)
    none = mt.shared_inputs(X, None, {"keep": keep, "cnn_mean": np.zeros(0), "cnn_components": np.zeros((0, 0))})
    np.testing.assert_array_equal(none, X[:, keep])
