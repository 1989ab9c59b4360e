"""The (affordance, split) jobs: the ablation refit at the trained d is the train stage's fit."""

import numpy as np
import pytest

from affordlearn.evaluation.protocol import lmca_fixed_params, train_lmca_split
from affordlearn.evaluation.splits import stratified_folds

MODEL = {"n_components": 3, "n_neighbors": 3, "max_iter": 60, "tol": 1e-5, "cs": [1.0, 10.0],
         "lams": [3.0, 30.0]}


def _split(seed=0, n=90, D=30):
    rng = np.random.default_rng(seed)
    y = rng.random(n) < 0.3
    X = rng.normal(size=(n, D))
    X[:, :4] += 2.0 * y[:, None]
    train = np.zeros(n, dtype=bool)
    train[rng.permutation(n)[: int(0.7 * n)]] = True
    fold = np.zeros(n, dtype=int)
    fold[train] = stratified_folds(y[train], 3, np.random.default_rng(seed))
    return X, y, train, fold


def test_ablation_refit_at_the_trained_dimension_reproduces_the_trained_map():
    X, y, train, fold = _split()
    trained = train_lmca_split(X, y, train, fold, MODEL, seed=0)
    again = lmca_fixed_params(X, y, train, MODEL, trained["c"], trained["lam"], 3, seed=0)
    assert again["f1"] == trained["scores"]["f1"]
    assert again["accuracy"] == trained["scores"]["accuracy"]
    assert again["frac_nonzero"] == trained["frac_nonzero"]


@pytest.mark.parametrize("d", [1, 5])
def test_ablation_refit_at_other_dimensions_scores_the_informative_columns(d):
    X, y, train, fold = _split(seed=1)
    trained = train_lmca_split(X, y, train, fold, MODEL, seed=0)
    scores = lmca_fixed_params(X, y, train, MODEL, trained["c"], trained["lam"], d, seed=0)
    assert 0.0 < scores["frac_nonzero"] <= 1.0
    assert scores["f1"] > 0.5  # 4 columns shifted by 2 sd: separable in any d >= 1


def test_soft_vote_share_known_answers_balance_and_no_underflow():
    from affordlearn.evaluation.protocol import soft_vote_share

    y = np.array([True, False])
    # one positive at squared distance 0, one negative at 1: weights 1 and e^-1
    np.testing.assert_allclose(soft_vote_share(np.array([[0.0, 1.0], [1.0, 0.0], [2.0, 2.0]]), y),
                               [1 / (1 + np.exp(-1)), np.exp(-1) / (1 + np.exp(-1)), 0.5])
    # class-balanced: three copies of the positive change nothing (each class's weights are averaged)
    y3 = np.array([True, True, True, False])
    np.testing.assert_allclose(soft_vote_share(np.array([[0.0, 0.0, 0.0, 1.0]]), y3), [1 / (1 + np.exp(-1))])
    # far from every training capture (exp(-d^2) underflows for d^2 > 745): the relative distances decide
    far = soft_vote_share(np.array([[1e4, 1e4 + 1.0]]), y)
    np.testing.assert_allclose(far, [1 / (1 + np.exp(-1))])
    # a continuous score: nearer the positives ranks higher, strictly
    sq = np.array([[d, 4.0 - d] for d in np.linspace(0, 4, 9)])
    assert np.all(np.diff(soft_vote_share(sq, y)) < 0)
    # one class only: that class's answer everywhere
    np.testing.assert_array_equal(soft_vote_share(sq, np.array([True, True])), 1.0)
    np.testing.assert_array_equal(soft_vote_share(sq, np.array([False, False])), 0.0)


def test_balanced_vote_share_known_answers():
    from affordlearn.evaluation.protocol import balanced_vote_share

    y = np.r_[np.ones(10, bool), np.zeros(90, bool)]
    # one positive vote of three: (1/3)/10 against (2/3)/90 -> 0.818...
    np.testing.assert_allclose(balanced_vote_share(np.array([0.0, 1 / 3, 2 / 3, 1.0]), y),
                               [0.0, (1 / 30) / (1 / 30 + 2 / 270), (2 / 30) / (2 / 30 + 1 / 270), 1.0])
    # equal classes: the plain share; one class only: unchanged
    share = np.linspace(0, 1, 7)
    np.testing.assert_allclose(balanced_vote_share(share, np.r_[np.ones(5, bool), np.zeros(5, bool)]), share)
    np.testing.assert_array_equal(balanced_vote_share(share, np.ones(4, bool)), share)
    # monotone: the order of the captures (their ROC AUC) never changes
    assert np.all(np.diff(balanced_vote_share(share, y)) > 0)
