"""How much a transfer table's mean AUC rests on particular labels of the real captures.

    python scripts/label_audit.py outputs/transfer/<key> Scraper:hanging=1 [Object:affordance=0|1 ...]

Reads the transfer artifact's ``scores.csv`` (every capture's score per method and affordance, and
the label it was scored against) and prints, per method, the mean ROC AUC over the affordances with
a positive and a negative capture, as labelled and with the given object labels changed, then the
changed affordances' AUCs. Nothing is refitted: the scores are the artifact's, only the answers
they are judged by change. It is for auditing a real dataset's labels against the labelling
convention (``../shared/data/AFFORDANCES.md``), never for choosing anything the table reports.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from affordlearn.evaluation.metrics import roc_auc


def parse_change(text: str) -> tuple[str, str, int]:
    """``"Object:affordance=1"`` -> (object, affordance, 1)."""
    try:
        where, value = text.rsplit("=", 1)
        obj, affordance = where.split(":", 1)
        label = int(value)
    except ValueError:
        raise ValueError(f"{text!r}: expected Object:affordance=0 or =1") from None
    if label not in (0, 1) or not obj or not affordance:
        raise ValueError(f"{text!r}: expected Object:affordance=0 or =1")
    return obj, affordance, label


def relabelled(scores: pd.DataFrame, changes: list[tuple[str, str, int]]) -> pd.DataFrame:
    """``scores`` with ``y_true`` set to each change's label on that object's captures of that affordance."""
    out = scores.copy()
    for obj, affordance, label in changes:
        if obj not in set(out["object"]):
            raise ValueError(f"no object {obj!r} in the scores (objects: {', '.join(sorted(set(out['object'])))})")
        if affordance not in set(out["affordance"]):
            raise ValueError(f"no affordance {affordance!r} in the scores")
        out.loc[(out["object"] == obj) & (out["affordance"] == affordance), "y_true"] = label
    return out


def auc_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Affordance x method ROC AUC, NaN where the affordance has one class only among the captures."""
    cells = {}
    for (method, affordance), rows in scores.groupby(["method", "affordance"], sort=True):
        cells.setdefault(method, {})[affordance] = roc_auc(rows["y_true"].to_numpy(), rows["score"].to_numpy())
    return pd.DataFrame(cells)


def audit(scores: pd.DataFrame, changes: list[tuple[str, str, int]]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(per-method mean AUC as labelled and as changed, the changed affordances' AUCs both ways)."""
    before, after = auc_table(scores), auc_table(relabelled(scores, changes))
    means = pd.DataFrame({"as labelled": before.mean(skipna=True), "changed": after.mean(skipna=True)})
    touched = sorted({a for _, a, _ in changes})
    rows = pd.concat({"as labelled": before.loc[touched], "changed": after.loc[touched]})
    return means, rows


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    path = Path(argv[0]) / "scores.csv"
    try:
        if not path.is_file():
            raise ValueError(f"{path}: not found (a transfer artifact's folder holds scores.csv)")
        scores = pd.read_csv(path, keep_default_na=False, na_values=["nan"])
        missing = {"object", "affordance", "method", "score", "y_true"} - set(scores.columns)
        if missing:
            raise ValueError(f"{path}: no column {', '.join(sorted(missing))}")
        changes = [parse_change(a) for a in argv[1:]]
        means, rows = audit(scores, changes)
    except ValueError as err:
        print(f"label_audit: error: {err}", file=sys.stderr)
        return 2
    print(f"Mean ROC AUC over the affordances with both classes, {path.parent.name}, changes: "
          + ", ".join(argv[1:]))
    print(means.round(4).to_string())
    print()
    print(rows.round(3).to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
