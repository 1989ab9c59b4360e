import numpy as np
import pytest
from sklearn.decomposition import PCA
from sklearn.metrics import accuracy_score, f1_score as sk_f1, precision_recall_fscore_support
from sklearn.neighbors import KNeighborsClassifier
from sklearn.svm import SVC

from affordlearn.evaluation.baselines import (
    cross_validated_baseline,
    pca_grid,
    predictions_over_pca_grid,
)
from affordlearn.evaluation.metrics import binary_scores, f1_score
from affordlearn.learn._lmca import distance_vote_shares
from affordlearn.learn._solver import principal_axes
from affordlearn.evaluation.splits import folds_to_indices, stratified_folds


def test_binary_scores_equal_scikit_learn_to_the_bit():
    rng = np.random.default_rng(0)
    for n in (1, 2, 7, 40, 163):
        for _ in range(40):
            t = rng.random(n) < rng.random()
            p = rng.random(n) < rng.random()
            s = binary_scores(t, p)
            precision, recall, f1, _ = precision_recall_fscore_support(t, p, labels=[True], average=None,
                                                                      zero_division=0)
            assert (s["f1"], s["precision"], s["recall"]) == (f1[0], precision[0], recall[0])
            assert s["f1"] == f1_score(t, p) == sk_f1(t, p, zero_division=0)
            assert s["accuracy"] == accuracy_score(t, p)


def test_f1_known_answers_and_degenerate_cases():
    assert f1_score([1, 1, 0, 0], [1, 0, 1, 0]) == pytest.approx(0.5)
    assert f1_score([0, 0], [0, 0]) == 0.0  # nothing to find, nothing predicted
    assert binary_scores([1, 0], [0, 0]) == {"f1": 0.0, "accuracy": 0.5, "precision": 0.0, "recall": 0.0}
    with pytest.raises(ValueError):
        f1_score([1, 0], [1])


def _data(n=90, D=12, seed=0):
    rng = np.random.default_rng(seed)
    y = rng.random(n) < 0.35
    X = rng.normal(size=(n, D))
    X[:, 0] += 1.5 * y
    X[:, 3] -= 1.0 * y
    return X, y


def test_principal_axes_match_scikit_learn_up_to_sign_and_slices():
    X, _ = _data()
    mean, comp, var = principal_axes(X, 5)
    ref = PCA(n_components=5, svd_solver="full").fit(X)
    assert np.allclose(mean, ref.mean_)
    assert np.allclose(var / (len(X) - 1), ref.explained_variance_)
    assert np.allclose(np.abs(comp @ ref.components_.T), np.eye(5), atol=1e-8)
    _, comp3, _ = principal_axes(X, 3)
    assert np.allclose(comp3, comp[:3])
    assert principal_axes(X[:4], 10)[1].shape == (4, 12)


def test_principal_axes_from_the_gram_matrix_when_features_outnumber_samples():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(40, 300)) * np.linspace(3.0, 0.5, 300)
    mean, comp, var = principal_axes(X, 20)
    ref = PCA(n_components=20, svd_solver="full").fit(X)
    assert comp.shape == (20, 300)
    assert np.allclose(var / (len(X) - 1), ref.explained_variance_)
    assert np.allclose(comp @ comp.T, np.eye(20), atol=1e-10)
    assert np.allclose(np.abs(comp @ ref.components_.T), np.eye(20), atol=1e-8)
    assert np.allclose(comp, ref.components_ * np.sign(np.sum(comp * ref.components_, axis=1))[:, None],
                       atol=1e-8)
    # past the rank (39 after centring) the SVD's arbitrary orthonormal completion is used
    assert principal_axes(X, 40)[1].shape == (40, 300)


def test_pca_grid():
    assert pca_grid(234, 20) == list(range(21))
    assert pca_grid(5, 20) == [0, 1, 2, 3, 4, 5]


