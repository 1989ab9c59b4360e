"""Synthetic-to-real scoring: ROC AUC, the label-blind baselines, per-object scores, domain shift."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from affordlearn.evaluation import shared_groups as sg
from affordlearn.evaluation import significance, transfer as tr
from affordlearn.evaluation.metrics import roc_auc
from affordlearn.evaluation.tables import LMCA_BETTER, render_latex, render_markdown


def test_roc_auc_known_answers():
    y = np.array([0, 0, 1, 1])
    assert roc_auc(y, np.array([0.1, 0.4, 0.35, 0.8])) == pytest.approx(0.75)  # one of 4 pairs wrong
    assert roc_auc(y, np.array([0.0, 0.1, 0.2, 0.3])) == 1.0
    assert roc_auc(y, np.array([0.3, 0.2, 0.1, 0.0])) == 0.0
    assert roc_auc(y, np.full(4, 0.5)) == 0.5  # ties count one half
    assert roc_auc(y, np.array([0.0, 0.5, 0.5, 1.0])) == pytest.approx(0.875)  # 3 pairs won, 1 tied
    assert np.isnan(roc_auc(np.ones(3), np.arange(3.0)))
    # invariant under any increasing transform; agrees with the pairwise definition
    rng = np.random.default_rng(0)
    y, s = rng.random(40) < 0.3, rng.integers(0, 5, 40).astype(float)
    pairs = [(1.0 if a > b else 0.5 if a == b else 0.0) for a in s[y] for b in s[~y]]
    assert roc_auc(y, s) == pytest.approx(np.mean(pairs))
    assert roc_auc(y, np.exp(s)) == pytest.approx(roc_auc(y, s))
    with pytest.raises(ValueError, match="shape"):
        roc_auc(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="NaN"):
        roc_auc(y, np.r_[np.nan, s[1:]])


def test_roc_auc_equals_scikit_learn_to_the_bit():
    from sklearn.metrics import roc_auc_score

    rng = np.random.default_rng(1)
    for n in (2, 5, 23, 100, 150):
        for ties in (False, True):
            y = rng.random(n) < 0.4
            y[:2] = [True, False]
            s = rng.normal(size=n)
            s = np.round(s, 1) if ties else s
            assert roc_auc(y, s) == roc_auc_score(y, s)


def test_label_blind_scores_match_their_definitions():
    pi = 0.25
    blind = tr.label_blind_scores(pi)
    assert blind["always_positive_f1"] == pytest.approx(0.4)  # precision 1/4, recall 1
    assert blind["always_positive_accuracy"] == 0.25
    assert blind["prevalence_f1"] == 0.25
    assert blind["prevalence_accuracy"] == pytest.approx(0.625)
    # the coin's expectation, by enumerating its outcomes on 4 captures (1 positive)
    y = np.array([1, 0, 0, 0], bool)
    outcomes = [(np.array(bits, bool), np.prod([pi if b else 1 - pi for b in bits]))
                for bits in np.ndindex(2, 2, 2, 2)]
    accuracy = sum(w * np.mean(p == y) for p, w in outcomes)
    assert accuracy == pytest.approx(blind["prevalence_accuracy"])
    assert tr.label_blind_scores(0.0)["always_positive_f1"] == 0.0
    with pytest.raises(ValueError):
        tr.label_blind_scores(1.5)


def _toy():
    # 3 objects x 2 captures; A is positive on obj a only, B on a and b
    objects = np.array(["a", "a", "b", "b", "c", "c"])
    labels = {"A": np.array([1, 1, 0, 0, 0, 0], bool), "B": np.array([1, 1, 1, 1, 0, 0], bool)}
    scores = {"m": {"A": np.array([0.9, 0.6, 0.7, 0.1, 0.0, 0.2]), "B": np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])}}
    return objects, labels, scores


def test_transfer_frame_known_answers():
    objects, labels, scores = _toy()
    table = tr.transfer_frame(labels, objects, scores, {"m": 0.5}).set_index("affordance")
    # A: predicted a,a,b (2 TP, 1 FP): F1 0.8, accuracy 5/6; AUC: positives 0.9, 0.6 vs 0.7, 0.1, 0, 0.2 -> 7/8
    assert table.loc["A", "m_f1"] == pytest.approx(0.8)
    assert table.loc["A", "m_accuracy"] == pytest.approx(5 / 6)
    assert table.loc["A", "m_auc"] == pytest.approx(7 / 8)
    # B: 3 of 4 positives found, no false positive: F1 6/7
    assert table.loc["B", "m_f1"] == pytest.approx(6 / 7)
    assert table.loc["B", "positive_objects"] == 2 and table.loc["B", "prevalence"] == pytest.approx(2 / 3)
    assert table.loc["B", "always_positive_f1"] == pytest.approx(0.8)
    assert table.loc["average", "m_f1"] == pytest.approx((0.8 + 6 / 7) / 2)
    assert table.loc["average", "always_positive_f1"] == pytest.approx((2 * (1 / 3) / (4 / 3) + 0.8) / 2)


def test_transfer_cells_bold_the_best_f1():
    objects, labels, scores = _toy()
    scores = {"lmca": scores["m"], "knn": {a: 1.0 - s for a, s in scores["m"].items()}}
    table = tr.transfer_frame(labels, objects, scores, {"lmca": 0.5, "knn": 0.5})
    header, body = tr.transfer_cells(table, ["lmca", "knn"])
    assert header == ["Affordance (pos, neg captures)", "LMCA-R", "kNN", "Always positive", "Prevalence coin"]
    assert body[0][0].text == "A (2, 4)"
    assert body[0][1].text == "0.80 / 0.88 (83)" and body[0][1].bold
    assert not body[0][2].bold and body[0][3].text == "0.50 (33)"


def test_split_uncertainty_known_answers():
    objects, labels, _ = _toy()
    perfect, toy, miss = [1, 1, 0, 0, 0, 0], [0.9, 0.6, 0.7, 0.1, 0.0, 0.2], [1, 0, 0, 0, 0, 0]
    b_toy = [1, 1, 1, 0, 0, 0]
    by_split = {"lmca": {"A": {0: perfect, 1: toy, 2: miss}, "B": {s: b_toy for s in range(3)}},
                "knn": {"A": {s: miss for s in range(3)}, "B": {s: b_toy for s in range(3)}}}
    by_split = {m: {a: {s: np.array(v, float) for s, v in d.items()} for a, d in v.items()} for m, v in by_split.items()}
    thresholds = {"lmca": 0.5, "knn": 0.5, "svm": 0.0}
    per_split = tr.transfer_split_frame(labels, by_split, thresholds)
    lm_a = per_split[(per_split["method"] == "lmca") & (per_split["affordance"] == "A")]
    assert lm_a["split"].tolist() == [0, 1, 2]
    assert lm_a["f1"].tolist() == pytest.approx([1.0, 0.8, 2 / 3])  # TP 1, FN 1: 2/3
    assert lm_a["auc"].tolist() == pytest.approx([1.0, 7 / 8, 6 / 8])  # miss: 1 beats 4, 0 ties 4

    scores = {m: {a: np.mean(list(d.values()), axis=0) for a, d in v.items()} for m, v in by_split.items()}
    scores["svm"] = {a: s - 0.5 for a, s in scores["lmca"].items()}  # no split models: no SE, no test
    table = tr.transfer_frame(labels, objects, scores, thresholds)
    table = tr.add_split_uncertainty(table, per_split, ["lmca", "knn", "svm"], {"A": 0.5, "B": 0.5}, alpha=0.99)
    row = table.set_index("affordance")
    f1 = np.array([1.0, 0.8, 2 / 3])
    assert row.loc["A", "lmca_split_f1"] == pytest.approx(f1.mean())
    assert row.loc["A", "lmca_split_f1_se"] == pytest.approx(np.sqrt((1 / 3 + 0.5) * f1.var(ddof=1)))
    assert row.loc["B", "knn_split_f1_se"] == 0.0 and row.loc["B", "knn_split_f1"] == pytest.approx(6 / 7)
    expected = significance.corrected_resampled_ttest(f1, np.full(3, 2 / 3), 0.5)
    assert row.loc["A", "knn_lmca_minus_split_f1"] == pytest.approx((1 / 3 + 0.8 - 2 / 3) / 3)
    assert row.loc["A", "knn_vs_lmca_p"] == pytest.approx(expected.p_value) and 0 < expected.p_value < 0.99
    assert row.loc["A", "knn_vs_lmca_mark"] == LMCA_BETTER
    assert row.loc["B", "knn_vs_lmca_p"] == 1.0 and row.loc["B", "knn_vs_lmca_mark"] == ""  # identical splits
    # the average: each split's mean over A and B, then its mean and corrected SE over the splits
    split_means = (f1 + 6 / 7) / 2
    assert row.loc["average", "lmca_split_f1"] == pytest.approx(split_means.mean())
    assert row.loc["average", "lmca_split_f1_se"] == pytest.approx(np.sqrt((1 / 3 + 0.5) * split_means.var(ddof=1)))
    wilcoxon = significance.wilcoxon_signed_rank(row.loc[["A", "B"], "lmca_split_f1"], row.loc[["A", "B"], "knn_split_f1"])
    assert row.loc["average", "knn_vs_lmca_p"] == pytest.approx(wilcoxon.p_value)
    assert "svm_split_f1" not in table and "svm_vs_lmca_p" not in table
    # the headline, as before: the split-averaged score [0.97, 0.53, 0.23, 0.03, 0, 0.07] thresholded
    assert row.loc["A", "lmca_f1"] == 1.0 and row.loc["A", "lmca_auc"] == 1.0

    header, body = tr.transfer_cells(table, ["lmca", "knn", "svm"])
    se = row.loc["A", "lmca_split_f1_se"]
    assert body[0][1].text == f"1.00 / 1.00 (100) [{f1.mean():.2f}\u00b1{se:.2f}]" and body[0][1].mark == ""
    assert body[0][2].text.endswith("[0.67\u00b10.00]") and body[0][2].mark == LMCA_BETTER
    assert "[" not in body[0][3].text and body[0][3].mark == ""
    assert "\u00b1" in render_markdown(header, body) and "$\\pm$" in render_latex(header, body, "c", "t")


def test_per_object_frame_known_answers():
    objects, labels, scores = _toy()
    predicted = {"m": {a: s >= 0.5 for a, s in scores["m"].items()}}
    table = tr.per_object_frame(labels, objects, predicted).set_index("object")
    # a: A and B right on both captures -> F1 1; b: A wrong once (FP), B right once, missed once
    assert table.loc["a", "m_f1"] == 1.0 and table.loc["a", "positive_affordances"] == 2
    assert table.loc["b", "m_accuracy"] == pytest.approx(2 / 4)
    assert table.loc["b", "m_f1"] == pytest.approx(2 * 1 / (2 * 1 + 1 + 1))
    assert table.loc["c", "m_f1"] == 0.0 and table.loc["c", "m_accuracy"] == 1.0  # nothing to find, nothing claimed
    assert table.loc["average", "m_accuracy"] == pytest.approx((1 + 0.5 + 1) / 3)


def test_leave_one_object_out_known_answers():
    objects, labels, scores = _toy()
    scores = {"m": scores["m"], "partial": {"A": scores["m"]["A"]}}  # a method lacking an affordance
    table = tr.leave_one_object_out_frame(labels, objects, scores).set_index("left_out")
    assert list(table.index) == ["none", "a", "b", "c"]
    # none: A 7/8 and B 7/8 (as the transfer table says)
    assert table.loc["none", "m_auc"] == pytest.approx(7 / 8) and table.loc["none", "affordances"] == 2
    # a out: A loses its only positive object and drops; B: positives b (1, 0) vs c (0, 0) -> 3/4
    assert table.loc["a", "affordances"] == 1 and table.loc["a", "m_auc"] == pytest.approx(3 / 4)
    # b out: A a (0.9, 0.6) vs c (0, 0.2) -> 1; B a (1, 1) vs c (0, 0) -> 1
    assert table.loc["b", "m_auc"] == pytest.approx(1.0) and table.loc["b", "affordances"] == 2
    # c out: B has no negative left; A a (0.9, 0.6) vs b (0.7, 0.1) -> 3/4
    assert table.loc["c", "affordances"] == 1 and table.loc["c", "m_auc"] == pytest.approx(3 / 4)
    # a method without a scored affordance is n/a there, scored where it has them all
    assert np.isnan(table.loc["none", "partial_auc"]) and table.loc["c", "partial_auc"] == pytest.approx(3 / 4)


def test_leave_one_object_out_cells_give_each_methods_range():
    objects, labels, scores = _toy()
    table = tr.leave_one_object_out_frame(labels, objects, {"lmca": scores["m"]})
    header, body = tr.leave_one_object_out_cells(table, ["lmca"])
    assert header == ["Left out (affordances scored)", "LMCA-R"]
    assert [row[0].text for row in body] == ["**None** (the table) (2)", "a (1)", "b (2)", "c (1)",
                                             "**Range, one object left out**"]
    assert body[0][1].text == "0.875" and body[-1][1].text == "0.750-1.000"


def test_scored_affordances_need_both_classes_of_object():
    labels = {"all": np.array([1, 1], bool), "none": np.array([0, 0], bool), "one": np.array([1, 0], bool)}
    assert tr.scored_affordances(labels) == ["one"]


def test_grouped_folds_keep_objects_whole():
    domain = np.r_[np.zeros(12, int), np.ones(6, int)]
    groups = np.r_[np.repeat(list("abcdef"), 2), np.repeat(list("xyz"), 2)]
    fold = sg.grouped_folds(domain, groups, 3)
    for g in np.unique(groups):
        assert np.unique(fold[groups == g]).size == 1
    for f in range(3):
        assert set(domain[fold == f]) == {0, 1}


def test_domain_shift_finds_the_shifted_group():
    rng = np.random.default_rng(0)
    n = 60
    X_a, X_b = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
    X_b[:, 2:] += 3.0  # only the second group differs between the domains
    groups_a, groups_b = np.repeat(np.arange(20), 3), np.repeat(np.arange(20), 3) + 100
    shift = sg.domain_shift_frame(X_a, X_b, groups_a, groups_b, [("same", 0, 2), ("moved", 2, 4)], n_folds=5)
    auc = shift.set_index("group")["auc"]
    assert auc["moved"] > 0.95 and abs(auc["same"] - 0.5) < 0.15 and auc["all"] > 0.9
    assert list(shift["columns"]) == [2, 2, 4]
    again = sg.domain_shift_frame(X_a, X_b, groups_a, groups_b, [("same", 0, 2), ("moved", 2, 4)], n_folds=5)
    pd.testing.assert_frame_equal(shift, again)


def test_domain_shift_over_fold_layouts_reports_mean_and_highest():
    rng = np.random.default_rng(3)
    X_a, X_b = rng.normal(size=(60, 4)), rng.normal(size=(60, 4))
    X_b[:, 2:] += 0.6  # a small shift: each layout's AUC differs
    groups_a, groups_b = np.repeat(np.arange(20), 3), np.repeat(np.arange(10), 6) + 100
    spec = [("same", 0, 2), ("moved", 2, 4)]
    one = sg.domain_shift_frame(X_a, X_b, groups_a, groups_b, spec, n_folds=5)
    np.testing.assert_array_equal(one["auc"], one["auc_max"])  # one layout: its AUC is both
    many = sg.domain_shift_frame(X_a, X_b, groups_a, groups_b, spec, n_folds=5, n_layouts=6, seed=11)
    assert (many["auc_max"] >= many["auc"]).all() and (many["auc_max"] > many["auc"]).any()
    # every layout's AUC by hand: layout 0 is grouped_folds', then seeds 12..16
    X = np.vstack([X_a, X_b])
    domain = np.r_[np.zeros(60, bool), np.ones(60, bool)]
    groups = np.r_[groups_a.astype(str), groups_b.astype(str)]
    folds = [sg.grouped_folds(domain, groups, 5)] + [sg.grouped_folds(domain, groups, 5, 11 + k)
                                                      for k in range(1, 6)]
    moved = [sg.domain_shift_auc(X[:, 2:4], domain, f) for f in folds]
    row = many.set_index("group").loc["moved"]
    assert row["auc"] == pytest.approx(np.mean(moved)) and row["auc_max"] == pytest.approx(max(moved))
    assert one.set_index("group").loc["moved", "auc"] == pytest.approx(moved[0])
    pd.testing.assert_frame_equal(many, sg.domain_shift_frame(X_a, X_b, groups_a, groups_b, spec, n_folds=5,
                                                              n_layouts=6, seed=11))
    with pytest.raises(ValueError, match="at least one fold layout"):
        sg.domain_shift_frame(X_a, X_b, groups_a, groups_b, spec, n_layouts=0)


def test_shuffled_grouped_folds_keep_objects_whole_and_both_domains_in_every_fold():
    domain = np.r_[np.zeros(40, bool), np.ones(20, bool)]
    groups = np.r_[np.repeat(np.arange(20), 2), np.repeat(np.arange(10), 2) + 100].astype(str)
    a = sg.grouped_folds(domain, groups, 5, seed=1)
    for g in np.unique(groups):
        assert np.unique(a[groups == g]).size == 1
    for f in range(5):
        assert {True, False} <= set(domain[a == f])
        assert (domain[a == f]).sum() == 4 and (~domain[a == f]).sum() == 8  # 2 real and 4 synthetic objects
    np.testing.assert_array_equal(a, sg.grouped_folds(domain, groups, 5, seed=1))
    assert not np.array_equal(a, sg.grouped_folds(domain, groups, 5, seed=2))


def test_shared_groups_keep_the_groups_the_domains_share():
    shift = pd.DataFrame({"group": ["volume", "hog", "brightness", "all"], "columns": [1, 40, 11, 52],
                          "auc": [0.62, 0.95, 0.8, 0.99]})
    assert sg.shared_groups(shift, 0.8) == ["volume", "brightness"]  # at most the bound; "all" never counts
    assert sg.shared_groups(shift, 0.6) == []
    assert sg.shared_groups(shift, 1.0) == ["volume", "hog", "brightness"]
    # with several fold layouts a group is shared only if every layout's AUC is in bound
    shift["auc_max"] = [0.66, 0.97, 0.83, 0.99]
    assert sg.shared_groups(shift, 0.8) == ["volume"]
    assert sg.shared_groups(shift, 0.85) == ["volume", "brightness"]


def test_group_columns_mark_exactly_the_named_groups():
    from affordlearn.files import FeatureGroup

    groups = [FeatureGroup("volume", 0, 1, False), FeatureGroup("hog", 1, 5, False), FeatureGroup("fpfh", 5, 8, True)]
    np.testing.assert_array_equal(sg.group_columns(groups, ["volume", "fpfh"], 8),
                                  [True, False, False, False, False, True, True, True])
    assert not sg.group_columns(groups, [], 8).any()
    assert not sg.group_columns(groups, ["colour"], 8).any()  # a name no group has marks nothing
    assert sg.group_columns(groups, ["hog", "volume", "fpfh"], 8).all()




def test_pooled_by_object_gives_each_object_the_mean_of_its_views():
    long = pd.DataFrame({"capture": ["A1", "A2", "B1", "B2", "C1"] * 2,
                         "object": ["A", "A", "B", "B", "C"] * 2,
                         "affordance": ["hanging"] * 5 + ["stirring"] * 5, "method": "lmca",
                         "score": [0.9, 0.3, 0.2, 0.4, 0.7, 0.1, 0.2, 0.8, 0.6, 0.3],
                         "y_true": [1, 1, 0, 0, 1, 0, 0, 1, 1, 0]})
    labels, objects, scores = tr.pooled_by_object(long, {"lmca": 0.5})
    assert objects.tolist() == ["A", "B", "C"] and list(labels) == ["hanging", "stirring"]
    assert labels["hanging"].tolist() == [True, False, True] and labels["stirring"].tolist() == [False, True, False]
    assert scores["lmca"]["hanging"] == pytest.approx([0.6, 0.3, 0.7])
    assert scores["lmca"]["stirring"] == pytest.approx([0.15, 0.7, 0.3])
    table = tr.transfer_frame(labels, objects, scores, {"lmca": 0.5}).set_index("affordance")
    assert table.loc["hanging", "lmca_auc"] == 1.0 and table.loc["hanging", "lmca_f1"] == 1.0
    assert table.loc["stirring", "positives"] == 1 and table.loc["stirring", "lmca_auc"] == 1.0
