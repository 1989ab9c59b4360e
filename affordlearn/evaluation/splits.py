"""Seeded train/test splits and CV folds shared by LMCA-R and every baseline (paper, Experiments).

The paper draws 25 random 70/30 train/test splits and picks hyper-parameters by 5-fold CV inside
each training split. Splits are stratified on the affordance being learnt, so every split keeps
the class balance; with ``group_by`` (e.g. the object id) all captures of a group fall on one side,
which real datasets with many views per object need (otherwise near-duplicate views leak across).

Every split of an affordance derives its randomness from ``(seed, affordance)`` alone, so the
splits of ``stirring`` are the same whether it is trained alone, in a sweep, or with all 23.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping
from typing import Any

import numpy as np


def affordance_seed(seed: int, affordance: str) -> np.random.SeedSequence:
    """The seed sequence of one affordance: independent of which other affordances run."""
    return np.random.SeedSequence([int(seed), zlib.crc32(affordance.encode("utf-8"))])


def split_seeds(seed: int, affordance: str, n_splits: int) -> list[int]:
    """One 32-bit integer seed per split (CV folds, estimator initialisation) of an affordance."""
    children = affordance_seed(seed, affordance).spawn(n_splits + 1)[1:]
    return [int(child.generate_state(1)[0]) for child in children]


def _n_train(n_members: int, train_fraction: float) -> int:
    """Members of one class that go to training: round(fraction * n), keeping >= 1 on each side."""
    n = int(round(train_fraction * n_members))
    if n_members >= 2:
        n = min(max(n, 1), n_members - 1)
    return n


def stratified_splits(
    y: np.ndarray,
    n_splits: int,
    train_fraction: float,
    rng: np.random.Generator,
    groups: np.ndarray | None = None,
) -> np.ndarray:
    """Boolean training masks of ``n_splits`` stratified random train/test splits.

    Parameters
    ----------
    y : ndarray of shape (N,)
        Binary labels.
    n_splits : int
    train_fraction : float
        Fraction of each class (of its groups, with ``groups``) that goes to training.
    rng : numpy Generator
        The only source of randomness.
    groups : ndarray of shape (N,), optional
        Group id per sample (e.g. object). All samples of a group land on the same side; a
        group's class is its majority label (labels are per object, so in practice exact).

    Returns
    -------
    train : ndarray of bool, shape (n_splits, N)
        ``train[s, i]`` is True when sample i is in the training part of split s. Each class
        with at least two members (groups) has at least one member on each side.
    """
    y = np.asarray(y).astype(bool)
    if y.ndim != 1:
        raise ValueError(f"y must be 1-D, got shape {y.shape}")
    if not 0.0 < train_fraction < 1.0:
        raise ValueError(f"train_fraction must be in (0, 1), got {train_fraction}")
    if groups is None:
        unit_of_sample = np.arange(y.size)
        unit_label = y
    else:
        groups = np.asarray(groups)
        if groups.shape != y.shape:
            raise ValueError(f"groups has shape {groups.shape}, expected {y.shape}")
        _, unit_of_sample = np.unique(groups, return_inverse=True)
        n_units = int(unit_of_sample.max()) + 1 if y.size else 0
        positives = np.bincount(unit_of_sample, weights=y, minlength=n_units)
        sizes = np.bincount(unit_of_sample, minlength=n_units)
        unit_label = positives * 2 >= sizes
    units_by_class = [np.flatnonzero(unit_label == label) for label in (False, True)]
    train = np.zeros((n_splits, y.size), dtype=bool)
    for s in range(n_splits):
        unit_in_train = np.zeros(unit_label.size, dtype=bool)
        for members in units_by_class:
            chosen = rng.permutation(members)[: _n_train(members.size, train_fraction)]
            unit_in_train[chosen] = True
        train[s] = unit_in_train[unit_of_sample]
    return train


def stratified_folds(
    y: np.ndarray,
    n_folds: int,
    rng: np.random.Generator,
    groups: np.ndarray | None = None,
) -> np.ndarray:
    """Fold id (0 .. n_folds-1) of every sample for stratified K-fold cross-validation.

    Each class (of groups, with ``groups``) is shuffled and dealt round-robin over the folds,
    starting each class where the previous one stopped so fold sizes stay even. With groups,
    every sample of a group shares the group's fold.

    Returns
    -------
    fold : ndarray of int8, shape (N,)
    """
    y = np.asarray(y).astype(bool)
    if n_folds < 2:
        raise ValueError(f"n_folds must be >= 2, got {n_folds}")
    if groups is None:
        unit_of_sample = np.arange(y.size)
        unit_label = y
    else:
        _, unit_of_sample = np.unique(np.asarray(groups), return_inverse=True)
        n_units = int(unit_of_sample.max()) + 1 if y.size else 0
        positives = np.bincount(unit_of_sample, weights=y, minlength=n_units)
        unit_label = positives * 2 >= np.bincount(unit_of_sample, minlength=n_units)
    unit_fold = np.zeros(unit_label.size, dtype=np.int8)
    offset = 0
    # The rarer class is dealt first so its few members spread over distinct folds.
    for label in sorted((False, True), key=lambda lab: int(np.sum(unit_label == lab))):
        members = rng.permutation(np.flatnonzero(unit_label == label))
        unit_fold[members] = (offset + np.arange(members.size)) % n_folds
        offset = (offset + members.size) % n_folds
    return unit_fold[unit_of_sample]


def folds_to_indices(fold: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(train indices, validation indices) per fold, the form scikit-learn's ``cv=`` accepts.

    Folds that end up empty (fewer units than folds) are dropped.
    """
    fold = np.asarray(fold)
    pairs = []
    for f in np.unique(fold):
        val = np.flatnonzero(fold == f)
        tr = np.flatnonzero(fold != f)
        if val.size and tr.size:
            pairs.append((tr, val))
    return pairs