def test_distance_vote_shares_and_stable_ties():
    sq = np.array([[0.0, 1.0, 1.0, 4.0], [9.0, 1.0, 0.0, 0.0]])
    y = np.array([1, 0, 1, 1])
    assert np.allclose(distance_vote_shares(sq, y, 3)[:, 1], [2 / 3, 2 / 3])
    assert np.allclose(distance_vote_shares(sq, y, 1)[:, 1], [1.0, 1.0])  # tie at 0.0 -> lower index (2)


@pytest.mark.parametrize("p", [0, 1, 4, 12])
def test_knn_over_the_pca_grid_equals_pca_then_kneighbors(p):
    X, y = _data()
    Xtr, ytr, Xq = X[:60], y[:60], X[60:]
    ours = predictions_over_pca_grid("knn", Xtr, ytr, Xq, [0, 1, 4, 12], k=3)[[0, 1, 4, 12].index(p)]
    if p:
        pca = PCA(n_components=p, svd_solver="full").fit(Xtr)
        Ztr, Zq = pca.transform(Xtr), pca.transform(Xq)
    else:
        Ztr, Zq = Xtr, Xq
    ref = KNeighborsClassifier(3).fit(Ztr, ytr).predict(Zq)
    assert np.array_equal(ours, ref)


@pytest.mark.parametrize("p", [0, 2, 7])
def test_svm_over_the_pca_grid_equals_pca_then_linear_svc(p):
    X, y = _data(seed=2)
    Xtr, ytr, Xq = X[:60], y[:60], X[60:]
    ours = predictions_over_pca_grid("svm", Xtr, ytr, Xq, [0, 2, 7], C=0.5, loss="hinge")[[0, 2, 7].index(p)]
    if p:
        pca = PCA(n_components=p, svd_solver="full").fit(Xtr)
        Ztr, Zq = pca.transform(Xtr), pca.transform(Xq)
    else:
        Ztr, Zq = Xtr, Xq
    ref = SVC(kernel="linear", C=0.5).fit(Ztr, ytr).predict(Zq).astype(bool)
    assert np.mean(ours == ref) >= 0.97  # identical problem; LibSVM's tolerance may flip a margin point


def test_p_beyond_the_rank_reuses_all_components():
    X, y = _data(n=8, D=12)
    pred = predictions_over_pca_grid("knn", X[:6], y[:6], X[6:], [5, 6, 9], k=3)
    assert np.array_equal(pred[1], pred[2])  # 6 samples -> 6 axes; p = 9 uses those 6


def test_one_class_training_predicts_that_class():
    X, _ = _data(n=20)
    pred = predictions_over_pca_grid("svm", X[:10], np.zeros(10, bool), X[10:], [0, 3])
    assert not pred.any()


def test_cross_validation_finds_the_informative_projection():
    rng = np.random.default_rng(5)
    n, D = 150, 30
    y = rng.random(n) < 0.4
    X = rng.normal(size=(n, D)) * 0.3
    X[:, 0] = rng.normal(size=n) * 2.0 + 8.0 * y  # the dominant direction carries the class
    fold = stratified_folds(y[:100], 5, np.random.default_rng(0))
    res = cross_validated_baseline("knn", X[:100], y[:100], X[100:], folds_to_indices(fold), list(range(11)), k=3)
    assert res.cv_f1.shape == (11,)
    assert res.p >= 1 and res.p <= 3  # a few leading components beat the noisy full space
    assert f1_score(y[100:], res.y_pred) > 0.8
    with pytest.raises(ValueError):
        predictions_over_pca_grid("tree", X, y, X, [0])


def test_direct_libsvm_equals_svc_on_a_precomputed_kernel():
    from affordlearn.evaluation.baselines import _fit_predict_svm

    X, y = _data(n=120, D=15, seed=4)
    K, Kq = X[:80] @ X[:80].T, X[80:] @ X[:80].T
    for C in (0.1, 1.0, 10.0):
        ref = SVC(kernel="precomputed", C=C).fit(K, y[:80]).predict(Kq).astype(bool)
        assert np.array_equal(_fit_predict_svm(K, y[:80], Kq, C, loss="hinge"), ref)


