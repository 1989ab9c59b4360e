"""The transfer stage on the fake features artifact: a trained model scored on fresh labelled views."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import _evaluation_fakes as fakes  # noqa: E402

from affordlearn import artifacts  # noqa: E402
from affordlearn.config_check import ConfigError, check_config  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.evaluation.metrics import roc_auc  # noqa: E402
from affordlearn.evaluation.splits import plan_affordance  # noqa: E402
from affordlearn.stages import transfer  # noqa: E402
from affordlearn.evaluation.shared_groups import grouped_jobs  # noqa: E402


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("outputs")
    return (outputs, *fakes.make_trained(outputs))


def _real_features(outputs: Path, labelled: bool = True, tag: str = "x") -> artifacts.Artifact:
    """A second draw of the fake dataset (new objects, new noise) standing for labelled real captures
    (``tag``: another artifact of the same draw, which no other test changes)."""
    X, E, captures, labels = fakes.dataset(seed=7)
    keep = np.array([c.endswith("001") or c.endswith("002") for c in captures])
    names = np.array([f"Real{c}" for c in captures[keep]])
    with np.load(next(outputs.glob("features/*/features.npz"))) as npz:
        columns = npz["columns"]
    table = labels[keep].assign(capture=names, object=[f"Real{o}" for o in labels["object"][keep]])
    if not labelled:
        table = table[["capture", "object"]]

    def build(out):
        np.savez(out.dir / "features.npz", X=X[keep], captures=names, columns=columns)
        np.savez(out.dir / "cnn.npz", E=E[keep], captures=names)
        table.to_csv(out.dir / "labels.csv", index=False)

    return artifacts.produce({"outputs_root": str(outputs)}, "features", config={"real": labelled, "purpose": tag},
                             build=build)


def test_transfer_scores_every_method_on_the_real_captures(trained, tmp_path, monkeypatch):
    outputs, features, art = trained
    real = _real_features(outputs)
    calls = []
    from affordlearn import pipeline

    monkeypatch.setattr(pipeline, "extract", lambda cfg: calls.append(cfg) or real)
    captures = tmp_path / "captures"
    captures.mkdir()
    overrides = [f"inputs.train={art.key}", f"captures={captures}", "n_jobs=1", "evaluate.pca_max_components=3"]
    result = transfer.run(fakes.compose("transfer", outputs, overrides))
    assert calls[0].features.reuse_models_from == features.key and calls[0].purpose == "predict"
    table = pd.read_csv(result.path / "transfer.csv").set_index("affordance")
    # stirring and pouring have positive and negative real objects; spraying has one positive
    # object too (Obj05) but its model never trained; eating_from has no positive at all.
    assert list(table.index) == ["stirring", "pouring", "average"]
    skipped = {s["item"]: s["reason"] for s in result.manifest["skipped"]["items"]}
    assert set(skipped) == {"spraying", "eating_from"} and skipped["spraying"].startswith("no model")
    # the fake signal carries to the second draw: every method ranks the real captures well
    transfer_methods = ("lmca", "knn", "svm", "cnn_svm", "lmca_shared")
    for method in transfer_methods:
        assert table.loc["average", f"{method}_auc"] > 0.85, method
        assert table.loc["average", f"{method}_f1"] > table.loc["average", "always_positive_f1"], method
    y = {"stirring": 8 / 24, "pouring": 12 / 24}
    for a, pi in y.items():
        assert table.loc[a, "prevalence"] == pytest.approx(pi)
        assert table.loc[a, "always_positive_f1"] == pytest.approx(2 * pi / (1 + pi))
    scores = pd.read_csv(result.path / "scores.csv")
    assert len(scores) == 5 * 2 * 48 and set(scores["method"]) == {"lmca", "knn", "svm", "cnn_svm", "lmca_shared"}
    # the second draw shares every group: LMCA-R on the shared groups uses all columns
    assert result.manifest["notes"]["lmca_shared"]["groups"] == ["volume", "shape_primitive", "hog"]
    lm = scores[scores["method"] == "lmca"]
    assert lm["score"].between(0, 1).all() and (lm["predicted"] == (lm["score"] >= 0.5)).all()
    # each split model scored alone: its mean over splits and standard error in the table, beside the headline
    splits = pd.read_csv(result.path / "transfer_splits.csv")
    n_splits = splits.groupby(["affordance", "method"])["split"].nunique()
    assert set(n_splits.index.get_level_values("method")) == {"lmca", "knn", "svm", "cnn_svm", "lmca_shared"}
    assert n_splits.nunique() == 1 and n_splits.iloc[0] >= 2
    for method in ("lmca", "knn", "svm", "cnn_svm", "lmca_shared"):
        own = splits[splits["method"] == method].groupby("affordance")["f1"].mean()
        assert table.loc[["stirring", "pouring"], f"{method}_split_f1"].tolist() == pytest.approx(
            own[["stirring", "pouring"]].tolist(), abs=1e-5)
        assert (table[f"{method}_split_f1_se"] >= 0).all()
    assert table.loc["stirring", "knn_vs_lmca_p"] >= 0 and "\u00b1" in (result.path / "transfer.md").read_text()
    per_object = pd.read_csv(result.path / "per_object.csv")
    assert len(per_object) == 24 + 1 and (per_object["captures"].dropna() == 2).all()
    # one real object left out in turn: the first row is the table's own mean AUC, one row per object
    robust = pd.read_csv(result.path / "leave_one_object_out.csv").set_index("left_out")
    assert list(robust.index) == ["none", *sorted(per_object["object"].iloc[:-1])]
    for method in ("lmca", "knn", "svm", "cnn_svm", "lmca_shared"):
        assert robust.loc["none", f"{method}_auc"] == pytest.approx(table.loc["average", f"{method}_auc"], abs=1e-5)
        assert robust[f"{method}_auc"].between(0, 1).all()
    assert (robust["affordances"] == 2).all()
    low, high = result.manifest["notes"]["leave_one_object_out"]["lmca"]
    assert low == pytest.approx(robust["lmca_auc"].iloc[1:].min(), abs=1e-4) and low <= high
    assert "Range, one object left out" in (result.path / "leave_one_object_out.md").read_text()
    # each real object judged by all its views: per object, the mean of its captures' scores, ranked and
    # thresholded as the captures are (known answer from scores.csv)
    by_object = pd.read_csv(result.path / "transfer_objects.csv").set_index("affordance")
    assert list(by_object.index) == ["stirring", "pouring", "average"]
    assert by_object.loc["stirring", "positives"] + by_object.loc["stirring", "negatives"] == 24
    for method in transfer_methods:
        for affordance in ("stirring", "pouring"):
            rows = scores[(scores["method"] == method) & (scores["affordance"] == affordance)]
            pooled = rows.groupby("object").agg(score=("score", "mean"), y=("y_true", "first"))
            if method == "knn":  # its vote shares take a few values: objects tie, and scores.csv's 6 digits
                continue         # break float-level ties differently than the stage's exact means did
            assert by_object.loc[affordance, f"{method}_auc"] == pytest.approx(
                roc_auc(pooled["y"].to_numpy(bool), pooled["score"].to_numpy()), abs=1e-5), (method, affordance)
        assert result.manifest["notes"]["average_per_object"][method]["auc"] == pytest.approx(
            by_object.loc["average", f"{method}_auc"], abs=1e-4)
    assert "Affordance (pos, neg objects)" in (result.path / "transfer_objects.md").read_text()
    shift = pd.read_csv(result.path / "domain_shift.csv")
    assert list(shift["group"]) == ["volume", "shape_primitive", "hog", "all"]
    assert shift["auc"].between(0, 1).all()
    for name in ("transfer.md", "per_object.md", "figures/transfer.png", "figures/domain_shift.png"):
        assert (result.path / name).is_file(), name
    assert "LMCA-R" in (result.path / "transfer.md").read_text()
    # no evaluate artifact of this train artifact: the baselines were fitted here, through the registry
    assert result.manifest["notes"]["fitted_knn"].startswith("fitted here")
    # the same inputs give the same bytes
    first = {name: (result.path / name).read_bytes() for name in ("scores.csv", "transfer.csv", "transfer_splits.csv",
                                                                  "domain_shift.csv", "leave_one_object_out.csv",
                                                                  "transfer_objects.csv")}
    again = transfer.run(fakes.compose("transfer", outputs, [*overrides, "force=true"]))
    assert again.key == result.key
    assert {name: (again.path / name).read_bytes() for name in first} == first


def test_shared_groups_leave_out_the_group_real_captures_shift(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs)
    hog = slice(4, fakes.D)  # the fakes' groups: volume 0, shape_primitive 1-3, hog 4-19
    with np.load(real.path / "features.npz") as npz:
        arrays = dict(npz)
    arrays["X"] = arrays["X"].copy()
    arrays["X"][:, hog] += 10.0  # the real captures' HoG differs by far more than its spread
    np.savez(real.path / "features.npz", **arrays)
    from affordlearn import pipeline

    monkeypatch.setattr(pipeline, "extract", lambda cfg: real)
    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "methods=[lmca,lmca_shared]"]
    result = transfer.run(fakes.compose("transfer", outputs, base))
    shift = pd.read_csv(result.path / "domain_shift.csv").set_index("group")
    assert shift.loc["hog", "auc"] > 0.95 and shift.loc["volume", "auc"] < 0.8
    assert result.manifest["notes"]["lmca_shared"]["groups"] == ["volume", "shape_primitive"]
    table = pd.read_csv(result.path / "transfer.csv").set_index("affordance")
    # no baselines asked for: LMCA-R and its shared-groups row only
    assert not any(c.startswith(("knn_", "svm_", "cnn_svm_")) for c in table.columns)
    assert table.loc["average", "lmca_shared_auc"] > 0.85
    off = transfer.run(fakes.compose("transfer", outputs, [*base[:-1], "methods=[lmca]"]))
    assert "lmca_shared_auc" not in pd.read_csv(off.path / "transfer.csv").columns
    # the domain-shift diagnostic is written either way: it describes the batch
    assert (off.path / "domain_shift.csv").read_bytes() == (result.path / "domain_shift.csv").read_bytes()


def test_shared_groups_take_cnn_components_fitted_on_the_training_split(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs)
    from affordlearn import pipeline

    monkeypatch.setattr(pipeline, "extract", lambda cfg: real)
    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "methods=[lmca,lmca_shared]"]
    with_cnn = transfer.run(fakes.compose("transfer", outputs, [*base, "lmca_shared.cnn_components=4"]))
    without = transfer.run(fakes.compose("transfer", outputs, [*base, "lmca_shared.cnn_components=0"]))
    assert with_cnn.manifest["notes"]["lmca_shared"]["cnn_components"] == 4
    assert without.manifest["notes"]["lmca_shared"]["cnn_components"] == 0
    a, b = (pd.read_csv(r.path / "scores.csv").query("method == 'lmca_shared'")["score"].to_numpy()
            for r in (with_cnn, without))
    assert not np.allclose(a, b)  # the CNN columns entered the fit
    # the main LMCA-R row never sees them
    assert (pd.read_csv(with_cnn.path / "scores.csv").query("method == 'lmca'")["score"].to_numpy()
            == pd.read_csv(without.path / "scores.csv").query("method == 'lmca'")["score"].to_numpy()).all()
    assert pd.read_csv(with_cnn.path / "transfer.csv").set_index("affordance").loc["average", "lmca_shared_auc"] > 0.85


def test_transfer_bad_input(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    with pytest.raises(AffordlearnError, match="captures="):
        transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}"]))
    with pytest.raises(AffordlearnError, match="methods: unknown method lda"):
        transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}", f"captures={tmp_path}",
                                                         "methods=[lmca,lda]"]))
    for bad, key in (("methods=[lda]", "methods"), ("lmca_shared.max_shift_auc=2", "lmca_shared.max_shift_auc"),
                     ("lmca_shared.cnn_components=-1", "cnn_components"), ("lmca_shared.shift_folds=1", "shift_folds")):
        with pytest.raises(ConfigError, match=key):
            check_config(fakes.compose("transfer", outputs, [f"inputs.train={art.key}", f"captures={tmp_path}", bad]))
    unlabelled = _real_features(outputs, labelled=False)
    from affordlearn import pipeline

    monkeypatch.setattr(pipeline, "extract", lambda cfg: unlabelled)
    with pytest.raises(AffordlearnError, match="no affordance labels"):
        transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}", f"captures={tmp_path}"]))


def test_grouped_jobs_keep_every_object_on_one_side_with_trains_seeds():
    objects = np.repeat([f"O{i:02d}" for i in range(20)], 4)  # 20 objects, 4 views each
    y = np.isin(objects, [f"O{i:02d}" for i in range(0, 20, 2)])  # 10 positive objects
    single = objects == "O01"  # an affordance only one object has cannot keep it on both sides
    split_cfg = {"n_splits": 5, "train_fraction": 0.7, "cv_folds": 3, "group_by": None}
    plan = plan_affordance(y, "pouring", seed=0, split_cfg=split_cfg, n_neighbors=3, groups=None)
    jobs = [{"affordance": a, "split": s, "y": labels, "train": plan["train"][s], "fold": plan["fold"][s],
             "seed": int(plan["seeds"][s])} for a, labels in (("pouring", y), ("stirring", single)) for s in range(5)]
    # train's own capture-level plan splits an object's views
    assert any(len(set(jobs[0]["train"][objects == o])) == 2 for o in np.unique(objects))
    redrawn, untrainable = grouped_jobs(jobs, objects, "object", split_cfg, seed=0, n_neighbors=3)
    assert untrainable == {"stirring": "not trainable: 1 positive object"}
    assert [j["split"] for j in redrawn] == list(range(5)) and {j["affordance"] for j in redrawn} == {"pouring"}
    for job, mine in zip(redrawn, jobs):
        assert job["seed"] == mine["seed"] and job["y"] is mine["y"]
        for o in np.unique(objects):
            views = objects == o
            assert len(set(job["train"][views])) == 1 and len(set(job["fold"][views])) == 1
        assert (job["fold"][~job["train"]] == -1).all() and set(job["fold"][job["train"]]) == {0, 1, 2}
        # 7 of the 10 objects of each class train
        assert np.unique(objects[job["train"] & y]).size == 7 and np.unique(objects[job["train"] & ~y]).size == 7
    # exactly train's plan with split.group_by=object
    grouped = plan_affordance(y, "pouring", seed=0, split_cfg={**split_cfg, "group_by": "object"},
                                       n_neighbors=3, groups=objects)
    np.testing.assert_array_equal(np.stack([j["train"] for j in redrawn]), grouped["train"])
    np.testing.assert_array_equal(np.stack([j["fold"] for j in redrawn]), grouped["fold"])


def test_shared_groups_group_by_object_redraws_the_rows_splits(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs)
    from affordlearn import pipeline

    monkeypatch.setattr(pipeline, "extract", lambda cfg: real)
    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "methods=[lmca,lmca_shared]"]
    runs = {g: transfer.run(fakes.compose("transfer", outputs, [*base, f"lmca_shared.group_by={g}"]))
            for g in ("object", "null")}
    assert runs["object"].manifest["notes"]["lmca_shared"]["group_by"] == "object"
    assert runs["null"].manifest["notes"]["lmca_shared"]["group_by"] is None
    scores = {g: pd.read_csv(r.path / "scores.csv") for g, r in runs.items()}
    invariant = {g: s.query("method == 'lmca_shared'")["score"].to_numpy() for g, s in scores.items()}
    assert not np.allclose(invariant["object"], invariant["null"])  # other splits, other models
    # the main LMCA-R row is train's models either way
    np.testing.assert_array_equal(*(s.query("method == 'lmca'")["score"].to_numpy() for s in scores.values()))
    table = pd.read_csv(runs["object"].path / "transfer.csv").set_index("affordance")
    assert table.loc["average", "lmca_shared_auc"] > 0.85
    with pytest.raises(AffordlearnError, match=r"labels.csv: lmca_shared.group_by=shelf but the training captures "
                                               r"have no such column"):
        transfer.run(fakes.compose("transfer", outputs, [*base, "lmca_shared.group_by=shelf"]))


def test_transfer_scores_the_baselines_evaluate_fitted(trained, tmp_path, monkeypatch):
    """Each (baseline, split) is fitted once: with an evaluate artifact of the train artifact, transfer
    scores its fitted states, and they give exactly the scores of fitting the same splits here."""
    from affordlearn import pipeline
    from affordlearn.stages import evaluate

    outputs, _, art = trained
    real = _real_features(outputs, tag="evaluated")
    monkeypatch.setattr(pipeline, "extract", lambda cfg: real)
    overrides = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "evaluate.pca_max_components=3",
                 "methods=[knn,svm,cnn_svm]"]
    here = transfer.run(fakes.compose("transfer", outputs, overrides))
    evaluated = evaluate.run(fakes.compose("evaluate", outputs, [f"inputs.train={art.key}", "n_jobs=1",
                                                                 "evaluate.pca_max_components=3"]))
    reused = transfer.run(fakes.compose("transfer", outputs, overrides))
    assert reused.manifest["notes"]["fitted_svm"] == f"evaluate {evaluated.key}"
    assert reused.manifest["inputs"]["evaluate"]["key"] == evaluated.key and "evaluate" not in here.manifest["inputs"]
    for name in ("scores.csv", "transfer.csv", "transfer_splits.csv"):
        assert (reused.path / name).read_bytes() == (here.path / name).read_bytes(), name
    # an evaluate artifact with other baseline settings is not used: its models are not these
    other = transfer.run(fakes.compose("transfer", outputs, [*overrides[:-2], "evaluate.pca_max_components=2",
                                                             "methods=[svm]"]))
    assert other.manifest["notes"]["fitted_svm"].startswith("fitted here")


def test_a_model_named_on_its_own_training_captures_is_refused_before_any_extraction(tmp_path, monkeypatch):
    # `transfer inputs.train=<a model of folder A> captures=A` would score the model on the captures it
    # was trained on and call it "synthetic to real": one line instead, and extract never runs
    from affordlearn import pipeline

    folder = tmp_path / "my-captures"
    folder.mkdir()
    cfg = {"outputs_root": str(tmp_path / "outputs")}
    ingest = artifacts.produce(cfg, "ingest", config={"captures": str(folder)},
                               build=lambda out: (out.dir / "dataset.json").write_text('{"root": "%s"}' % folder))
    features = artifacts.produce(cfg, "features", config={}, inputs={"ingest": ingest}, build=lambda out: None)
    train = artifacts.produce(cfg, "train", config={}, inputs={"features": features},
                              build=lambda out: None)
    monkeypatch.setattr(pipeline, "extract", lambda cfg: pytest.fail("extract ran"))
    with pytest.raises(AffordlearnError, match=f"captures={folder}: train artifact {train.key} was trained on "
                                               "these captures"):
        transfer.run(fakes.compose("transfer", tmp_path / "outputs", [f"inputs.train={train.key}",
                                                                      f"captures={folder}"]))
