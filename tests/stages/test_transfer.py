"""The transfer stage on the fake features artifact: a trained model scored on fresh labelled views."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import _evaluation_fakes as fakes  # noqa: E402

from affordlearn import artifacts  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.evaluation.splits import plan_affordance  # noqa: E402
from affordlearn.stages import transfer  # noqa: E402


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
    from affordlearn.stages import extract

    monkeypatch.setattr(extract, "run", lambda cfg: calls.append(cfg) or real)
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
    for method in ("lmca", "knn", "svm", "cnn_svm", "lmca_invariant"):
        assert table.loc["average", f"{method}_auc"] > 0.85, method
        assert table.loc["average", f"{method}_f1"] > table.loc["average", "always_positive_f1"], method
    y = {"stirring": 8 / 24, "pouring": 12 / 24}
    for a, pi in y.items():
        assert table.loc[a, "prevalence"] == pytest.approx(pi)
        assert table.loc[a, "always_positive_f1"] == pytest.approx(2 * pi / (1 + pi))
    scores = pd.read_csv(result.path / "scores.csv")
    assert len(scores) == 5 * 2 * 48 and set(scores["method"]) == {"lmca", "knn", "svm", "cnn_svm", "lmca_invariant"}
    # the second draw shares every group: LMCA-R on the shared groups uses all columns
    assert result.manifest["notes"]["shared_groups"]["groups"] == ["volume", "shape_primitive", "hog"]
    lm = scores[scores["method"] == "lmca"]
    assert lm["score"].between(0, 1).all() and (lm["predicted"] == (lm["score"] >= 0.5)).all()
    # each split model scored alone: its mean over splits and standard error in the table, beside the headline
    splits = pd.read_csv(result.path / "transfer_splits.csv")
    n_splits = splits.groupby(["affordance", "method"])["split"].nunique()
    assert set(n_splits.index.get_level_values("method")) == {"lmca", "knn", "svm", "cnn_svm", "lmca_invariant"}
    assert n_splits.nunique() == 1 and n_splits.iloc[0] >= 2
    for method in ("lmca", "knn", "svm", "cnn_svm", "lmca_invariant"):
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
    for method in ("lmca", "knn", "svm", "cnn_svm", "lmca_invariant"):
        assert robust.loc["none", f"{method}_auc"] == pytest.approx(table.loc["average", f"{method}_auc"], abs=1e-5)
        assert robust[f"{method}_auc"].between(0, 1).all()
    assert (robust["affordances"] == 2).all()
    low, high = result.manifest["notes"]["leave_one_object_out"]["lmca"]
    assert low == pytest.approx(robust["lmca_auc"].iloc[1:].min(), abs=1e-4) and low <= high
    assert "Range, one object left out" in (result.path / "leave_one_object_out.md").read_text()
    shift = pd.read_csv(result.path / "domain_shift.csv")
    assert list(shift["group"]) == ["volume", "shape_primitive", "hog", "all"]
    assert shift["auc"].between(0, 1).all()
    for name in ("transfer.md", "transfer.tex", "per_object.md", "figures/transfer.png", "figures/domain_shift.png"):
        assert (result.path / name).is_file(), name
    assert "LMCA-R" in (result.path / "transfer.md").read_text()
    # the same inputs give the same bytes
    first = {name: (result.path / name).read_bytes() for name in ("scores.csv", "transfer.csv", "transfer_splits.csv",
                                                                  "domain_shift.csv", "leave_one_object_out.csv")}
    again = transfer.run(fakes.compose("transfer", outputs, [*overrides, "force=true"]))
    assert again.key == result.key
    assert {name: (again.path / name).read_bytes() for name in first} == first


def test_real_validated_lmca_never_chooses_on_the_objects_it_scores(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs)
    from affordlearn.stages import extract

    monkeypatch.setattr(extract, "run", lambda cfg: real)
    result = transfer.run(fakes.compose("transfer", outputs, [
        f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "evaluate.pca_max_components=2",
        "validation.folds=2"]))
    folds = pd.read_csv(result.path / "validation.csv")
    assert list(folds["fold"]) == [0, 1]
    scored = [set(s.split(";")) for s in folds["scored_objects"]]
    validated = [set(s.split(";")) for s in folds["validation_objects"]]
    assert scored[0] | scored[1] == {f"RealObj{i:02d}" for i in range(24)} and not scored[0] & scored[1]
    assert validated[0] == scored[1] and validated[1] == scored[0]  # strictly apart
    assert (folds["kept_columns"] >= 1).all() and folds["validation_auc"].between(0, 1).all()
    table = pd.read_csv(result.path / "transfer.csv").set_index("affordance")
    assert table.loc["average", "lmca_validated_auc"] > 0.85
    assert "LMCA-R, real-validated" in (result.path / "transfer.md").read_text()
    # the cached model scores are those of the run without validation
    plain = transfer.run(fakes.compose("transfer", outputs, [
        f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "evaluate.pca_max_components=2"]))
    assert plain.key != result.key
    assert pd.read_csv(plain.path / "transfer.csv")["lmca_auc"].tolist() == table["lmca_auc"].tolist()
    # the validated row casts its votes as every row does: a refitted model's plain share of 1/4 on
    # stirring (8 of 24 synthetic objects positive) is (1/4 / 24) / (1/4 / 24 + 3/4 / 48) = 0.4 balanced
    # (patched under lmca_refit_share, so the balancing under test is the one the refit applies)
    from affordlearn.evaluation import protocol
    monkeypatch.setattr(protocol, "knn_vote_share", lambda sqdist, y, k: np.full(sqdist.shape[0], 0.25))
    constant = transfer.run(fakes.compose("transfer", outputs, [
        f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "validation.folds=2", "baselines=[]",
        "shared_groups.max_shift_auc=null", "lmca_score=vote"]))
    frame = pd.read_csv(constant.path / "scores.csv")
    stirring = frame[(frame["method"] == "lmca_validated") & (frame["affordance"] == "stirring")]["score"]
    np.testing.assert_allclose(stirring.to_numpy(float), 0.4, rtol=1e-6)
    with pytest.raises(AffordlearnError, match="validation.folds"):
        transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}", f"captures={tmp_path}",
                                                         "validation.folds=30"]))


def test_cv_choice_on_the_grid_from_lam_max_is_a_fraction_of_each_split_s_lam_max():
    """Every split solves its own lambdas: the choice is counted as (c, fraction of that split's lam_max)."""
    lam_max = np.array([[100.0, 1000.0], [200.0, 2000.0], [400.0, 4000.0], [50.0, 500.0]])
    model = {"status": np.array(["ok", "ok", "ok", "failed"]), "cs": np.array([0.1, 1.0]),
             "c": np.array([0.1, 0.1, 1.0, 0.1]), "lam": np.array([1.0, 2.0, 40.0, 0.5]), "lam_max": lam_max}
    # fractions 0.01, 0.01 (at c = 0.1) and 0.01 (at c = 1): (0.1, 0.01) twice; the failed split is not counted
    assert transfer.cv_chosen_params(model) == (0.1, pytest.approx(0.01), True)
    assert transfer.choice_text((0.1, 0.01, True)) == "0.1,0.01*lam_max"
    fixed = dict(model, lam=np.array([30.0, 10.0, 30.0, 10.0]), lam_max=np.full((4, 2), np.nan))
    assert transfer.cv_chosen_params(fixed) == (0.1, 10.0, False)  # a fixed lmca.lams: the lambdas themselves
    assert transfer.choice_text((0.1, 10.0, False)) == "0.1,10"


def test_refit_share_resolves_a_fraction_of_lam_max_on_the_refit_data():
    from sklearn.preprocessing import StandardScaler

    from affordlearn.evaluation.protocol import lmca_refit_share
    from affordlearn.learn import lmca_lam_max

    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 8)) * np.arange(1, 9)
    y = (X[:, 0] + rng.normal(size=60) > 0).astype(bool)
    X_new = rng.normal(size=(10, 8)) * np.arange(1, 9)
    model = {"n_components": 2, "n_neighbors": 3, "max_iter": 60, "tol": 1e-5}
    lam_max = lmca_lam_max(StandardScaler().fit_transform(X), y.astype(int), c=0.1, n_components=2, n_neighbors=3)
    relative = lmca_refit_share(X, y, X_new, model, 0.1, 0.05, seed=0, score="soft", relative=True)
    absolute = lmca_refit_share(X, y, X_new, model, 0.1, 0.05 * lam_max, seed=0, score="soft")
    np.testing.assert_array_equal(relative, absolute)
    # a fraction taken as lambda itself is a far weaker penalty: another map, other scores
    assert not np.allclose(lmca_refit_share(X, y, X_new, model, 0.1, 0.05, seed=0, score="soft"), absolute)


