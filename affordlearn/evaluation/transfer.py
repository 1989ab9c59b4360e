"""Synthetic to real: scoring models trained on one dataset on the labelled captures of another.

Pure functions over plain arrays; the ``transfer`` stage does the reading and writing.

- :func:`transfer_frame`: per affordance and on average, F1 and accuracy of each method's
  thresholded score and the ROC AUC of the score itself, beside two label-blind baselines.
- :func:`label_blind_scores`: those baselines' expected scores from the prevalence alone.
- :func:`per_object_frame`: how each method does on each real object (generality is judged
  across objects: every view of an object shares its labels).
- :func:`domain_shift_frame`: how well a classifier tells the two datasets apart from one
  feature group at a time (0.5 = indistinguishable), with object-grouped folds.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from affordlearn.evaluation.metrics import binary_scores, roc_auc
from affordlearn.evaluation.tables import Cell, display_name

#: Methods scored by the transfer stage, in table order, with their display names.
TRANSFER_METHODS: dict[str, str] = {"lmca": "LMCA-R", "knn": "kNN", "svm": "SVM", "cnn_svm": "CNN-SVM",
                                    "lmca_invariant": "LMCA-R, shared groups", "lmca_validated": "LMCA-R, real-validated"}
#: Label-blind baselines, in table order.
BLIND: dict[str, str] = {"always_positive": "Always positive", "prevalence": "Prevalence coin"}


def label_blind_scores(prevalence: float) -> dict[str, float]:
    """Expected F1 and accuracy of the two label-blind answers at a share ``prevalence`` of positives.

    ``always_positive`` says yes to every capture: precision = prevalence, recall = 1, so
    F1 = 2 pi / (1 + pi), accuracy = pi. ``prevalence`` says yes at random with probability pi
    (the coin that matches the share of positives): its expected confusion counts give
    precision = recall = pi, so F1 = pi, accuracy = pi^2 + (1 - pi)^2. Neither ranks captures,
    so both have ROC AUC 0.5.
    """
    pi = float(prevalence)
    if not 0.0 <= pi <= 1.0:
        raise ValueError(f"prevalence must be in [0, 1], got {pi}")
    return {
        "always_positive_f1": 2.0 * pi / (1.0 + pi) if pi > 0 else 0.0,
        "always_positive_accuracy": pi,
        "always_positive_auc": 0.5,
        "prevalence_f1": pi,
        "prevalence_accuracy": pi * pi + (1.0 - pi) ** 2,
        "prevalence_auc": 0.5,
    }


def scored_affordances(labels: Mapping[str, np.ndarray], objects: np.ndarray) -> list[str]:
    """The affordances with at least one positive and one negative object (AUC needs both)."""
    objects = np.asarray(objects).astype(str)
    kept = []
    for affordance, y in labels.items():
        y = np.asarray(y, dtype=bool)
        if np.unique(objects[y]).size >= 1 and np.unique(objects[~y]).size >= 1:
            kept.append(affordance)
    return kept


def transfer_frame(
    labels: Mapping[str, np.ndarray],
    objects: np.ndarray,
    scores: Mapping[str, Mapping[str, np.ndarray]],
    thresholds: Mapping[str, float],
) -> pd.DataFrame:
    """One row per affordance of ``labels`` then ``average`` (the mean over those rows).

    Parameters
    ----------
    labels : affordance -> (n,) bool, the real captures' labels (scored affordances only)
    objects : (n,) object of every capture
    scores : method -> affordance -> (n,) continuous score; a method may lack an affordance
    thresholds : method -> the score at or above which a capture is called positive

    Returns
    -------
    DataFrame with affordance, positives, negatives, positive_objects, prevalence, then for each
    method ``<m>_f1``, ``<m>_accuracy``, ``<m>_auc`` and for each label-blind baseline the same.
    """
    objects = np.asarray(objects).astype(str)
    rows = []
    for affordance, y in labels.items():
        y = np.asarray(y, dtype=bool)
        row: dict[str, object] = {"affordance": affordance, "positives": int(y.sum()), "negatives": int((~y).sum()),
                                  "positive_objects": int(np.unique(objects[y]).size),
                                  "prevalence": float(y.mean())}
        for method in scores:
            s = scores[method].get(affordance)
            if s is None or not np.all(np.isfinite(s)):
                row.update({f"{method}_f1": np.nan, f"{method}_accuracy": np.nan, f"{method}_auc": np.nan})
                continue
            s = np.asarray(s, dtype=np.float64)
            measured = binary_scores(y, s >= float(thresholds[method]))
            row.update({f"{method}_f1": measured["f1"], f"{method}_accuracy": measured["accuracy"],
                        f"{method}_auc": roc_auc(y, s)})
        row.update(label_blind_scores(float(y.mean())))
        rows.append(row)
    table = pd.DataFrame(rows)
    if not len(table):
        return table
    average = {"affordance": "average", "positives": np.nan, "negatives": np.nan, "positive_objects": np.nan,
               "prevalence": float(table["prevalence"].mean())}
    for column in table.columns[5:]:
        average[column] = float(table[column].mean(skipna=False))
    return pd.concat([table, pd.DataFrame([average])], ignore_index=True)


def transfer_cells(table: pd.DataFrame, methods: Sequence[str]) -> tuple[list[str], list[list[Cell]]]:
    """Header and cells: per method "F1 / AUC (accuracy %)", label-blind "F1 (accuracy %)".

    Bold: the best F1 of the row among methods and baselines, at the printed precision.
    """
    header = ["Affordance (pos, neg captures)"] + [TRANSFER_METHODS[m] for m in methods] + list(BLIND.values())
    body = []
    for _, row in table.iterrows():
        name = "**Average**" if row["affordance"] == "average" else (
            f"{display_name(str(row['affordance']))} ({int(row['positives'])}, {int(row['negatives'])})")
        f1s = {m: round(float(row[f"{m}_f1"]), 2) for m in [*methods, *BLIND] if np.isfinite(row[f"{m}_f1"])}
        best = max(f1s.values()) if f1s else None
        cells = [Cell(name)]
        for m in methods:
            if not np.isfinite(row[f"{m}_f1"]):
                cells.append(Cell("n/a"))
                continue
            cells.append(Cell(f"{row[f'{m}_f1']:.2f} / {row[f'{m}_auc']:.2f} ({100 * row[f'{m}_accuracy']:.0f})",
                              bold=f1s[m] == best))
        for b in BLIND:
            cells.append(Cell(f"{row[f'{b}_f1']:.2f} ({100 * row[f'{b}_accuracy']:.0f})", bold=f1s[b] == best))
        body.append(cells)
    return header, body


def per_object_frame(
    labels: Mapping[str, np.ndarray],
    objects: np.ndarray,
    predicted: Mapping[str, Mapping[str, np.ndarray]],
) -> pd.DataFrame:
    """Per real object and method: F1 and accuracy over its (capture, scored affordance) answers.

    Every view of an object carries the object's labels, so each row asks: over this object's
    captures, which of its affordances did the method find, and which did it claim wrongly.

    Parameters
    ----------
    labels : affordance -> (n,) bool
    objects : (n,) object of every capture
    predicted : method -> affordance -> (n,) bool

    Returns
    -------
    DataFrame with object, captures, positive_affordances, then ``<m>_f1`` and ``<m>_accuracy``,
    one row per object (sorted) then ``average`` (mean over objects, each object weighted once).
    """
    objects = np.asarray(objects).astype(str)
    affordances = list(labels)
    rows = []
    for obj in sorted(np.unique(objects)):
        mask = objects == obj
        truth = np.stack([np.asarray(labels[a], dtype=bool)[mask] for a in affordances])
        row: dict[str, object] = {"object": obj, "captures": int(mask.sum()),
                                  "positive_affordances": int(truth[:, 0].sum()) if truth.size else 0}
        for method, by_affordance in predicted.items():
            if any(a not in by_affordance for a in affordances):
                row.update({f"{method}_f1": np.nan, f"{method}_accuracy": np.nan})
                continue
            guess = np.stack([np.asarray(by_affordance[a], dtype=bool)[mask] for a in affordances])
            measured = binary_scores(truth.ravel(), guess.ravel())
            row.update({f"{method}_f1": measured["f1"], f"{method}_accuracy": measured["accuracy"]})
        rows.append(row)
    table = pd.DataFrame(rows)
    if len(table):
        average = {"object": "average", "captures": np.nan, "positive_affordances": np.nan}
        for column in table.columns[3:]:
            average[column] = float(table[column].mean(skipna=False))
        table = pd.concat([table, pd.DataFrame([average])], ignore_index=True)
    return table


def per_object_cells(table: pd.DataFrame, methods: Sequence[str]) -> tuple[list[str], list[list[Cell]]]:
    """Header and cells: per method "F1 (accuracy %)" on each object's answers."""
    header = ["Object (captures, positive affordances)"] + [TRANSFER_METHODS[m] for m in methods]
    body = []
    for _, row in table.iterrows():
        if row["object"] == "average":
            name = "**Mean over objects**"
        else:
            name = f"{row['object']} ({int(row['captures'])}, {int(row['positive_affordances'])})"
        cells = [Cell(name)]
        for m in methods:
            value = row[f"{m}_f1"]
            cells.append(Cell("n/a") if not np.isfinite(value)
                         else Cell(f"{value:.2f} ({100 * row[f'{m}_accuracy']:.0f})"))
        body.append(cells)
    return header, body


