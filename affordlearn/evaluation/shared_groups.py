"""LMCA-R shared's choice of feature groups and of splits, made without a label.

- :func:`domain_shift_frame`: how well a classifier tells the training captures from the batch being
  scored from one feature group at a time (0.5 = indistinguishable), with object-grouped folds.
- :func:`shared_groups`, :func:`group_columns`: the groups within the bound, as a column mask.
- :func:`grouped_jobs`: train's splits redrawn with each synthetic object's views on one side.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pandas as pd

from affordlearn.evaluation.metrics import roc_auc
from affordlearn.evaluation.splits import plan_affordance


def grouped_folds(domain: np.ndarray, groups: np.ndarray, n_folds: int, seed: int | None = None) -> np.ndarray:
    """Fold id of every sample: whole groups (objects) per fold, each domain spread over the folds.

    Within each domain the groups are dealt round-robin to the folds: without ``seed`` in sorted
    order, largest first (deterministic; every fold holds objects of both domains when each has
    >= n_folds), with ``seed`` in a random order seeded from it.
    """
    domain = np.asarray(domain)
    groups = np.asarray(groups).astype(str)
    rng = None if seed is None else np.random.default_rng(int(seed))
    fold = np.full(domain.shape[0], -1, dtype=np.int64)
    for d in np.unique(domain):
        names, sizes = np.unique(groups[domain == d], return_counts=True)
        order = np.lexsort((names, -sizes)) if rng is None else rng.permutation(names.size)
        for i, g in enumerate(names[order]):
            fold[(domain == d) & (groups == g)] = i % n_folds
    return fold


def domain_shift_auc(X: np.ndarray, domain: np.ndarray, fold: np.ndarray, C: float = 1.0) -> float:
    """Out-of-fold ROC AUC of an L2 logistic regression telling domain 1 from domain 0 on X.

    Standardised on each fold's training rows. 0.5: the two domains look the same in X; 1.0:
    every capture's domain is plain from X alone.
    """
    from sklearn.linear_model import LogisticRegression
    from sklearn.preprocessing import StandardScaler

    domain = np.asarray(domain, dtype=bool)
    out = np.full(domain.shape[0], np.nan)
    for f in np.unique(fold):
        test = fold == f
        train = ~test
        if np.unique(domain[train]).size < 2:
            continue
        scaler = StandardScaler().fit(X[train])
        clf = LogisticRegression(C=float(C), max_iter=1000).fit(scaler.transform(X[train]), domain[train])
        out[test] = clf.decision_function(scaler.transform(X[test]))
    keep = np.isfinite(out)
    return roc_auc(domain[keep], out[keep])


def domain_shift_frame(
    X_a: np.ndarray,
    X_b: np.ndarray,
    groups_a: np.ndarray,
    groups_b: np.ndarray,
    feature_groups: Sequence[tuple[str, int, int]],
    n_folds: int = 5,
    n_layouts: int = 1,
    seed: int = 0,
) -> pd.DataFrame:
    """Per feature group (name, start, stop), and for all columns: how distinguishable a and b are.

    Returns a DataFrame with group, columns, auc and auc_max, one row per group in the given
    order, then ``all``. Each AUC is out-of-fold over object-grouped folds; with ``n_layouts`` > 1
    it is measured on that many fold layouts (the first :func:`grouped_folds`' deterministic one,
    the others :func:`grouped_folds` seeded from ``seed``): ``auc`` is their mean and
    ``auc_max`` the highest. With ten real objects one layout's AUC moves by a few hundredths,
    enough to carry a group across a fixed bound; ``auc_max`` is the conservative reading.
    """
    X = np.vstack([X_a, X_b])
    domain = np.r_[np.zeros(X_a.shape[0], bool), np.ones(X_b.shape[0], bool)]
    groups = np.r_[np.asarray(groups_a).astype(str), np.asarray(groups_b).astype(str)]
    if int(n_layouts) < 1:
        raise ValueError(f"need at least one fold layout, got {n_layouts}")
    layouts = [grouped_folds(domain, groups, n_folds)]
    layouts += [grouped_folds(domain, groups, n_folds, int(seed) + k) for k in range(1, int(n_layouts))]
    columns = list(feature_groups) + [("all", 0, X.shape[1])]
    rows = []
    for name, start, stop in columns:
        aucs = [domain_shift_auc(X[:, start:stop], domain, fold) for fold in layouts]
        rows.append({"group": name, "columns": stop - start, "auc": float(np.mean(aucs)), "auc_max": float(np.max(aucs))})
    return pd.DataFrame(rows)


def shared_groups(shift: pd.DataFrame, max_auc: float) -> list[str]:
    """The feature groups the two domains share: those a classifier tells apart with ROC AUC <= ``max_auc``.

    ``shift`` is :func:`domain_shift_frame`'s output (the ``all`` row is ignored). A group is
    shared only when every fold layout's AUC is within the bound (``auc_max``; ``auc`` for a
    frame without it), so estimation noise cannot carry a group across the bound. It needs only
    the features of both domains, never a label, so choosing the groups this way looks at no
    answer of the captures it scores. Groups keep the table's order.
    """
    per_group = shift[shift["group"] != "all"]
    auc = per_group["auc_max" if "auc_max" in per_group.columns else "auc"].to_numpy(float)
    return per_group.loc[auc <= float(max_auc), "group"].tolist()


def group_columns(groups: Sequence, names: Sequence[str], n_columns: int) -> np.ndarray:
    """Boolean mask over ``n_columns`` feature columns: True on the columns of the groups named ``names``.

    ``groups`` are the features artifact's groups (anything with ``name``, ``start`` and ``stop``).
    """
    chosen = set(names)
    mask = np.zeros(int(n_columns), bool)
    for g in groups:
        if g.name in chosen:
            mask[g.start:g.stop] = True
    return mask


def grouped_jobs(jobs: list[dict[str, Any]], groups: np.ndarray, group_by: str, split_cfg: dict[str, Any],
                 seed: int, n_neighbors: int) -> tuple[list[dict[str, Any]], dict[str, str]]:
    """Train's (affordance, split) jobs redrawn with every member of a group (a synthetic object's views)
    on one side of each split and in one CV fold: the plan ``train split.group_by=<group_by>`` draws,
    with train's seed, splits and folds otherwise. Returns the jobs of the splits that can train, and
    per affordance without any the reason."""
    grouped_cfg = {**split_cfg, "group_by": group_by}
    redrawn, untrainable = [], {}
    for affordance in dict.fromkeys(job["affordance"] for job in jobs):
        y = next(job["y"] for job in jobs if job["affordance"] == affordance)
        plan = plan_affordance(y, affordance, seed=seed, split_cfg=grouped_cfg, n_neighbors=n_neighbors, groups=groups)
        ok = [s for s, status in enumerate(plan["status"]) if status == "ok"]
        if not ok:
            untrainable[affordance] = str(plan["status"][0])
        redrawn += [{"affordance": affordance, "split": s, "y": y, "train": plan["train"][s], "fold": plan["fold"][s],
                     "seed": int(plan["seeds"][s])} for s in ok]
    return redrawn, untrainable