def _l2svm_objective_primal(X, y_pm, w, b, C):
    slack = np.maximum(0.0, 1.0 - y_pm * (X @ w + b))
    return 0.5 * w @ w + C * slack @ slack


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
@pytest.mark.parametrize("D, C", [(4, 1.0), (12, 0.1), (40, 10.0)])
def test_l2svm_newton_reaches_the_optimum(D, C):
    from sklearn.svm import LinearSVC

    from affordlearn.evaluation.baselines import l2svm_fit_kernel

    X, y = _data(n=90, D=D, seed=D)
    y_pm = np.where(y, 1.0, -1.0)
    beta, b = l2svm_fit_kernel(X @ X.T, y_pm, C)
    w = X.T @ beta
    # the gradient of the (once differentiable) objective vanishes at the optimum
    slack = np.maximum(0.0, 1.0 - y_pm * (X @ w + b))
    grad_w = w - 2.0 * C * X.T @ (y_pm * slack)
    grad_b = -2.0 * C * np.sum(y_pm * slack)
    assert np.max(np.abs(grad_w)) < 1e-6 * max(1.0, np.max(np.abs(w))) and abs(grad_b) < 1e-6
    # and no other solver finds a lower objective: liblinear's, with its bias nearly unpenalised
    ref = LinearSVC(C=C, loss="squared_hinge", dual=True, intercept_scaling=100.0, tol=1e-10, max_iter=200000)
    ref.fit(X, y_pm)
    ours = _l2svm_objective_primal(X, y_pm, w, b, C)
    theirs = _l2svm_objective_primal(X, y_pm, ref.coef_[0], ref.intercept_[0], C)
    assert ours <= theirs + 1e-6 * theirs
    assert np.mean((X @ w + b > 0) == (ref.decision_function(X) > 0)) >= 0.97


def test_unknown_svm_loss_is_an_error():
    X, y = _data(n=20, D=4)
    with pytest.raises(ValueError, match="unknown SVM loss"):
        predictions_over_pca_grid("svm", X, y, X, [1], loss="log")


@pytest.mark.parametrize("p, C", [(1, 1.0), (5, 0.1), (20, 10.0)])
def test_l2svm_primal_equals_the_kernel_form(p, C):
    from affordlearn.evaluation.baselines import l2svm_fit_kernel, l2svm_fit_primal

    Z, y = _data(n=120, D=max(p, 4), seed=p)
    Z = Z[:, :p]
    y_pm = np.where(y, 1.0, -1.0)
    beta, b_kernel = l2svm_fit_kernel(Z @ Z.T, y_pm, C)
    w, b = l2svm_fit_primal(Z, y_pm, C)
    assert np.allclose(w, Z.T @ beta, rtol=1e-9, atol=1e-12) and b == pytest.approx(b_kernel, rel=1e-9, abs=1e-12)
    # a warm start (the active set of a neighbouring problem) reaches the same optimum
    w_warm, b_warm = l2svm_fit_primal(Z, y_pm, C, active=y_pm * (Z @ w + b) < 1.0)
    assert np.allclose(w_warm, w, rtol=1e-9, atol=1e-12) and b_warm == pytest.approx(b, rel=1e-9, abs=1e-12)


def test_svm_grid_predictions_equal_the_kernel_form_on_every_p():
    from affordlearn.evaluation.baselines import _fit_predict_svm

    X, y = _data(n=100, D=30, seed=3)
    Xtr, ytr, Xq = X[:70], y[:70], X[70:]
    ps = list(range(0, 21))
    grid = predictions_over_pca_grid("svm", Xtr, ytr, Xq, ps)
    mean, components, _ = principal_axes(Xtr, 20)
    for p in ps[1:]:
        Zt, Zq = (Xtr - mean) @ components[:p].T, (Xq - mean) @ components[:p].T
        assert np.array_equal(grid[p], _fit_predict_svm(Zt @ Zt.T, ytr, Zq @ Zt.T, 1.0)), p