def grouped_folds(domain: np.ndarray, groups: np.ndarray, n_folds: int) -> np.ndarray:
    """Fold id of every sample: whole groups (objects) per fold, each domain spread over the folds.

    Deterministic: within each domain the groups, in sorted order, are dealt round-robin to the
    folds, largest first, so every fold holds objects of both domains when each has >= n_folds.
    """
    domain = np.asarray(domain)
    groups = np.asarray(groups).astype(str)
    fold = np.full(domain.shape[0], -1, dtype=np.int64)
    for d in np.unique(domain):
        names, sizes = np.unique(groups[domain == d], return_counts=True)
        order = np.lexsort((names, -sizes))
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
) -> pd.DataFrame:
    """Per feature group (name, start, stop), and for all columns: how distinguishable a and b are.

    Returns a DataFrame with group, columns and auc (out-of-fold, object-grouped folds), one row
    per group in the given order, then ``all``.
    """
    X = np.vstack([X_a, X_b])
    domain = np.r_[np.zeros(X_a.shape[0], bool), np.ones(X_b.shape[0], bool)]
    groups = np.r_[np.asarray(groups_a).astype(str), np.asarray(groups_b).astype(str)]
    fold = grouped_folds(domain, groups, n_folds)
    rows = [{"group": name, "columns": stop - start, "auc": domain_shift_auc(X[:, start:stop], domain, fold)}
            for name, start, stop in feature_groups]
    rows.append({"group": "all", "columns": X.shape[1], "auc": domain_shift_auc(X, domain, fold)})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------
