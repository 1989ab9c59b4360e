"""Affordance association: shrinkage Gaussians and KL divergence with known answers."""

import numpy as np
import pytest

from affordlearn.analysis.association import (
    PAPER_TABLE2,
    Gaussian,
    gaussian_kl,
    kl_matrix,
    nearest_affordances,
    shrunk_gaussian,
)


def gaussian(mean, cov):
    return Gaussian(np.asarray(mean, float), np.asarray(cov, float), shrinkage=0.0, n_samples=0)


def test_kl_of_identical_gaussians_is_zero():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(5, 5))
    g = gaussian(rng.normal(size=5), A @ A.T + np.eye(5))
    assert gaussian_kl(g, g) == pytest.approx(0.0, abs=1e-10)


def test_kl_between_unit_gaussians_is_half_squared_distance():
    mu = np.array([1.0, -2.0, 0.5])
    assert gaussian_kl(gaussian(np.zeros(3), np.eye(3)), gaussian(mu, np.eye(3))) == pytest.approx(0.5 * mu @ mu)


def test_kl_is_asymmetric_for_different_covariances():
    p, q = gaussian([0.0], [[1.0]]), gaussian([0.0], [[4.0]])
    # 1-d closed form: log(s_q/s_p) + s_p^2 / (2 s_q^2) - 1/2
    assert gaussian_kl(p, q) == pytest.approx(np.log(2) + 1 / 8 - 0.5)
    assert gaussian_kl(q, p) == pytest.approx(np.log(0.5) + 4 / 2 - 0.5)
    assert gaussian_kl(p, q) != pytest.approx(gaussian_kl(q, p))


def test_kl_matches_a_monte_carlo_estimate():
    rng = np.random.default_rng(2)
    p = gaussian([0.0, 1.0], [[1.0, 0.3], [0.3, 0.5]])
    q = gaussian([0.5, 0.0], [[2.0, -0.2], [-0.2, 1.0]])
    x = rng.multivariate_normal(p.mean, p.cov, size=200_000)

    def logpdf(g, x):
        diff = x - g.mean
        return -0.5 * (np.einsum("ij,jk,ik->i", diff, np.linalg.inv(g.cov), diff) + np.log(np.linalg.det(2 * np.pi * g.cov)))

    assert gaussian_kl(p, q) == pytest.approx(np.mean(logpdf(p, x) - logpdf(q, x)), rel=0.02)


@pytest.mark.parametrize("estimator", ["oas", "ledoit_wolf"])
def test_shrinkage_makes_25_samples_in_234_dims_invertible(estimator):
    rng = np.random.default_rng(3)
    samples = np.abs(rng.normal(size=(25, 234)))
    samples[:, :100] = 0.0  # pruned columns have zero variance
    assert np.linalg.matrix_rank(np.cov(samples.T)) < 25
    g = shrunk_gaussian(samples, estimator)
    assert 0 < g.shrinkage <= 1
    assert np.linalg.eigvalsh(g.cov).min() > 0
    np.testing.assert_allclose(g.mean, samples.mean(axis=0))
    assert np.isfinite(g.logdet())
    assert gaussian_kl(g, g) == pytest.approx(0.0, abs=1e-8)


def test_shrunk_gaussian_bad_input():
    with pytest.raises(ValueError, match="at least 2 samples"):
        shrunk_gaussian(np.ones((1, 4)))
    with pytest.raises(ValueError, match="not positive definite"):
        shrunk_gaussian(np.ones((5, 4)))  # identical samples: zero covariance
    with pytest.raises(ValueError, match="unknown shrinkage"):
        shrunk_gaussian(np.eye(3), "sample")
    with pytest.raises(ValueError, match="NaN"):
        shrunk_gaussian(np.array([[1.0, np.nan], [0.0, 1.0]]))


def test_kl_matrix_and_nearest():
    gs = [gaussian([0.0, 0.0], np.eye(2)), gaussian([0.1, 0.0], np.eye(2)), gaussian([3.0, 0.0], 2 * np.eye(2)), gaussian([0.0, 1.0], np.eye(2))]
    names = ["a", "b", "c", "d"]
    K = kl_matrix(gs)
    np.testing.assert_array_equal(np.diag(K), 0.0)
    assert K[0, 1] == pytest.approx(0.005)
    assert K[0, 2] != pytest.approx(K[2, 0])
    nearest = nearest_affordances(K, names, k=3)
    assert [n for n, _ in nearest[0]] == ["b", "d", "c"]
    assert [n for n, _ in nearest[2]][0] in ("a", "b")
    assert all(name != own for own, row in zip(names, nearest) for name, _ in row)


def test_nearest_breaks_ties_by_name():
    K = np.array([[0, 1, 1], [1, 0, 1], [1, 1, 0]], float)
    assert [n for n, _ in nearest_affordances(K, ["z", "y", "x"], k=2)[0]] == ["x", "y"]
    with pytest.raises(ValueError):
        nearest_affordances(K, ["a", "b"], k=1)


def test_paper_table2_is_complete_and_never_self_referential():
    assert len(PAPER_TABLE2) == 23
    for name, neighbours in PAPER_TABLE2.items():
        assert len(set(neighbours)) == 3 and name not in neighbours
        assert set(neighbours) <= set(PAPER_TABLE2)


def test_shared_by_chance_counts_paper_neighbours_in_the_set():
    import pandas as pd

    from affordlearn.analysis.table2 import shared_by_chance

    everything = pd.DataFrame({"affordance": list(PAPER_TABLE2)})
    assert shared_by_chance(everything) == pytest.approx(23 * 9 / 22)
    # tool's paper neighbours are handle_grasping, scraping, stirring: two of them are here
    few = pd.DataFrame({"affordance": ["tool", "scraping", "stirring", "rolling"]})
    expected = (3 * 2 + 3 * 2 + 3 * 2 + 0) / 3  # scraping: tool, stirring; stirring: scraping, tool
    assert shared_by_chance(few) == pytest.approx(expected)
