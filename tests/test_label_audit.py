"""scripts/label_audit.py: a transfer table's mean AUC with some real labels changed (known answers)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "label_audit.py"
spec = importlib.util.spec_from_file_location("label_audit", SCRIPT)
label_audit = importlib.util.module_from_spec(spec)
spec.loader.exec_module(label_audit)


def toy_scores() -> pd.DataFrame:
    # hanging: A positive, B and C negative; C scores like a positive. stirring: only A positive.
    rows = []
    for obj, hanging, stirring, s_hang, s_stir in [("A", 1, 1, [0.9, 0.8], [0.7, 0.6]),
                                                   ("B", 0, 0, [0.3, 0.2], [0.1, 0.2]),
                                                   ("C", 0, 0, [0.85, 0.95], [0.4, 0.3])]:
        for k in range(2):
            rows.append({"capture": f"{obj}{k}", "object": obj, "affordance": "hanging", "method": "lmca",
                         "score": s_hang[k], "predicted": int(s_hang[k] >= 0.5), "y_true": hanging})
            rows.append({"capture": f"{obj}{k}", "object": obj, "affordance": "stirring", "method": "lmca",
                         "score": s_stir[k], "predicted": int(s_stir[k] >= 0.5), "y_true": stirring})
    return pd.DataFrame(rows)


def test_relabelling_one_object_changes_only_its_affordance():
    means, rows = label_audit.audit(toy_scores(), [("C", "hanging", 1)])
    # as labelled: 5 of the 8 positive-negative pairs of hanging are ordered right; stirring 1.0
    assert rows.loc[("as labelled", "hanging"), "lmca"] == pytest.approx(5 / 8)
    assert rows.loc[("changed", "hanging"), "lmca"] == pytest.approx(1.0)
    assert means.loc["lmca", "as labelled"] == pytest.approx((5 / 8 + 1.0) / 2)
    assert means.loc["lmca", "changed"] == pytest.approx(1.0)


def test_an_affordance_left_with_one_class_drops_out_of_the_mean():
    means, _ = label_audit.audit(toy_scores(), [("B", "stirring", 1), ("C", "stirring", 1)])
    assert means.loc["lmca", "changed"] == pytest.approx(5 / 8)  # stirring: all positive now


def test_bad_changes_and_files_are_one_line(tmp_path, capsys):
    with pytest.raises(ValueError, match="Object:affordance=0 or =1"):
        label_audit.parse_change("C:hanging=yes")
    with pytest.raises(ValueError, match="no object 'D'"):
        label_audit.audit(toy_scores(), [("D", "hanging", 1)])
    assert label_audit.main([str(tmp_path), "C:hanging=1"]) == 2
    assert "scores.csv: not found" in capsys.readouterr().err
    toy_scores().to_csv(tmp_path / "scores.csv", index=False)
    assert label_audit.main([str(tmp_path), "C:hanging=1"]) == 0
    out = capsys.readouterr().out
    assert "0.8125" in out and "1.0" in out