def test_train_ratio(train: np.ndarray, status: np.ndarray) -> float:
    """The mean n_test / n_train of a model's trained splits (``train``: split x capture masks; the
    Nadeau-Bengio correction's ratio), NaN when no split trained."""
    n_train = np.asarray(train, dtype=bool)[np.asarray(status).astype(str) == "ok"].sum(axis=1)
    return float(np.mean((np.asarray(train).shape[1] - n_train) / n_train)) if n_train.size else float("nan")


def class_counts(y: np.ndarray, mask: np.ndarray | None = None) -> tuple[int, int]:
    """(positives, negatives) among the samples selected by ``mask`` (all when None)."""
    y = np.asarray(y).astype(bool)
    if mask is not None:
        y = y[np.asarray(mask, dtype=bool)]
    n_pos = int(y.sum())
    return n_pos, int(y.size - n_pos)


def _plural(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def trainability(
    y: np.ndarray,
    train_mask: np.ndarray,
    n_neighbors: int,
    fold: np.ndarray | None = None,
    groups: np.ndarray | None = None,
    group_name: str = "object",
) -> str:
    """"ok", or why a training split cannot train a k-NN metric.

    Each class needs k + 1 members in the training split (every sample needs k same-class target
    neighbours besides itself), and, when ``fold`` (CV fold id per sample) is given, in the
    training part of every CV fold too, since LMCA-R is fitted there to choose c and lambda.
    The reason names the class's count in the training split: "not trainable: 4 positives";
    with ``groups`` it counts groups, which is what a group split can lack:
    "not trainable: 1 positive object in training".
    """
    y = np.asarray(y).astype(bool)
    train_mask = np.asarray(train_mask, dtype=bool)
    n_pos, n_neg = class_counts(y, train_mask)
    need = n_neighbors + 1
    fewest_pos, fewest_neg = n_pos, n_neg
    if fold is not None:
        fold_train = np.asarray(fold)[train_mask]
        y_train = y[train_mask]
        for f in np.unique(fold_train):
            keep = fold_train != f
            fewest_pos = min(fewest_pos, int(y_train[keep].sum()))
            fewest_neg = min(fewest_neg, int((~y_train[keep]).sum()))
    for fewest, count, kind, positive in ((fewest_pos, n_pos, "positive", True), (fewest_neg, n_neg, "negative", False)):
        if fewest >= need:
            continue
        if groups is None:
            return f"not trainable: {_plural(count, kind)}"
        members = np.asarray(groups)[train_mask & (y == positive)]
        return f"not trainable: {_plural(np.unique(members).size, f'{kind} {group_name}')} in training"
    return "ok"


def group_class_counts(y: np.ndarray, groups: np.ndarray) -> tuple[int, int]:
    """(positive groups, negative groups), a group's class being its majority label."""
    y = np.asarray(y).astype(bool)
    _, unit_of_sample = np.unique(np.asarray(groups), return_inverse=True)
    n_units = int(unit_of_sample.max()) + 1 if y.size else 0
    positives = np.bincount(unit_of_sample, weights=y, minlength=n_units)
    unit_label = positives * 2 >= np.bincount(unit_of_sample, minlength=n_units)
    n_pos = int(unit_label.sum())
    return n_pos, int(unit_label.size - n_pos)


def plan_affordance(
    y: np.ndarray,
    affordance: str,
    *,
    seed: int,
    split_cfg: Mapping[str, Any],
    n_neighbors: int,
    groups: np.ndarray | None,
) -> dict[str, Any]:
    """An affordance's split plan: training masks, CV folds, seeds and which splits can train.

    The one place the plan is drawn: train fits it, and transfer redraws it with ``group_by``
    for LMCA-R shared (``lmca_shared.group_by``).

    Parameters
    ----------
    y : ndarray (N,) of bool, the affordance's labels
    affordance : str, whose name seeds the plan with ``seed`` (:func:`affordance_seed`)
    split_cfg : the ``split`` config (n_splits, train_fraction, cv_folds, group_by: its name in messages)
    n_neighbors : int, LMCA-R's k (a CV fold must train on more than k of each class)
    groups : ndarray (N,) or None, the group of every sample (e.g. its object): each group on one side

    Returns
    -------
    dict with train (S, N) bool, fold (S, N) int8 (-1 on test samples), seeds (S,) and status
    (S,): "ok" or why that split cannot train.
    """
    n_splits = int(split_cfg["n_splits"])
    rng = np.random.default_rng(affordance_seed(seed, affordance))
    train = stratified_splits(y, n_splits, float(split_cfg["train_fraction"]), rng, groups)
    seeds = split_seeds(seed, affordance, n_splits)
    folds = np.full(train.shape, -1, dtype=np.int8)
    status = []
    group_problem = None
    group_name = str(split_cfg.get("group_by") or "group")
    if groups is not None:
        # a class needs a group on each side of the split before anything else can work
        n_pos_groups, n_neg_groups = group_class_counts(y, groups)
        if n_pos_groups < 2:
            group_problem = f"not trainable: {n_pos_groups} positive {group_name}{'' if n_pos_groups == 1 else 's'}"
        elif n_neg_groups < 2:
            group_problem = f"not trainable: {n_neg_groups} negative {group_name}{'' if n_neg_groups == 1 else 's'}"
    for s in range(n_splits):
        mask = train[s]
        folds[s, mask] = stratified_folds(
            y[mask], int(split_cfg["cv_folds"]), np.random.default_rng(seeds[s]),
            None if groups is None else groups[mask],
        )
        status.append(group_problem or trainability(y, mask, n_neighbors, folds[s], groups, group_name))
    return {"train": train, "fold": folds, "seeds": seeds, "status": status}
