"""Per-object scores: the mean over an object's views, thresholded per method."""

import numpy as np
import pandas as pd
import pytest

from affordlearn.analysis.per_object import per_object_scores


def _views():
    rows = [
        # capture, object, affordance, method, score, predicted, y_true
        ("Mug001", "Mug", "drinking", "lmca", 0.9, True, 1),
        ("Mug002", "Mug", "drinking", "lmca", 0.3, False, 1),
        ("Mug003", "Mug", "drinking", "lmca", 0.6, True, 1),
        ("Mug001", "Mug", "cutting", "lmca", 0.1, False, 0),
        ("Mug002", "Mug", "cutting", "lmca", 0.2, False, 0),
        ("Mug003", "Mug", "cutting", "lmca", 0.0, False, 0),
        ("Knife001", "Knife", "drinking", "lmca", 0.4, False, 0),
        ("Knife001", "Knife", "cutting", "lmca", 0.8, True, 1),
        ("Mug001", "Mug", "drinking", "svm", -1.0, False, 1),
        ("Mug002", "Mug", "drinking", "svm", 2.0, True, 1),
    ]
    return pd.DataFrame(rows, columns=["capture", "object", "affordance", "method", "score", "predicted", "y_true"])


def test_each_object_gets_the_mean_of_its_views_and_its_methods_threshold():
    out = per_object_scores(_views(), {"lmca": 0.5, "svm": 0.0})
    assert list(out.columns) == ["object", "affordance", "method", "n_views", "score", "predicted", "y_true"]
    got = {(r.object, r.affordance, r.method): (r.n_views, r.score, r.predicted, r.y_true) for r in out.itertuples()}
    assert got.keys() == {("Mug", "drinking", "lmca"), ("Mug", "cutting", "lmca"), ("Knife", "drinking", "lmca"),
                          ("Knife", "cutting", "lmca"), ("Mug", "drinking", "svm")}
    n, score, predicted, y = got[("Mug", "drinking", "lmca")]
    assert (n, predicted, y) == (3, True, 1) and score == pytest.approx(0.6)  # (0.9 + 0.3 + 0.6) / 3
    n, score, predicted, y = got[("Mug", "cutting", "lmca")]
    assert (n, predicted, y) == (3, False, 0) and score == pytest.approx(0.1)
    assert got[("Knife", "cutting", "lmca")] == (1, 0.8, True, 1)
    n, score, predicted, _ = got[("Mug", "drinking", "svm")]
    assert (n, predicted) == (2, True) and score == pytest.approx(0.5)  # svm's own threshold, 0
    # One view predicted, the object not: the mean decides, not the views' votes.
    assert not per_object_scores(_views(), {"lmca": 0.61, "svm": 0.0}).iloc[0]["predicted"]


def test_a_mean_exactly_at_the_threshold_is_predicted_and_y_true_is_optional():
    views = _views().drop(columns=["y_true", "predicted"])
    out = per_object_scores(views, {"lmca": 0.6, "svm": 0.5})
    assert "y_true" not in out.columns
    row = out[(out.object == "Mug") & (out.affordance == "drinking") & (out.method == "lmca")].iloc[0]
    assert row["predicted"]  # mean 0.6 >= 0.6
    assert out["n_views"].sum() == len(views)


@pytest.mark.parametrize(
    "change, thresholds, message",
    [
        (lambda d: d.iloc[:0], {"lmca": 0.5, "svm": 0.0}, "no scores"),
        (lambda d: d.drop(columns=["object"]), {"lmca": 0.5, "svm": 0.0}, "lack column.*object"),
        (lambda d: d, {"lmca": 0.5}, "no threshold for method.*svm"),
        (lambda d: d.assign(score=np.where(d.index == 2, np.nan, d.score)), {"lmca": 0.5, "svm": 0.0}, "Mug003 / drinking / lmca is nan"),
        (lambda d: pd.concat([d, d.iloc[[0]]]), {"lmca": 0.5, "svm": 0.0}, "Mug001 is scored twice for drinking by lmca"),
        (lambda d: d.assign(y_true=np.where(d.index == 1, 0, d.y_true)), {"lmca": 0.5, "svm": 0.0}, "Mug has more than one y_true for drinking"),
    ],
)
def test_bad_tables_are_refused_with_a_reason(change, thresholds, message):
    with pytest.raises(ValueError, match=message):
        per_object_scores(change(_views()), thresholds)
