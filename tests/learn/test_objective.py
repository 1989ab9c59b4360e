"""The vectorised LMCA-R objective against its definition (SPEC section 5)."""

import numpy as np
import pytest

from affordlearn.learn import group_soft_threshold, lmca_objective, smooth_hinge
from affordlearn.learn._objective import TripletProblem, penalty, target_neighbors


def brute_force_objective(X, y, L, c, lam, k):
    """E(L) by the triple loop of the paper's equation, with nothing precomputed."""
    n = len(y)
    total = 0.0
    for i in range(n):
        same = [j for j in range(n) if j != i and y[j] == y[i]]
        dist_same = [np.sum((X[i] - X[j]) ** 2) for j in same]
        targets = [same[p] for p in np.argsort(dist_same, kind="stable")[:k]]
        weight = n / np.sum(y == y[i])
        for j in targets:
            d_ij = np.sum((L @ (X[i] - X[j])) ** 2)
            total += weight * d_ij
            for l in range(n):
                if y[l] != y[i]:
                    d_il = np.sum((L @ (X[i] - X[l])) ** 2)
                    z = d_ij - d_il + 1.0
                    hinge = 0.0 if z <= 0 else (z * z / 2 if z < 1 else z - 0.5)
                    total += c * weight * hinge
    return total + lam * np.sum(np.linalg.norm(L, axis=0))


def central_differences(problem, X, L, c, eps=1e-6):
    """d(problem.value(X L^T, c)) / dL by central differences, one entry of L at a time."""
    numeric = np.zeros_like(L)
    for index in np.ndindex(L.shape):
        step = np.zeros_like(L)
        step[index] = eps
        numeric[index] = (problem.value(X @ (L + step).T, c) - problem.value(X @ (L - step).T, c)) / (2 * eps)
    return numeric


@pytest.mark.parametrize("n_classes, scale", [(2, 0.3), (2, 1.0), (3, 0.5)])
def test_objective_equals_brute_force_triple_loop(n_classes, scale):
    rng = np.random.default_rng(n_classes)
    X = rng.normal(size=(24, 5))
    y = np.arange(24) % n_classes
    rng.shuffle(y)
    L = scale * rng.normal(size=(2, 5))
    value, _ = lmca_objective(X, y, L, c=0.7, lam=0.3, n_neighbors=3)
    expected = brute_force_objective(X, y, L, 0.7, 0.3, 3)
    assert value == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("c", [0.0, 0.5, 4.0])
def test_gradient_matches_central_differences(c):
    rng = np.random.default_rng(7)
    X = rng.normal(size=(30, 6))
    y = np.sort((rng.random(30) < 0.4).astype(int))
    # a scale where some impostors sit in each branch of the smooth hinge
    L = 0.4 * rng.normal(size=(3, 6))
    problem = TripletProblem(X, y, 3)
    _, gradient = lmca_objective(X, y, L, c=c, lam=0.0, n_neighbors=3, problem=problem)
    numeric = central_differences(problem, X, L, c)
    relative_error = np.linalg.norm(gradient - numeric) / np.linalg.norm(numeric)
    assert relative_error < 1e-6


def test_hinge_branches_are_active_in_gradient_check():
    # Guards the finite-difference test above: its point must exercise the
    # quadratic and the linear branch of h, or it would not test them.
    rng = np.random.default_rng(7)
    X = rng.normal(size=(30, 6))
    y = np.sort((rng.random(30) < 0.4).astype(int))
    L = 0.4 * rng.normal(size=(3, 6))
    Z = X @ L.T
    targets = target_neighbors(X, y, 3)
    d_target = np.sum((Z[:, None, :] - Z[targets]) ** 2, axis=2)
    d_all = np.sum((Z[:, None, :] - Z[None, :, :]) ** 2, axis=2)
    margins = d_target[:, :, None] - d_all[:, None, :] + 1.0
    opposite = np.broadcast_to((y[:, None] != y[None, :])[:, None, :], margins.shape)
    margins = margins[opposite]
    assert np.any((margins > 0) & (margins < 1)) and np.any(margins >= 1) and np.any(margins <= 0)


def test_smooth_hinge_known_values():
    z = np.array([-2.0, 0.0, 0.5, 1.0, 3.0])
    assert np.allclose(smooth_hinge(z), [0.0, 0.0, 0.125, 0.5, 2.5])


def test_group_soft_threshold_shrinks_columns_and_zeroes_small_ones():
    L = np.array([[3.0, 0.1, 0.0], [4.0, 0.1, 2.0]])
    out = group_soft_threshold(L, 1.0)
    assert np.allclose(out[:, 0], L[:, 0] * (1 - 1.0 / 5.0))
    assert np.all(out[:, 1] == 0.0)
    assert np.allclose(out[:, 2], [0.0, 1.0])
    assert np.array_equal(group_soft_threshold(L, 0.0), L)