def test_real_validated_lmca_on_a_model_trained_with_the_grid_from_lam_max(tmp_path_factory, tmp_path, monkeypatch):
    """train's default grid (lams=null): the validated row runs and chooses among the grid's fractions."""
    from affordlearn.stages import extract, train

    outputs = tmp_path_factory.mktemp("lam_max_grid")
    fakes.make_features_artifact(outputs)
    art = train.run(fakes.compose("train", outputs, ["split.n_splits=3", "lmca.cs=[1.0]", "lmca.lams=null",
                                                     "lmca.n_lams=3", "lmca.eps=0.01", "lmca.max_iter=60",
                                                     "n_jobs=1"]))
    real = _real_features(outputs)
    monkeypatch.setattr(extract, "run", lambda cfg: real)
    result = transfer.run(fakes.compose("transfer", outputs, [
        f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "validation.folds=2", "baselines=[]",
        "shared_groups.max_shift_auc=null"]))
    folds = pd.read_csv(result.path / "validation.csv")
    grid = {"cv"} | {f"1,{fraction:g}*lam_max" for fraction in (1.0, 0.1, 0.01)}
    assert set(folds["c_lam"]) <= grid
    table = pd.read_csv(result.path / "transfer.csv").set_index("affordance")
    assert table.loc["average", "lmca_validated_auc"] > 0.85


