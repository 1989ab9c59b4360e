"""Feature selection: magnitudes, normalised weights, group sums, KL to uniform."""

import numpy as np
import pytest

from affordlearn.analysis.selection import (
    column_magnitudes,
    group_kl_to_uniform,
    group_sums,
    kl_to_uniform,
    mean_normalised_weights,
    per_split_normalised_weights,
)
from affordlearn.features.groups import FeatureGroup, validate_groups

GROUPS = [FeatureGroup("a", 0, 1), FeatureGroup("b", 1, 4), FeatureGroup("c", 4, 8, point_based=True)]


def test_column_magnitudes_are_column_norms():
    L = np.zeros((2, 3, 4))
    L[0, :, 1] = [3.0, 4.0, 0.0]
    L[1, 2, 3] = -2.0
    np.testing.assert_allclose(column_magnitudes(L), [[0, 5, 0, 0], [0, 0, 0, 2]])
    np.testing.assert_allclose(column_magnitudes(L[0]), [[0, 5, 0, 0]])  # a single transform
    with pytest.raises(ValueError):
        column_magnitudes(np.zeros(3))


def test_mean_then_normalise_matches_the_paper():
    magnitudes = np.array([[1.0, 3.0, 0.0], [3.0, 1.0, 0.0]])
    np.testing.assert_allclose(mean_normalised_weights(magnitudes), [0.5, 0.5, 0.0])
    # averaging first: an all-zero split contributes zeros, it does not change the proportions
    np.testing.assert_allclose(mean_normalised_weights(np.vstack([magnitudes, np.zeros(3)])), [0.5, 0.5, 0.0])
    np.testing.assert_array_equal(mean_normalised_weights(np.zeros((3, 4))), np.zeros(4))


def test_per_split_normalisation_drops_empty_splits():
    weights, kept = per_split_normalised_weights(np.array([[1.0, 1.0], [0.0, 0.0], [0.0, 2.0]]))
    np.testing.assert_array_equal(kept, [True, False, True])
    np.testing.assert_allclose(weights, [[0.5, 0.5], [0.0, 1.0]])


def test_kl_to_uniform_known_answers():
    assert kl_to_uniform(np.ones(7)) == pytest.approx(0.0)
    assert kl_to_uniform(np.array([0.0, 0.0, 5.0, 0.0])) == pytest.approx(np.log(4))
    p = np.array([0.5, 0.25, 0.25])
    assert kl_to_uniform(2 * p) == pytest.approx(np.sum(p * np.log(p * 3)))  # scale-free
    assert np.isnan(kl_to_uniform(np.zeros(3)))


def test_group_sums_add_to_one_and_kl_per_group():
    rng = np.random.default_rng(0)
    weights = mean_normalised_weights(np.abs(rng.normal(size=(25, 8))))
    sums = group_sums(weights, GROUPS)
    assert sums.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(sums, [weights[0], weights[1:4].sum(), weights[4:].sum()])
    kls = group_kl_to_uniform(weights, GROUPS)
    assert kls[0] == 0.0
    assert (kls >= 0).all() and kls[2] <= np.log(4)


def test_validate_groups():
    validate_groups(GROUPS, 8)
    with pytest.raises(ValueError, match="cover 8 columns"):
        validate_groups(GROUPS, 9)
    with pytest.raises(ValueError, match="expected to start at 1"):
        validate_groups([FeatureGroup("a", 0, 1), FeatureGroup("b", 2, 4)], 4)
