import numpy as np
import pytest

from affordlearn.evaluation.splits import (
    class_counts,
    folds_to_indices,
    group_class_counts,
    split_seeds,
    stratified_folds,
    stratified_splits,
    trainability,
)


def _labels(n_pos, n_neg):
    return np.r_[np.ones(n_pos, bool), np.zeros(n_neg, bool)]


def test_stratified_splits_keep_the_class_counts_of_every_split():
    y = _labels(39, 227)  # the paper's stirring counts
    train = stratified_splits(y, 25, 0.7, np.random.default_rng(0))
    assert train.shape == (25, 266)
    assert np.all(train[:, y].sum(1) == round(0.7 * 39))
    assert np.all(train[:, ~y].sum(1) == round(0.7 * 227))
    # 25 distinct random splits, not the same one 25 times
    assert len({row.tobytes() for row in train}) == 25


def test_splits_are_reproducible_from_the_seed_and_differ_across_seeds():
    y = _labels(20, 50)
    a = stratified_splits(y, 5, 0.7, np.random.default_rng(7))
    b = stratified_splits(y, 5, 0.7, np.random.default_rng(7))
    c = stratified_splits(y, 5, 0.7, np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_rare_class_keeps_one_member_on_each_side():
    y = _labels(2, 30)
    train = stratified_splits(y, 10, 0.7, np.random.default_rng(0))
    assert np.all(train[:, y].sum(1) == 1)
    y3 = _labels(3, 30)  # round(2.1) = 2 train, 1 test
    train3 = stratified_splits(y3, 10, 0.7, np.random.default_rng(0))
    assert np.all(train3[:, y3].sum(1) == 2)


def test_group_splits_never_separate_the_views_of_an_object():
    rng = np.random.default_rng(3)
    objects = np.repeat([f"obj{i}" for i in range(12)], rng.integers(2, 6, size=12))
    positive_objects = {"obj0", "obj3", "obj5", "obj8"}
    y = np.array([o in positive_objects for o in objects])
    train = stratified_splits(y, 20, 0.7, np.random.default_rng(1), groups=objects)
    for row in train:
        for obj in np.unique(objects):
            assert len(set(row[objects == obj])) == 1
        # 4 positive objects -> round(2.8) = 3 in training; 8 negatives -> round(5.6) = 6
        assert len(set(objects[row & y])) == 3
        assert len(set(objects[row & ~y])) == 6


def test_split_seeds_depend_on_the_affordance_not_on_its_neighbours():
    assert split_seeds(0, "stirring", 25) == split_seeds(0, "stirring", 25)
    assert split_seeds(0, "stirring", 25) != split_seeds(0, "pouring", 25)
    assert split_seeds(0, "stirring", 25) != split_seeds(1, "stirring", 25)
    assert split_seeds(0, "stirring", 3) == split_seeds(0, "stirring", 25)[:3]


def test_folds_are_stratified_and_balanced():
    y = _labels(27, 159)
    fold = stratified_folds(y, 5, np.random.default_rng(0))
    assert set(fold) == set(range(5))
    per_fold_pos = np.bincount(fold[y], minlength=5)
    per_fold_all = np.bincount(fold, minlength=5)
    assert per_fold_pos.max() - per_fold_pos.min() <= 1
    assert per_fold_all.max() - per_fold_all.min() <= 1
    pairs = folds_to_indices(fold)
    assert len(pairs) == 5
    seen = np.concatenate([va for _, va in pairs])
    assert np.array_equal(np.sort(seen), np.arange(y.size))
    for tr, va in pairs:
        assert np.intersect1d(tr, va).size == 0 and tr.size + va.size == y.size


def test_group_folds_keep_objects_together():
    objects = np.repeat(np.arange(10), 3)
    y = np.isin(objects, [1, 4, 7])
    fold = stratified_folds(y, 5, np.random.default_rng(0), groups=objects)
    for obj in range(10):
        assert len(set(fold[objects == obj])) == 1
    # the 3 positive objects land in 3 different folds
    assert len(set(fold[y])) == 3


def test_folds_to_indices_drops_empty_folds():
    fold = np.array([0, 0, 2, 2])
    assert len(folds_to_indices(fold)) == 2


def test_trainability_needs_k_plus_one_of_each_class():
    y = _labels(5, 20)
    mask = np.ones(25, bool)
    assert trainability(y, mask, 3) == "ok"
    mask[:2] = False  # 3 positives left
    assert trainability(y, mask, 3) == "not trainable: 3 positives"
    assert trainability(~y, np.ones(25, bool), 3).startswith("ok")
    assert trainability(_labels(20, 2), np.ones(22, bool), 3) == "not trainable: 2 negatives"


def test_trainability_checks_every_cv_fold():
    # 4 positives train a 3-NN metric, but 5-fold CV leaves one fold with 3 of them
    y = _labels(4, 40)
    fold = stratified_folds(y, 5, np.random.default_rng(0))
    assert trainability(y, np.ones(44, bool), 3) == "ok"
    assert trainability(y, np.ones(44, bool), 3, fold) == "not trainable: 4 positives"
    y5 = _labels(5, 40)
    assert trainability(y5, np.ones(45, bool), 3, stratified_folds(y5, 5, np.random.default_rng(0))) == "ok"


def test_counts():
    y = _labels(4, 6)
    assert class_counts(y) == (4, 6)
    assert class_counts(y, np.r_[np.ones(5, bool), np.zeros(5, bool)]) == (4, 1)
    groups = np.array(["a", "a", "b", "b", "c", "c", "d", "d", "e", "e"])
    assert group_class_counts(y, groups) == (2, 3)


def test_bad_arguments_raise():
    with pytest.raises(ValueError):
        stratified_splits(np.zeros(4), 2, 1.5, np.random.default_rng(0))
    with pytest.raises(ValueError):
        stratified_splits(np.zeros(4), 2, 0.7, np.random.default_rng(0), groups=np.zeros(3))
    with pytest.raises(ValueError):
        stratified_folds(np.zeros(4), 1, np.random.default_rng(0))


def test_trainability_in_group_mode_counts_objects():
    objects = np.repeat(np.arange(8), 6)
    y = np.isin(objects, [0, 1])  # 12 positive captures, but only 2 objects
    train = np.isin(objects, [0, 2, 3, 4, 5, 6])  # one positive object in training
    fold = stratified_folds(y[train], 5, np.random.default_rng(0), groups=objects[train])
    fold_full = np.full(y.size, -1)
    fold_full[train] = fold
    # 6 positive captures in training, but the fold holding that object leaves none
    assert trainability(y, train, 3, fold_full) == "not trainable: 6 positives"
    assert trainability(y, train, 3, fold_full, objects) == "not trainable: 1 positive object in training"