def test_shared_groups_leave_out_the_group_real_captures_shift(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs)
    hog = slice(4, fakes.D)  # the fakes' groups: volume 0, shape_primitive 1-3, hog 4-19
    with np.load(real.path / "features.npz") as npz:
        arrays = dict(npz)
    arrays["X"] = arrays["X"].copy()
    arrays["X"][:, hog] += 10.0  # the real captures' HoG differs by far more than its spread
    np.savez(real.path / "features.npz", **arrays)
    from affordlearn.stages import extract

    monkeypatch.setattr(extract, "run", lambda cfg: real)
    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "baselines=[]"]
    result = transfer.run(fakes.compose("transfer", outputs, base))
    shift = pd.read_csv(result.path / "domain_shift.csv").set_index("group")
    assert shift.loc["hog", "auc"] > 0.95 and shift.loc["volume", "auc"] < 0.8
    assert result.manifest["notes"]["shared_groups"]["groups"] == ["volume", "shape_primitive"]
    table = pd.read_csv(result.path / "transfer.csv").set_index("affordance")
    # no baselines asked for: LMCA-R and its shared-groups row only
    assert not any(c.startswith(("knn_", "svm_", "cnn_svm_")) for c in table.columns)
    assert table.loc["average", "lmca_invariant_auc"] > 0.85
    off = transfer.run(fakes.compose("transfer", outputs, [*base, "shared_groups.max_shift_auc=null"]))
    assert "lmca_invariant_auc" not in pd.read_csv(off.path / "transfer.csv").columns
    # plain votes (the paper's majority): another run, the same order of captures (the balanced share is a
    # monotone map of the plain one; its known answers are in tests/evaluation/test_protocol.py)
    balanced = transfer.run(fakes.compose("transfer", outputs, [*base, "lmca_score=vote"]))
    plain = transfer.run(fakes.compose("transfer", outputs, [*base, "lmca_score=vote", "vote=plain"]))
    assert len({plain.key, balanced.key, result.key}) == 3
    pd.testing.assert_series_equal(pd.read_csv(plain.path / "transfer.csv")["lmca_auc"],
                                   pd.read_csv(balanced.path / "transfer.csv")["lmca_auc"])
    # the soft vote (the default) scores the same split models on a continuous scale: far more distinct
    # values than a 3-NN vote share averaged over the splits can take, and at least as good a ranking here
    scores = {name: pd.read_csv(art_.path / "scores.csv").query("method == 'lmca'")["score"]
              for name, art_ in (("soft", result), ("vote", balanced))}
    assert scores["soft"].nunique() > 2 * scores["vote"].nunique()
    assert table.loc["average", "lmca_auc"] >= pd.read_csv(balanced.path / "transfer.csv").set_index(
        "affordance").loc["average", "lmca_auc"] - 0.02


