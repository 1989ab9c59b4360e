"""Per object: the captures of one object (its views) scored together.

Affordances are labelled per object, so a person (and a table) asks what a method says about the
object, not about one view of it: the mean of its views' scores, predicted when that mean reaches
the method's threshold.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

KEYS = ["object", "affordance", "method"]


def per_object_scores(scores: pd.DataFrame, thresholds: dict[str, float]) -> pd.DataFrame:
    """One row per (object, affordance, method) from one row per (capture, affordance, method).

    Parameters
    ----------
    scores : DataFrame
        Columns capture, object, affordance, method, score (finite), optionally y_true (the
        object's label: one value per object and affordance); other columns (e.g. the views'
        ``predicted``) are ignored.
    thresholds : dict
        Method -> threshold; every method in ``scores`` needs one.

    Returns
    -------
    DataFrame
        object, affordance, method, n_views (captures), score (mean over the views), predicted
        (score >= the method's threshold) [, y_true], in the order the groups first appear.
    """
    missing = [c for c in ["capture", *KEYS, "score"] if c not in scores.columns]
    if missing:
        raise ValueError(f"scores lack column(s) {', '.join(missing)}")
    if scores.empty:
        raise ValueError("no scores: the table has no rows")
    values = pd.to_numeric(scores["score"], errors="coerce").to_numpy(dtype=float)
    if not np.isfinite(values).all():
        bad = scores.loc[~np.isfinite(values)].iloc[0]
        raise ValueError(f"score of {bad['capture']} / {bad['affordance']} / {bad['method']} is {bad['score']}: expected a finite number")
    unknown = sorted(set(scores["method"].astype(str)) - set(map(str, thresholds)))
    if unknown:
        raise ValueError(f"no threshold for method(s) {', '.join(unknown)}")
    repeated = scores.duplicated(["capture", "affordance", "method"])
    if repeated.any():
        bad = scores.loc[repeated].iloc[0]
        raise ValueError(f"capture {bad['capture']} is scored twice for {bad['affordance']} by {bad['method']}")
    table = scores.assign(score=values)
    grouped = table.groupby(KEYS, sort=False)
    out = grouped.agg(n_views=("capture", "size"), score=("score", "mean")).reset_index()
    out["predicted"] = out["score"] >= out["method"].astype(str).map({str(k): float(v) for k, v in thresholds.items()})
    if "y_true" in table.columns:
        labels = grouped["y_true"].agg(["nunique", "first"]).reset_index()
        if (labels["nunique"] > 1).any():
            bad = labels.loc[labels["nunique"] > 1].iloc[0]
            raise ValueError(f"object {bad['object']} has more than one y_true for {bad['affordance']}: labels are per object")
        out["y_true"] = labels["first"].to_numpy()
    return out
