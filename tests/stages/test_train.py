from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import _evaluation_fakes as fakes  # noqa: E402

from affordlearn import artifacts  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.stages import _common, train  # noqa: E402
from tests.conftest import affordlearn  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def trained_all(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("outputs")
    fakes.make_features_artifact(outputs)
    art = train.run(fakes.compose("train", outputs, fakes.FAST))
    return outputs, art


def test_train_writes_the_contract_files(trained_all):
    _, art = trained_all
    for name in ("splits.npz", "results.csv", "predictions.csv", "models/stirring.npz", "models/pouring.npz",
                 "train.log", "manifest.json"):
        assert (art.path / name).is_file(), name
    n = fakes.N_OBJECTS * fakes.VIEWS
    with np.load(art.path / "models" / "stirring.npz", allow_pickle=False) as m:
        assert m["L"].shape == (3, 3, fakes.D)
        assert m["scaler_mean"].shape == m["scaler_scale"].shape == (3, fakes.D)
        assert m["c"].tolist() == [1.0, 1.0, 1.0]
        assert set(m["lam"].tolist()) <= {0.01, 0.3}
        assert m["cv_scores"].shape == (3, 1, 2)
        assert m["train"].shape == (3, n) and m["train"].dtype == bool
        # the scaler is the training split's, not the whole dataset's
        X, _, _, _ = fakes.dataset()
        assert np.allclose(m["scaler_mean"][0], X[m["train"][0]].mean(0))
        assert np.all(m["fold"][~m["train"]] == -1) and set(np.unique(m["fold"][m["train"]])) == set(range(5))
    with np.load(art.path / "splits.npz", allow_pickle=False) as sp:
        assert sp["train"].shape == (4, 3, n)
        assert sp["affordances"].tolist() == fakes.AFFORDANCES


def test_train_learns_the_planted_affordances(trained_all):
    _, art = trained_all
    results = pd.read_csv(art.path / "results.csv")
    ok = results[results["status"] == "ok"]
    assert set(ok["affordance"]) == {"stirring", "pouring"}
    assert ok.groupby("affordance")["f1"].mean().min() > 0.8
    assert ok["frac_nonzero"].between(0.0, 1.0).all() and (ok["frac_nonzero"] > 0).all()
    predictions = pd.read_csv(art.path / "predictions.csv")
    # per class: n - round(0.7 n) test captures; stirring 24/48 -> 7 + 14, pouring 36/36 -> 11 + 11
    assert len(predictions) == 3 * (7 + 14) + 3 * (11 + 11)
    # test F1 in results.csv is the F1 of predictions.csv
    stir0 = predictions[(predictions["affordance"] == "stirring") & (predictions["split"] == 0)]
    tp = int(((stir0.y_true == 1) & (stir0.y_pred == 1)).sum())
    f1 = 2 * tp / (2 * tp + int((stir0.y_true != stir0.y_pred).sum()))
    assert results.query("affordance == 'stirring' and split == 0")["f1"].iloc[0] == pytest.approx(f1, abs=1e-6)


def test_untrainable_affordances_are_rows_not_crashes(trained_all):
    _, art = trained_all
    results = pd.read_csv(art.path / "results.csv")
    assert set(results.loc[results.affordance == "spraying", "status"]) == {"not trainable: 2 positives"}
    assert set(results.loc[results.affordance == "eating_from", "status"]) == {"no positives"}
    assert not (art.path / "models" / "spraying.npz").exists()
    skipped = {s["item"]: s["reason"] for s in art.manifest["skipped"]["items"]}
    assert skipped == {"spraying": "not trainable: 2 positives", "eating_from": "no positives"}
    assert art.manifest["counts"]["fits"] == 6
    assert "lmca_cv_fits" in art.manifest["notes"]["timing_seconds"]


def test_one_affordance_alone_gives_the_same_splits_and_numbers(trained_all, tmp_path):
    outputs, art_all = trained_all
    art_one = train.run(fakes.compose("train", outputs, [*fakes.FAST, "+affordance=stirring"]))
    assert art_one.key != art_all.key
    assert art_one.config["affordances"] == ["stirring"]
    with np.load(art_one.path / "models/stirring.npz") as a, np.load(art_all.path / "models/stirring.npz") as b:
        assert np.array_equal(a["train"], b["train"])
        assert np.array_equal(a["L"], b["L"])
    one = pd.read_csv(art_one.path / "results.csv")
    allr = pd.read_csv(art_all.path / "results.csv").query("affordance == 'stirring'").reset_index(drop=True)
    pd.testing.assert_frame_equal(one, allr, check_dtype=False)


def test_group_by_object_keeps_views_together(tmp_path):
    fakes.make_features_artifact(tmp_path)
    art = train.run(fakes.compose("train", tmp_path, [*fakes.FAST, "+affordance=pouring", "split.group_by=object"]))
    _, _, _, labels = fakes.dataset()
    objects = labels["object"].to_numpy()
    with np.load(art.path / "models/pouring.npz") as m:
        for row, fold in zip(m["train"], m["fold"]):
            for obj in np.unique(objects):
                assert len(set(row[objects == obj])) == 1
                assert len(set(fold[objects == obj])) == 1
    results = pd.read_csv(art.path / "results.csv")
    # unseen objects are harder than unseen views of seen objects: only validity is asserted here
    assert (results["status"] == "ok").all() and results["f1"].between(0.0, 1.0).all()


def test_bad_inputs_are_one_line_errors(tmp_path):
    with pytest.raises(AffordlearnError, match="no complete features artifact"):
        train.run(fakes.compose("train", tmp_path, fakes.FAST))
    fakes.make_features_artifact(tmp_path)
    with pytest.raises(AffordlearnError, match=r"labels.csv: no affordance column 'tool'; the dataset has: stirring"):
        train.run(fakes.compose("train", tmp_path, [*fakes.FAST, "+affordance=tool"]))
    with pytest.raises(AffordlearnError, match="split.group_by=colour"):
        train.run(fakes.compose("train", tmp_path, [*fakes.FAST, "split.group_by=colour"]))


def test_unknown_affordance_lists_the_valid_ones():
    assert len(_common.valid_affordance_names()) == 23
    assert _common.check_affordance_overrides(["+affordance=stirring,pouring", "seed=3"]) is None
    problem = _common.check_affordance_overrides(["+affordance=stiring"])
    assert problem.startswith("unknown affordance 'stiring'; valid affordances: containing, cutting,")
    assert _common.check_affordance_overrides(["-m", "+affordance=pouring,mixing"]).startswith("unknown affordance 'mixing'")
    proc = affordlearn("train", "+affordance=stiring", cwd=REPO)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "valid affordances: containing" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("launcher, plugin", [("local", "hydra_plugins.hydra_submitit_launcher"),
                                              ("joblib", "hydra_plugins.hydra_joblib_launcher")])
def test_multirun_sweep_over_affordances(tmp_path, launcher, plugin):
    """`affordlearn train -m +affordance=stirring,pouring` through a launcher: one artifact per job."""
    pytest.importorskip(plugin, reason=f"the {launcher} launcher needs pip install affordlearn[local]")
    fakes.make_features_artifact(tmp_path)
    cmd = [sys.executable, "-m", "affordlearn", "train", "-m", "+affordance=stirring,pouring",
           f"hydra/launcher={launcher}", f"outputs_root={tmp_path}", "split.n_splits=2", "lmca.cs=[1.0]",
           "lmca.lams=[1.0,10.0]", "lmca.max_iter=60", "n_jobs=1"]
    if launcher == "joblib":
        cmd.append("hydra.launcher.n_jobs=2")
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    trained = {}
    for manifest in (tmp_path / "train").glob("*/manifest.json"):
        art = artifacts.load(tmp_path, "train", manifest.parent.name)
        trained[tuple(art.config["affordances"])] = art
    assert set(trained) == {("stirring",), ("pouring",)}
    for (affordance,), art in trained.items():
        results = pd.read_csv(art.path / "results.csv")
        assert list(results["affordance"].unique()) == [affordance] and len(results) == 2
        assert (art.path / ".hydra" / "overrides.yaml").read_text().count(f"+affordance={affordance}") == 1
    # the terminal says where each job logs and how it ended; no folder literally named %j is left
    lines = proc.stdout.splitlines()
    assert "affordlearn: sweep finished: 2 of 2 jobs ok" in "\n".join(lines), proc.stdout[-2000:]
    jobs = [line.strip() for line in lines if line.startswith("  #")]
    assert [j.split(":")[0] for j in jobs] == ["#0 +affordance=stirring", "#1 +affordance=pouring"]
    for job in jobs:
        assert ": ok in " in job and Path(job.rsplit("; log ", 1)[1]).is_file(), job
    if launcher == "local":
        assert all(j.rsplit("; log ", 1)[1].endswith("_log.out") for j in jobs)  # submitit's own log files
    assert not [p for p in tmp_path.rglob("*") if "%j" in p.name]


def test_unlabelled_features_are_a_one_line_error(tmp_path):
    """The latest features may be predict's, of unlabelled captures: say so, do not crash."""
    art = fakes.make_features_artifact(tmp_path)
    labels = pd.read_csv(art.path / "labels.csv")
    unlabelled = tmp_path / "unlabelled"
    unlabelled.mkdir()
    labels[["capture", "object"]].to_csv(unlabelled / "labels.csv", index=False)
    plain = {"outputs_root": str(tmp_path), "force": False, "on_error": "skip"}
    other = artifacts.produce(plain, "features", config={"fake": "unlabelled"}, inputs={},
                              build=lambda out: [(out.dir / f.name).write_bytes(f.read_bytes())
                                                 for f in (art.path / "features.npz", art.path / "groups.csv",
                                                           unlabelled / "labels.csv")])
    with pytest.raises(AffordlearnError, match="no affordance label columns to train on"):
        train.run(fakes.compose("train", tmp_path, [*fakes.FAST, f"inputs.features={other.key}"]))