def test_shared_groups_take_cnn_components_fitted_on_the_training_split(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs)
    from affordlearn.stages import extract

    monkeypatch.setattr(extract, "run", lambda cfg: real)
    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "baselines=[]"]
    with_cnn = transfer.run(fakes.compose("transfer", outputs, [*base, "shared_groups.cnn_components=4"]))
    without = transfer.run(fakes.compose("transfer", outputs, [*base, "shared_groups.cnn_components=0"]))
    assert with_cnn.manifest["notes"]["shared_groups"]["cnn_components"] == 4
    assert without.manifest["notes"]["shared_groups"]["cnn_components"] == 0
    a, b = (pd.read_csv(r.path / "scores.csv").query("method == 'lmca_invariant'")["score"].to_numpy()
            for r in (with_cnn, without))
    assert not np.allclose(a, b)  # the CNN columns entered the fit
    # the main LMCA-R row never sees them
    assert (pd.read_csv(with_cnn.path / "scores.csv").query("method == 'lmca'")["score"].to_numpy()
            == pd.read_csv(without.path / "scores.csv").query("method == 'lmca'")["score"].to_numpy()).all()
    assert pd.read_csv(with_cnn.path / "transfer.csv").set_index("affordance").loc["average", "lmca_invariant_auc"] > 0.85
    # pooled axes (fitted on the real captures' embeddings too) change the shared-groups row only
    pooled = transfer.run(fakes.compose("transfer", outputs, [*base, "shared_groups.cnn_components=4",
                                                              "shared_groups.cnn_axes=pooled"]))
    assert pooled.manifest["notes"]["shared_groups"]["cnn_axes"] == "pooled"
    assert with_cnn.manifest["notes"]["shared_groups"]["cnn_axes"] == "synthetic"
    c = pd.read_csv(pooled.path / "scores.csv")
    assert not np.allclose(c.query("method == 'lmca_invariant'")["score"].to_numpy(), a)
    assert (c.query("method == 'lmca'")["score"].to_numpy()
            == pd.read_csv(with_cnn.path / "scores.csv").query("method == 'lmca'")["score"].to_numpy()).all()