def test_target_neighbors_are_nearest_same_class_points():
    X = np.array([[0.0], [1.0], [3.0], [10.0], [0.5], [2.0]])
    y = np.array([0, 0, 0, 1, 1, 1])
    targets = target_neighbors(X, y, 2)
    assert targets[0].tolist() == [1, 2]
    assert targets[3].tolist() == [5, 4]
    assert targets[4].tolist() == [5, 3]


def test_target_neighbors_order_ties_by_index_and_match_a_full_sort():
    # points on a line at integer positions: many exact distance ties
    rng = np.random.default_rng(7)
    X = rng.integers(0, 6, size=(40, 1)).astype(float)
    y = rng.integers(0, 2, size=40)
    targets = target_neighbors(X, y, 3)
    for i in range(40):
        same = [j for j in range(40) if j != i and y[j] == y[i]]
        expected = sorted(same, key=lambda j: ((X[i, 0] - X[j, 0]) ** 2, j))[:3]
        assert targets[i].tolist() == expected


def test_compiled_proximal_step_is_the_group_soft_threshold():
    from affordlearn.learn._solver import _prox_step

    rng = np.random.default_rng(3)
    Y, grad = rng.normal(size=(3, 40)), rng.normal(size=(3, 40))
    out = np.empty_like(Y)
    kept = np.full(40, -1, dtype=np.int64)
    n_kept, pen, linear, quadratic = _prox_step(Y, grad, 0.1, 12.0, out, kept)
    expected = group_soft_threshold(Y - 0.1 * grad, 1.2)
    assert np.allclose(out, expected, rtol=0, atol=1e-14)
    assert 0 < np.sum(np.all(out == 0, axis=0)) < 40
    # the by-products of the same pass: kept columns, penalty, backtracking model terms
    nonzero = np.flatnonzero(np.any(expected != 0, axis=0))
    assert n_kept == nonzero.size and kept[:n_kept].tolist() == nonzero.tolist()
    assert pen == pytest.approx(penalty(expected), rel=1e-12)
    assert linear == pytest.approx(np.sum(grad * (expected - Y)), rel=1e-12)
    assert quadratic == pytest.approx(np.sum((expected - Y) ** 2), rel=1e-12)


def test_projection_over_kept_columns_equals_the_full_product():
    from affordlearn.learn._solver import _project_kept

    rng = np.random.default_rng(4)
    X, L = rng.normal(size=(30, 12)), rng.normal(size=(3, 12))
    L[:, [0, 4, 5, 11]] = 0.0
    kept = np.flatnonzero(np.any(L != 0, axis=0)).astype(np.int64)
    Z = np.full((30, 3), np.nan)
    _project_kept(np.ascontiguousarray(X.T), L, kept, kept.size, np.empty((3, 30)), Z)
    assert np.allclose(Z, X @ L.T, rtol=1e-12, atol=1e-12)
    # nothing kept: the projection is zero, not what the buffers held before
    _project_kept(np.ascontiguousarray(X.T), L, kept, 0, np.full((3, 30), 7.0), Z)
    assert np.all(Z == 0.0)


def test_pca_start_spans_the_leading_principal_directions():
    from sklearn.decomposition import PCA

    from affordlearn.learn._solver import pca_components

    rng = np.random.default_rng(5)
    # a clear spectrum: three strong directions, then noise
    X = rng.normal(size=(120, 3)) @ (rng.normal(size=(3, 50)) * 4.0) + rng.normal(size=(120, 50))
    components = pca_components(X, 3)
    reference = PCA(3).fit(X).components_
    assert np.allclose(components @ components.T, np.eye(3), atol=1e-10)
    # the same directions up to sign, in the same order
    assert np.allclose(np.abs(np.sum(components * reference, axis=1)), 1.0, atol=1e-6)
    rows = np.arange(3)
    assert np.all(components[rows, np.abs(components).argmax(axis=1)] > 0)
    # one PCA: the start is exactly the axes the evaluation's PCA baselines use
    from affordlearn.learn._solver import principal_axes

    np.testing.assert_array_equal(components, principal_axes(X, 3)[1])


def test_pca_start_of_rank_deficient_data_is_still_orthonormal():
    from affordlearn.learn._solver import pca_components

    rng = np.random.default_rng(6)
    X = np.outer(rng.normal(size=30), rng.normal(size=8))  # rank one
    components = pca_components(X, 3)
    assert components.shape == (3, 8) and np.all(np.isfinite(components))
    assert np.allclose(np.linalg.norm(components, axis=1), 1.0)
    # the one direction with variance comes first; the two without are fixed fillers
    centred = X - X.mean(axis=0)
    direction = np.linalg.svd(centred)[2][0]
    assert abs(components[0] @ direction) == pytest.approx(1.0)
    np.testing.assert_array_equal(pca_components(X, 3), components)


# --- the active-set objective (large N) ---


def _sorted_problem_data(seed, n=40, n_features=5, n_classes=2):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, n_features))
    y = np.sort(np.arange(n) % n_classes)
    return X, y, rng