# Choosing feature groups and LMCA-R's (c, lambda) on labelled real objects kept apart from those scored.

def object_folds(objects: np.ndarray, n_folds: int, seed: int) -> np.ndarray:
    """Fold id of every capture: the distinct objects, in a seeded order, dealt round-robin to folds."""
    objects = np.asarray(objects).astype(str)
    names = np.unique(objects)
    if not 2 <= int(n_folds) <= names.size:
        raise ValueError(f"need 2 <= folds <= {names.size} objects, got {n_folds}")
    order = np.random.default_rng(int(seed)).permutation(names.size)
    fold_of = {names[j]: i % int(n_folds) for i, j in enumerate(order)}
    return np.array([fold_of[o] for o in objects], dtype=np.int64)


def nested_group_drops(shift: pd.DataFrame) -> list[list[str]]:
    """Candidate sets of groups to leave out: none, then the 1, 2, ... most shifted (highest AUC).

    ``shift`` is :func:`domain_shift_frame`'s output; the ``all`` row is ignored and at least one
    group is always kept. Ties in AUC keep the table's order.
    """
    per_group = shift[shift["group"] != "all"]
    order = per_group.sort_values("auc", ascending=False, kind="stable")["group"].tolist()
    return [order[:k] for k in range(len(order))]


def shared_groups(shift: pd.DataFrame, max_auc: float) -> list[str]:
    """The feature groups the two domains share: those a classifier tells apart with ROC AUC <= ``max_auc``.

    ``shift`` is :func:`domain_shift_frame`'s output (the ``all`` row is ignored). It needs only
    the features of both domains, never a label, so choosing the groups this way looks at no
    answer of the captures it scores. Groups keep the table's order.
    """
    per_group = shift[shift["group"] != "all"]
    return per_group.loc[per_group["auc"].to_numpy(float) <= float(max_auc), "group"].tolist()


def mean_validation_auc(
    fit_share,
    labels: Mapping[str, np.ndarray],
    validation: np.ndarray,
    objects: np.ndarray,
) -> float:
    """Mean ROC AUC over the affordances with a positive and a negative validation object.

    ``fit_share(affordance) -> (n_validation,) score`` scores the validation captures; NaN when
    no affordance can be validated.
    """
    objects = np.asarray(objects).astype(str)[validation]
    aucs = []
    for affordance, y in labels.items():
        y_val = np.asarray(y, dtype=bool)[validation]
        if np.unique(objects[y_val]).size and np.unique(objects[~y_val]).size:
            aucs.append(roc_auc(y_val, fit_share(affordance)))
    return float(np.mean(aucs)) if aucs else float("nan")