def test_align_moments_undoes_a_real_cameras_gain_and_offset_before_any_model(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    real = _real_features(outputs, tag="align")
    with np.load(real.path / "features.npz") as npz:
        arrays = dict(npz)
    with np.load(real.path / "cnn.npz") as npz:
        cnn = dict(npz)
    gain = np.linspace(0.5, 3.0, arrays["X"].shape[1])
    cnn_gain = np.linspace(3.0, 0.2, cnn["E"].shape[1])

    def build(out):  # a second real folder: the same captures seen by a camera with another gain and offset per column
        np.savez(out.dir / "features.npz", **{**arrays, "X": arrays["X"] * gain + 10.0})
        np.savez(out.dir / "cnn.npz", **{**cnn, "E": cnn["E"] * cnn_gain - 1.0})
        (out.dir / "labels.csv").write_bytes((real.path / "labels.csv").read_bytes())

    shifted = artifacts.produce({"outputs_root": str(outputs)}, "features", config={"real": "shifted"}, build=build)
    from affordlearn.stages import extract

    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "evaluate.pca_max_components=3"]
    runs = {}
    for name, folder in (("real", real), ("shifted", shifted)):
        monkeypatch.setattr(extract, "run", lambda cfg, folder=folder: folder)
        for align in ("none", "moments"):
            runs[name, align] = transfer.run(fakes.compose("transfer", outputs, [*base, f"align={align}"]))
    table = {k: pd.read_csv(r.path / "transfer.csv").set_index("affordance") for k, r in runs.items()}
    methods = ("lmca", "knn", "svm", "cnn_svm")
    # unaligned, the shifted camera throws the neighbour methods off (the standardised real captures land
    # far from every training capture) and moves every score; aligned, both folders give the same scores
    for method in ("lmca", "knn"):
        assert table["shifted", "none"].loc["average", f"{method}_auc"] < table["real", "none"].loc["average", f"{method}_auc"] - 0.1, method
    for method in methods:
        assert not np.allclose(table["shifted", "none"][f"{method}_auc"], table["real", "none"][f"{method}_auc"]), method
        np.testing.assert_allclose(table["shifted", "moments"][f"{method}_auc"], table["real", "moments"][f"{method}_auc"],
                                   atol=1e-6, err_msg=method)
    assert table["real", "moments"].loc["average", "lmca_auc"] > 0.85
    # the domain-shift diagnostic measures the folders as captured, aligned or not: for the shifted camera
    # every group shifts, so no group is shared and the shared-groups row is not run
    shift = {k: pd.read_csv(runs[k].path / "domain_shift.csv").set_index("group")["auc"] for k in runs}
    assert shift["shifted", "moments"].equals(shift["shifted", "none"]) and shift["shifted", "none"]["all"] > 0.95
    assert shift["real", "moments"].equals(shift["real", "none"])
    assert "lmca_invariant_auc" not in table["shifted", "moments"] and "lmca_invariant_auc" in table["real", "moments"]
    assert runs["real", "moments"].manifest["config"]["align"] == "moments"
    assert "align" not in runs["real", "none"].manifest["config"]
    assert runs["real", "moments"].manifest["notes"]["align"].startswith("moments: ")


def test_cnn_components_are_fitted_on_the_training_rows_only():
    rng = np.random.default_rng(0)
    X, X_new = rng.normal(size=(10, 3)), rng.normal(size=(4, 3))
    E, E_new = rng.normal(size=(10, 6)), rng.normal(size=(4, 6))
    train = np.arange(10) < 7
    A, A_new = transfer.with_cnn_components(X, X_new, E, E_new, train, 2)
    assert A.shape == (10, 5) and A_new.shape == (4, 5)
    np.testing.assert_array_equal(A[:, :3], X)
    # the new columns are centred on the training rows and uncorrelated there (principal components)
    Z = A[train, 3:]
    np.testing.assert_allclose(Z.mean(0), 0, atol=1e-12)
    np.testing.assert_allclose((Z.T @ Z)[0, 1], 0, atol=1e-10)
    # changing the rows outside train (or the new captures) never moves the axes
    E2 = E.copy()
    E2[~train] += 100.0
    B, _ = transfer.with_cnn_components(X, X_new, E2, E_new * 3, train, 2)
    np.testing.assert_allclose(B[train], A[train])
    same = transfer.with_cnn_components(X, X_new, None, None, train, 2)
    assert same[0] is X and same[1] is X_new


