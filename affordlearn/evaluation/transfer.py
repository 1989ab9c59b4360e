"""Synthetic to real: scoring models trained on one dataset on the labelled captures of another.

Pure functions over plain arrays; the ``transfer`` stage does the reading and writing.

- :func:`transfer_frame`: per affordance and on average, F1 and accuracy of each method's
  thresholded score and the ROC AUC of the score itself, beside two label-blind baselines.
- :func:`transfer_split_frame`, :func:`add_split_uncertainty`: the same scores of each split's
  model alone, their mean and standard error over the splits, and LMCA-R tested against each
  baseline on them (as Table 1 does).
- :func:`label_blind_scores`: those baselines' expected scores from the prevalence alone.
- :func:`per_object_frame`: how each method does on each real object (generality is judged
  across objects: every view of an object shares its labels).
- :func:`leave_one_object_out_frame`: each method's mean AUC with one real object left out, so a
  table of few objects says how much any one of them decides its mean.

Their arguments: ``labels`` affordance -> (n,) bool (the real captures' labels, scored affordances
only), ``objects`` (n,) the object of every capture, ``scores`` method -> affordance -> (n,)
continuous score (a method may lack an affordance), ``thresholds`` method -> the score at or above
which a capture is called positive.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from affordlearn.evaluation import significance
from affordlearn.evaluation.methods import names
from affordlearn.evaluation.metrics import binary_scores, roc_auc
from affordlearn.evaluation.tables import REFERENCE, Cell, best_methods, display_name, mark_of, method_cells, with_average_row

SPLIT_METRICS = ("f1", "accuracy", "auc")

#: The transfer table's methods, in table order, with their display names (from the one registry).
TRANSFER_METHODS: dict[str, str] = names(("lmca", "knn", "svm", "cnn_svm", "lmca_shared"))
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


def scored_affordances(labels: Mapping[str, np.ndarray]) -> list[str]:
    """The affordances with a positive and a negative capture, so object: AUC needs both."""
    return [a for a, y in labels.items() if np.asarray(y, dtype=bool).any() and not np.asarray(y, dtype=bool).all()]


def _measured(y: np.ndarray, score: np.ndarray, threshold: float) -> dict[str, float]:
    """F1 and accuracy of ``score >= threshold``, ROC AUC of the score."""
    measured = binary_scores(y, score >= float(threshold))
    return {"f1": measured["f1"], "accuracy": measured["accuracy"], "auc": roc_auc(y, score)}


def transfer_frame(labels: Mapping[str, np.ndarray], objects: np.ndarray,
                   scores: Mapping[str, Mapping[str, np.ndarray]], thresholds: Mapping[str, float]) -> pd.DataFrame:
    """One row per affordance of ``labels`` then ``average`` (the mean over those rows): affordance,
    positives, negatives, positive_objects, prevalence, then per method and label-blind baseline
    ``<m>_f1``, ``<m>_accuracy``, ``<m>_auc``."""
    objects = np.asarray(objects).astype(str)
    rows = []
    for affordance, y in labels.items():
        y = np.asarray(y, dtype=bool)
        row: dict[str, object] = {"affordance": affordance, "positives": int(y.sum()), "negatives": int((~y).sum()),
                                  "positive_objects": int(np.unique(objects[y]).size),
                                  "prevalence": float(y.mean())}
        for method in scores:
            s = np.asarray(scores[method].get(affordance, np.nan), dtype=np.float64)
            measured = _measured(y, s, thresholds[method]) if np.all(np.isfinite(s)) else dict.fromkeys(SPLIT_METRICS, np.nan)
            row.update({f"{method}_{k}": v for k, v in measured.items()})
        row.update(label_blind_scores(float(y.mean())))
        rows.append(row)
    return with_average_row(pd.DataFrame(rows), 3)


NO_TEST = significance.TestResult(float("nan"), float("nan"), float("nan"), float("nan"), 0)


def transfer_split_frame(labels: Mapping[str, np.ndarray], by_split: Mapping[str, Mapping[str, Mapping[int, np.ndarray]]],
                         thresholds: Mapping[str, float]) -> pd.DataFrame:
    """Each split model's own F1, accuracy and ROC AUC on the real captures (``by_split``: method ->
    affordance -> split -> that split model's score): affordance, method, split, f1, accuracy, auc, one
    row per split model that scored, in the order of ``labels``, of ``by_split``, of the splits."""
    rows = [{"affordance": affordance, "method": method, "split": int(split),
             **_measured(np.asarray(y, bool), np.asarray(score, np.float64), thresholds[method])}
            for affordance, y in labels.items() for method, by_affordance in by_split.items()
            for split, score in sorted(by_affordance.get(affordance, {}).items()) if np.all(np.isfinite(score))]
    return pd.DataFrame(rows, columns=["affordance", "method", "split", *SPLIT_METRICS])


def add_split_uncertainty(table: pd.DataFrame, per_split: pd.DataFrame, methods: Sequence[str],
                          test_train_ratio: Mapping[str, float], alpha: float) -> pd.DataFrame:
    """:func:`transfer_frame`'s table with the split models' scores: mean, standard error, tests.

    Per method with split models and metric: ``<m>_split_<metric>`` (the mean over splits of each
    split model's own score) and ``<m>_split_<metric>_se``, the Nadeau-Bengio corrected standard
    error with the training splits' n_test/n_train (``test_train_ratio`` per affordance: the split
    models share most of their training captures, so their scores are correlated, and the plain
    s / sqrt(J) would understate). It measures how much the score moves with the training split;
    the real captures are the same for every split, so it says nothing of how another sample of
    real objects would score (the per-object table speaks to that). Per baseline:
    ``<m>_lmca_minus_split_f1``, ``<m>_vs_lmca_p`` (the corrected resampled t-test of LMCA-R's
    against the baseline's per-split F1) and ``<m>_vs_lmca_mark``. On the average row the means
    and standard errors are those of each split's mean over the affordances, and the test is the
    Wilcoxon signed-rank test over the affordances' mean split F1, as in Table 1.
    """
    table = table.copy()
    rows = table["affordance"] != "average"
    affordances = list(table.loc[rows, "affordance"])
    ratio = {a: float(test_train_ratio[a]) for a in affordances}
    average_ratio = float(np.mean(list(ratio.values()))) if ratio else float("nan")
    has_splits = [m for m in methods if (per_split["method"] == m).any()]
    for method in has_splits:
        mine = per_split[per_split["method"] == method]
        for metric in SPLIT_METRICS:
            means, ses = [], []
            for affordance in affordances:
                values = mine.loc[mine["affordance"] == affordance, metric]
                means.append(float(values.mean()) if len(values) else float("nan"))
                ses.append(significance.corrected_standard_error(values, ratio[affordance]))
            split_means = mine[mine["affordance"].isin(affordances)].groupby("split")[metric].mean()
            table.loc[rows, f"{method}_split_{metric}"] = means
            table.loc[rows, f"{method}_split_{metric}_se"] = ses
            table.loc[~rows, f"{method}_split_{metric}"] = float(split_means.mean()) if len(split_means) else np.nan
            table.loc[~rows, f"{method}_split_{metric}_se"] = significance.corrected_standard_error(
                split_means, average_ratio)
    if REFERENCE not in has_splits:
        return table
    ref = per_split[per_split["method"] == REFERENCE]
    for method in (m for m in has_splits if m != REFERENCE):
        other = per_split[per_split["method"] == method]
        results = []
        for affordance in affordances:
            a = ref[ref["affordance"] == affordance].set_index("split")["f1"]
            b = other[other["affordance"] == affordance].set_index("split")["f1"]
            a, b = a.align(b, join="inner")
            results.append(significance.corrected_resampled_ttest(a.to_numpy(), b.to_numpy(), ratio[affordance])
                           if len(a) else NO_TEST)
        overall = significance.wilcoxon_signed_rank(table.loc[rows, f"{REFERENCE}_split_f1"].to_numpy(),
                                                    table.loc[rows, f"{method}_split_f1"].to_numpy())
        table[f"{method}_lmca_minus_split_f1"] = [*(r.mean_difference for r in results), overall.mean_difference]
        table[f"{method}_vs_lmca_p"] = [*(r.p_value for r in results), overall.p_value]
        table[f"{method}_vs_lmca_mark"] = [*(mark_of(r, alpha) for r in results), mark_of(overall, alpha)]
    return table


def transfer_cells(table: pd.DataFrame, methods: Sequence[str],
                   unit: str = "captures") -> tuple[list[str], list[list[Cell]]]:
    """Header and cells: per method "F1 / AUC (accuracy %)", label-blind "F1 (accuracy %)".

    With the split models' scores (:func:`add_split_uncertainty`) a method's cell adds
    "[F1±SE]", the mean and standard error of the split models' own F1, and a baseline's cell is
    marked where LMCA-R is significantly better or worse on them. Bold: the best F1 of the row
    among methods and baselines, at the printed precision.
    """
    def cell(row: pd.Series, m: str) -> Cell:
        text = f"{row[f'{m}_f1']:.2f} / {row[f'{m}_auc']:.2f} ({100 * row[f'{m}_accuracy']:.0f})"
        split_f1, se = row.get(f"{m}_split_f1", np.nan), row.get(f"{m}_split_f1_se", np.nan)
        if np.isfinite(split_f1):
            text += f" [{split_f1:.2f}\u00b1{se:.2f}]" if np.isfinite(se) else f" [{split_f1:.2f}]"
        mark = row.get(f"{m}_vs_lmca_mark", "")
        return Cell(text, bold=m in best_methods(row, [*methods, *BLIND]), mark=mark if isinstance(mark, str) else "")

    header, body = method_cells(table, methods, f"Affordance (pos, neg {unit})", lambda row: "**Average**"
                                if row["affordance"] == "average" else f"{display_name(str(row['affordance']))} "
                                f"({int(row['positives'])}, {int(row['negatives'])})", cell)
    for (_, row), cells in zip(table.iterrows(), body):
        best = best_methods(row, [*methods, *BLIND])
        cells += [Cell(f"{row[f'{b}_f1']:.2f} ({100 * row[f'{b}_accuracy']:.0f})", bold=b in best) for b in BLIND]
    return header + list(BLIND.values()), body


def pooled_by_object(long: pd.DataFrame, thresholds: Mapping[str, float]) -> tuple[
        dict[str, np.ndarray], np.ndarray, dict[str, dict[str, np.ndarray]]]:
    """An object judged by all its views: its score is the mean of its captures' scores
    (:func:`affordlearn.analysis.per_object.per_object_scores`), its label the object's. ``long``:
    scores.csv's rows. Returns (labels, objects, scores) as :func:`transfer_frame` takes them, one
    entry per real object (sorted)."""
    from affordlearn.analysis.per_object import per_object_scores

    pooled = per_object_scores(long, dict(thresholds)).sort_values(["object"], kind="stable")
    objects = np.array(sorted(pooled["object"].astype(str).unique()))
    first = pooled[pooled["method"] == pooled["method"].iloc[0]]
    labels = {a: rows.set_index("object").loc[objects, "y_true"].to_numpy(bool)
              for a, rows in first.groupby("affordance", sort=False)}
    scores = {m: {a: rows.set_index("object").loc[objects, "score"].to_numpy(float)
                  for a, rows in by_method.groupby("affordance", sort=False)}
              for m, by_method in pooled.groupby("method", sort=False)}
    return labels, objects, scores


def per_object_frame(labels: Mapping[str, np.ndarray], objects: np.ndarray,
                     predicted: Mapping[str, Mapping[str, np.ndarray]]) -> pd.DataFrame:
    """Per real object and method: F1 and accuracy over its (capture, scored affordance) answers
    (``predicted``: method -> affordance -> (n,) bool).

    Every view of an object carries the object's labels, so each row asks: over this object's
    captures, which of its affordances did the method find, and which did it claim wrongly. Columns
    object, captures, positive_affordances, then ``<m>_f1`` and ``<m>_accuracy``; one row per object
    (sorted) then ``average`` (mean over objects, each object weighted once).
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
    return with_average_row(pd.DataFrame(rows), 2)


def leave_one_object_out_frame(labels: Mapping[str, np.ndarray], objects: np.ndarray,
                               scores: Mapping[str, Mapping[str, np.ndarray]]) -> pd.DataFrame:
    """Each method's mean ROC AUC over the affordances, with every real object left out in turn.

    With ten real objects, one of them can move a mean AUC by as much as a method change does.
    Leaving each object's captures out and recomputing the mean shows how much the conclusion
    rests on any one object. An affordance is scored on what remains only if a positive and a
    negative object remain (:func:`scored_affordances`); leaving out its only positive object
    drops it from that row's mean, which ``affordances`` counts.

    Returns a DataFrame with ``left_out`` (``"none"`` first: every capture, the transfer table's mean AUC;
    then each object, sorted), ``affordances`` (how many are scored without it) and ``<m>_auc``
    per method (NaN where a method lacks a scored affordance).
    """
    objects = np.asarray(objects).astype(str)
    rows = []
    for left_out in ["none", *sorted(np.unique(objects))]:
        keep = objects != left_out
        kept_labels = {a: np.asarray(y, dtype=bool)[keep] for a, y in labels.items()}
        scored = scored_affordances(kept_labels)
        row: dict[str, object] = {"left_out": left_out, "affordances": len(scored)}
        for method, by_affordance in scores.items():
            if not scored or any(a not in by_affordance for a in scored):
                row[f"{method}_auc"] = np.nan
                continue
            row[f"{method}_auc"] = float(np.mean([roc_auc(kept_labels[a], np.asarray(by_affordance[a], float)[keep])
                                                  for a in scored]))
        rows.append(row)
    return pd.DataFrame(rows)


def leave_one_object_out_cells(table: pd.DataFrame, methods: Sequence[str]) -> tuple[list[str], list[list[Cell]]]:
    """Header and cells: mean AUC per left-out object (affordances scored), then each method's range."""
    header, body = method_cells(
        table, methods, "Left out (affordances scored)",
        lambda row: f"{'**None** (the table)' if row['left_out'] == 'none' else row['left_out']} ({int(row['affordances'])})",
        lambda row, m: Cell(f"{row[f'{m}_auc']:.3f}"), column="auc")
    ranges = leave_one_object_out_ranges(table, methods)
    body.append([Cell("**Range, one object left out**")]
                + [Cell("n/a") if ranges[m] is None else Cell(f"{ranges[m][0]:.3f}-{ranges[m][1]:.3f}") for m in methods])
    return header, body


def leave_one_object_out_ranges(table: pd.DataFrame, methods: Sequence[str]) -> dict[str, tuple[float, float] | None]:
    """Per method, the lowest and highest mean AUC with one object left out (None: no finite value)."""
    single = table[table["left_out"] != "none"]
    values = {m: single[f"{m}_auc"].to_numpy(float) for m in methods}
    return {m: (float(np.nanmin(v)), float(np.nanmax(v))) if np.isfinite(v).any() else None for m, v in values.items()}


def per_object_cells(table: pd.DataFrame, methods: Sequence[str]) -> tuple[list[str], list[list[Cell]]]:
    """Header and cells: per method "F1 (accuracy %)" on each object's answers."""
    return method_cells(
        table, methods, "Object (captures, positive affordances)",
        lambda row: "**Mean over objects**" if row["object"] == "average"
        else f"{row['object']} ({int(row['captures'])}, {int(row['positive_affordances'])})",
        lambda row, m: Cell(f"{row[f'{m}_f1']:.2f} ({100 * row[f'{m}_accuracy']:.0f})"))
