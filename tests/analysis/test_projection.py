"""Feature projection: per-point importance from bin/codeword weights."""

import numpy as np
import pytest

from affordlearn.analysis.projection import normalise_by_max, point_group_weights, point_importance
from affordlearn.features.groups import FeatureGroup

GROUPS = [
    FeatureGroup("volume", 0, 1),
    FeatureGroup("grad", 1, 4, point_based=True),
    FeatureGroup("fpfh", 4, 7, point_based=True),
    FeatureGroup("material", 7, 9),
]


def test_point_group_weights_renormalise_the_point_based_subset():
    weights = np.array([0.4, 0.1, 0.0, 0.1, 0.2, 0.1, 0.0, 0.05, 0.05])
    w = point_group_weights(weights, GROUPS)
    assert set(w) == {"grad", "fpfh"}
    np.testing.assert_allclose(w["grad"], [0.2, 0.0, 0.2])
    np.testing.assert_allclose(w["fpfh"], [0.4, 0.2, 0.0])
    assert sum(v.sum() for v in w.values()) == pytest.approx(1.0)
    zero = point_group_weights(np.r_[1.0, np.zeros(8)], GROUPS)
    assert all((v == 0).all() for v in zero.values())
    with pytest.raises(ValueError, match="no point-based"):
        point_group_weights(weights, [FeatureGroup("volume", 0, 9)])


def test_point_importance_sums_the_weights_of_each_points_bins():
    w = {"grad": np.array([0.2, 0.0, 0.2]), "fpfh": np.array([0.4, 0.2, 0.0])}
    codes = {"grad": np.array([0, 1, 2, -1]), "fpfh": np.array([0, 0, 1, -1])}
    raw = point_importance(codes, w)
    np.testing.assert_allclose(raw, [0.6, 0.4, 0.4, 0.0])
    importance = normalise_by_max(raw)
    np.testing.assert_allclose(importance, [1.0, 2 / 3, 2 / 3, 0.0])
    assert importance.min() >= 0 and importance.max() == 1.0
    assert importance.argmax() == raw.argmax()


def test_random_codes_stay_in_unit_interval():
    rng = np.random.default_rng(0)
    w = {"grad": rng.random(11), "fpfh": rng.random(40)}
    codes = {"grad": rng.integers(-1, 11, 5000), "fpfh": rng.integers(-1, 40, 5000)}
    importance = normalise_by_max(point_importance(codes, w))
    assert importance.min() >= 0.0 and importance.max() == pytest.approx(1.0)


def test_bad_codes():
    w = {"grad": np.ones(3)}
    with pytest.raises(ValueError, match="expected -1 or 0..2"):
        point_importance({"grad": np.array([0, 3])}, w)
    with pytest.raises(ValueError, match="no per-point codes"):
        point_importance({}, w)
    with pytest.raises(ValueError, match="one length"):
        point_importance({"grad": np.array([0]), "fpfh": np.array([0, 1])}, {"grad": np.ones(3), "fpfh": np.ones(2)})


def test_normalise_by_max_edge_cases():
    np.testing.assert_array_equal(normalise_by_max(np.zeros(4)), np.zeros(4))
    assert normalise_by_max(np.array([])).size == 0


def test_part_lift_known_answers():
    from affordlearn.analysis.projection import part_lift

    labels = np.array([0, 0, 1, 1, 1, 1, 1, 1, -1])  # part 0 is a third of the object; one point off it
    importance = np.array([3.0, 3.0, 1, 1, 1, 1, 1, 1, 100.0])
    mass, share, lift = part_lift(importance, labels, {0})
    assert share == pytest.approx(2 / 8) and mass == pytest.approx(6 / 12) and lift == pytest.approx(2.0)
    # importance spread evenly: lift 1 whatever the part
    assert part_lift(np.ones(9), labels, {1})[2] == pytest.approx(1.0)
    # scale-free
    assert part_lift(importance * 7, labels, {0})[2] == pytest.approx(2.0)
    assert np.isnan(part_lift(importance, labels, {5})[2])
    assert np.isnan(part_lift(np.zeros(9), labels, {0})[2])
    with pytest.raises(ValueError):
        part_lift(importance[:3], labels, {0})


def test_bootstrap_interval_brackets_the_mean_and_narrows_with_more_values():
    from affordlearn.analysis.projection import bootstrap_mean_interval

    rng = np.random.default_rng(0)
    few = rng.normal(2.0, 0.5, 8)
    many = rng.normal(2.0, 0.5, 200)
    lo, hi = bootstrap_mean_interval(few, 0.95, 2000, np.random.default_rng(1))
    assert lo < few.mean() < hi
    lo2, hi2 = bootstrap_mean_interval(many, 0.95, 2000, np.random.default_rng(1))
    assert hi2 - lo2 < (hi - lo) / 2
    # 0.5 / sqrt(200) standard error: the 95 % interval is about +- 1.96 of it
    assert hi2 - lo2 == pytest.approx(2 * 1.96 * many.std() / np.sqrt(200), rel=0.2)
    assert bootstrap_mean_interval(few, 0.95, 100, np.random.default_rng(2)) == bootstrap_mean_interval(
        few, 0.95, 100, np.random.default_rng(2))
    assert np.isnan(bootstrap_mean_interval([1.0], 0.95, 100, rng)[0])
    with pytest.raises(ValueError):
        bootstrap_mean_interval(few, 1.5, 100, rng)