def test_pooled_cnn_axes_are_the_directions_either_domain_varies_along():
    rng = np.random.default_rng(1)
    X, X_new = rng.normal(size=(40, 2)), rng.normal(size=(30, 2))
    train = np.arange(40) < 30
    basis = np.eye(5)
    # synthetic captures vary along e0 (sd 3), real ones along e1 (sd 5) about another mean
    E = 2.0 + 3.0 * rng.normal(size=(40, 1)) * basis[0]
    E_new = -7.0 + 5.0 * rng.normal(size=(30, 1)) * basis[1]
    _, synthetic = transfer.with_cnn_components(X, X_new, E, E_new, train, 1)
    A, A_new = transfer.with_cnn_components(X, X_new, E, E_new, train, 1, axes="pooled")
    # the synthetic axis is e0, along which the real captures do not vary at all
    assert np.ptp(synthetic[:, 2]) < 1e-9
    # pooled, the first axis is e1 (the larger spread of the two domains'), each domain about its own mean
    np.testing.assert_allclose(np.abs(A_new[:, 2]), np.abs(E_new[:, 1] - E_new[:, 1].mean()), atol=1e-9)
    np.testing.assert_allclose(A[:, 2], 0.0, atol=1e-9)
    np.testing.assert_array_equal(A[:, :2], X)
    np.testing.assert_array_equal(A_new[:, :2], X_new)
    # with two axes both directions are kept, and the synthetic columns are centred on the training rows
    B, B_new = transfer.with_cnn_components(X, X_new, E, E_new, train, 2, axes="pooled")
    np.testing.assert_allclose(B[train, 2:].mean(0), 0.0, atol=1e-9)
    np.testing.assert_allclose(B_new[:, 2:].mean(0), 0.0, atol=1e-9)
    assert np.ptp(B[:, 2:], axis=0).max() > 1.0 and np.ptp(B_new[:, 2:], axis=0).max() > 1.0
    # a constant offset of either domain's embedding moves nothing; rows outside train never enter the axes
    E_off = E.copy()
    E_off[~train] += 50.0
    C, C_new = transfer.with_cnn_components(X, X_new, E_off + 4.0, E_new - 9.0, train, 2, axes="pooled")
    np.testing.assert_allclose(C[train], B[train], atol=1e-9)
    np.testing.assert_allclose(C_new, B_new, atol=1e-9)
    with pytest.raises(ValueError, match="axes must be one of synthetic, pooled"):
        transfer.with_cnn_components(X, X_new, E, E_new, train, 1, axes="real")


def test_transfer_bad_input(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    with pytest.raises(AffordlearnError, match="captures="):
        transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}"]))
    for bad, key in (("vote=majority", "vote="), ("baselines=[lda]", "baselines="),
                     ("shared_groups.max_shift_auc=2", "shared_groups.max_shift_auc"),
                     ("lmca_score=hard", "lmca_score="), ("shared_groups.cnn_components=-1", "cnn_components"),
                     ("shared_groups.cnn_components=two", "cnn_components"), ("align=coral", "align="),
                     ("shared_groups.cnn_axes=real", "shared_groups.cnn_axes")):
        with pytest.raises(AffordlearnError, match=key):
            transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}", f"captures={tmp_path}", bad]))
    unlabelled = _real_features(outputs, labelled=False)
    from affordlearn.stages import extract

    monkeypatch.setattr(extract, "run", lambda cfg: unlabelled)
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
    redrawn, untrainable = transfer.grouped_jobs(jobs, objects, "object", split_cfg, seed=0, n_neighbors=3)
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
    from affordlearn.stages import extract

    monkeypatch.setattr(extract, "run", lambda cfg: real)
    base = [f"inputs.train={art.key}", f"captures={tmp_path}", "n_jobs=1", "baselines=[]"]
    runs = {g: transfer.run(fakes.compose("transfer", outputs, [*base, f"shared_groups.group_by={g}"]))
            for g in ("object", "null")}
    assert runs["object"].manifest["notes"]["shared_groups"]["group_by"] == "object"
    assert runs["null"].manifest["notes"]["shared_groups"]["group_by"] is None
    scores = {g: pd.read_csv(r.path / "scores.csv") for g, r in runs.items()}
    invariant = {g: s.query("method == 'lmca_invariant'")["score"].to_numpy() for g, s in scores.items()}
    assert not np.allclose(invariant["object"], invariant["null"])  # other splits, other models
    # the main LMCA-R row is train's models either way
    np.testing.assert_array_equal(*(s.query("method == 'lmca'")["score"].to_numpy() for s in scores.values()))
    table = pd.read_csv(runs["object"].path / "transfer.csv").set_index("affordance")
    assert table.loc["average", "lmca_invariant_auc"] > 0.85
    with pytest.raises(AffordlearnError, match=r"labels.csv: shared_groups.group_by=shelf but the training captures "
                                               r"have no such column"):
        transfer.run(fakes.compose("transfer", outputs, [*base, "shared_groups.group_by=shelf"]))