@pytest.mark.parametrize("n_classes", [2, 3])
def test_active_set_holding_every_impostor_in_the_margin_is_exact(monkeypatch, n_classes):
    # A sample far smaller than the classes, so the equality comes from the active set alone:
    # with room for every point of the other classes, it holds all with a non-zero hinge.
    import affordlearn.learn._objective as objective

    monkeypatch.setattr(objective, "IMPOSTOR_SAMPLE", 3)
    X, y, rng = _sorted_problem_data(1, n_classes=n_classes)
    L = 0.5 * rng.normal(size=(2, 5))
    exact = TripletProblem(X, y, 3)
    active = TripletProblem(X, y, 3, n_impostors=len(y))
    Z = X @ L.T
    value, gz = exact.value_and_gz(Z, 0.7)
    active_value, active_gz = active.value_and_gz(Z, 0.7, refresh=True)
    # the set really is cut by the radius (else this would only test "all pairs")
    assert np.diff(active.impostor_ptr).min() < len(y) - len(y) // n_classes
    assert active_value == pytest.approx(value, rel=1e-12)
    np.testing.assert_allclose(active_gz, gz, rtol=1e-10, atol=1e-12)


def test_sample_of_whole_classes_makes_a_small_active_set_exact(monkeypatch):
    # Two impostors per point, but the sample is every point: each sampled one outside the
    # active set then stands for exactly itself (weight 1), and the push term is all pairs.
    import affordlearn.learn._objective as objective

    monkeypatch.setattr(objective, "IMPOSTOR_SAMPLE", 10_000)
    X, y, rng = _sorted_problem_data(2)
    L = 0.5 * rng.normal(size=(2, 5))
    active = TripletProblem(X, y, 3, n_impostors=2)
    value = active.value(X @ L.T, 1.3, refresh=True)
    assert np.allclose(active.impostor_weight, 1.0)
    assert value == pytest.approx(TripletProblem(X, y, 3).value(X @ L.T, 1.3), rel=1e-12)


def test_truncated_active_set_weights_the_sample_by_the_share_it_stands_for(monkeypatch):
    import affordlearn.learn._objective as objective

    monkeypatch.setattr(objective, "IMPOSTOR_SAMPLE", 8)
    X, y, rng = _sorted_problem_data(3)
    active = TripletProblem(X, y, 3, n_impostors=2)
    active.refresh(X @ (0.1 * rng.normal(size=(2, 5))).T)  # small map: all inside the margin
    for i in (0, 25):
        row = slice(active.impostor_ptr[i], active.impostor_ptr[i + 1])
        weights = active.impostor_weight[row]
        # 2 active (weight 1); the rest of the other class (18 points) spread over the
        # sampled points outside the active set
        assert np.sum(weights == 1.0) >= 2
        assert weights.sum() == pytest.approx(20.0)


def test_active_set_gradient_matches_central_differences(monkeypatch):
    import affordlearn.learn._objective as objective

    monkeypatch.setattr(objective, "IMPOSTOR_SAMPLE", 12)
    X, y, rng = _sorted_problem_data(7, n=30, n_features=6)
    L = 0.4 * rng.normal(size=(3, 6))
    problem = TripletProblem(X, y, 3, n_impostors=4)
    problem.refresh(X @ L.T)  # then held fixed: the objective of one active set
    weights = problem.impostor_weight
    assert np.any(weights == 1.0) and np.any(weights > 1.0)  # both kinds of pair present
    _, gradient = lmca_objective(X, y, L, c=0.8, lam=0.0, n_neighbors=3, problem=problem)
    numeric = central_differences(problem, X, L, 0.8)
    relative_error = np.linalg.norm(gradient - numeric) / np.linalg.norm(numeric)
    assert relative_error < 1e-6


def test_target_neighbors_in_row_blocks_equal_one_block(monkeypatch):
    import affordlearn.learn._objective as objective

    rng = np.random.default_rng(4)
    X = rng.normal(size=(90, 4))
    y = np.sort(rng.integers(0, 2, 90))
    whole = target_neighbors(X, y, 3)
    monkeypatch.setattr(objective, "_DISTANCE_BLOCK", 200)  # no class in one block
    monkeypatch.setattr(objective, "_ROW_BLOCK", 200)  # 4 rows of a 50-member class
    np.testing.assert_array_equal(target_neighbors(X, y, 3), whole)


def test_impostors_auto_is_exact_up_to_the_documented_size():
    from affordlearn.learn._objective import (
        ACTIVE_IMPOSTORS,
        EXACT_MAX_SAMPLES,
        resolve_impostors,
    )

    assert resolve_impostors("auto", EXACT_MAX_SAMPLES) is None
    assert resolve_impostors("auto", EXACT_MAX_SAMPLES + 1) == ACTIVE_IMPOSTORS
    assert resolve_impostors("all", 10**6) is None
    assert resolve_impostors(7, 10) == 7
    with pytest.raises(ValueError, match="impostors"):
        resolve_impostors(0, 10)
