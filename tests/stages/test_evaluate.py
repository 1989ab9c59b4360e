from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import _evaluation_fakes as fakes  # noqa: E402

from affordlearn import artifacts, files  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.stages import evaluate, train  # noqa: E402

TABLES = [f"{name}.{ext}" for name in ("table1", "paper_comparison", "ablation") for ext in ("csv", "md", "tex")]


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("outputs")
    fakes.make_features_artifact(outputs, with_cnn=True)
    trained = train.run(fakes.compose("train", outputs, fakes.FAST))
    cfg = fakes.compose("evaluate", outputs, ["n_jobs=1", "ablation=true", "evaluate.ablation_dims=[1,3]"])
    return outputs, trained, evaluate.run(cfg), cfg


def test_evaluate_writes_every_table_in_three_formats(evaluated):
    _, _, art, _ = evaluated
    for name in TABLES + ["per_split.csv", "ablation_per_split.csv"]:
        assert (art.path / name).is_file(), name
    md = (art.path / "table1.md").read_text().splitlines()
    assert md[0] == "| Affordance (pos, neg) | kNN | LMCA-R | SVM | CNN-SVM |"
    assert md[2].startswith("| Stirring (24, 48) | ")
    assert md[4] == "| Spraying (3, 69) | not trainable: 2 positives |  |  |  |"
    assert md[5] == "| Eating From (0, 72) | no positives |  |  |  |"
    assert md[6].startswith("| **Average** |") and md[6].count("**") >= 4  # the name and a best method
    tex = (art.path / "table1.tex").read_text()
    assert "\\multicolumn{4}{l}{no positives}" in tex and "\\textbf{" in tex


def test_table1_numbers_are_the_means_over_splits(evaluated):
    _, trained, art, _ = evaluated
    table = pd.read_csv(art.path / "table1.csv").set_index("affordance")
    results = pd.read_csv(trained.path / "results.csv")
    lmca = results[results.status == "ok"].groupby("affordance")[["f1", "accuracy", "frac_nonzero"]].mean()
    for aff in ("stirring", "pouring"):
        assert table.loc[aff, "lmca_f1"] == pytest.approx(lmca.loc[aff, "f1"], abs=1e-5)
        assert table.loc[aff, "lmca_accuracy"] == pytest.approx(100 * lmca.loc[aff, "accuracy"], abs=1e-4)
        assert table.loc[aff, "lmca_kept_percent"] == pytest.approx(100 * lmca.loc[aff, "frac_nonzero"], abs=1e-4)
        for method in ("knn", "svm", "cnn_svm"):
            assert 0.6 < table.loc[aff, f"{method}_f1"] <= 1.0  # the planted signal is found by every method
    assert table.loc["average", "svm_f1"] == pytest.approx(table.loc[["stirring", "pouring"], "svm_f1"].mean())
    per_split = pd.read_csv(art.path / "per_split.csv")
    assert len(per_split) == 2 * 3 * 4  # 2 trainable affordances x 3 splits x 4 methods
    assert per_split.loc[per_split.method != "lmca", "p"].between(0, 20).all()


def test_baselines_use_exactly_the_trained_splits(evaluated):
    from affordlearn.evaluation.methods import fit_baseline

    _, trained, art, cfg = evaluated
    X, _, _, labels = fakes.dataset()
    params = dict(cfg.evaluate)
    with np.load(trained.path / "models/pouring.npz") as m:
        state, res = fit_baseline("svm", X, labels["pouring"].to_numpy(), m["train"][1], m["fold"][1], params)
    row = pd.read_csv(art.path / "per_split.csv").query("affordance == 'pouring' and split == 1 and method == 'svm'")
    assert row["f1"].iloc[0] == pytest.approx(res["scores"]["f1"], abs=1e-6)
    assert int(row["p"].iloc[0]) == res["p"]
    # the fitted state evaluate wrote is that fit: the same arrays, byte for byte
    written = files.read_fitted(art, "svm", "pouring")[1]
    assert set(written) == set(state)
    for name, value in state.items():
        np.testing.assert_array_equal(written[name], value, err_msg=name)


def test_fitted_baselines_score_as_the_split_s_own_predictions(evaluated):
    """The SVMs' written states, scored on each split's test captures, find the planted signal
    (their exact agreement with the grid's calls: tests/evaluation/test_methods.py)."""
    from affordlearn.evaluation.methods import score

    _, trained, art, _ = evaluated
    X, E, _, _ = fakes.dataset()
    predictions = pd.read_csv(trained.path / "predictions.csv")
    with np.load(trained.path / "models/stirring.npz") as m:
        train_masks = m["train"]
    for method, rows in (("svm", X), ("cnn_svm", E)):
        states = files.read_fitted(art, method, "stirring")
        assert sorted(states) == [0, 1, 2]
        for split, state in states.items():
            test = ~train_masks[split]
            called = score(method, state, rows[test], rows[test]) >= 0.0
            y = predictions.query("affordance == 'stirring' and split == @split")["y_true"].to_numpy().astype(bool)
            assert called.shape == y.shape and np.mean(called == y) > 0.8, (method, split)


def test_ablation_at_the_trained_dimension_reproduces_table1(evaluated):
    _, _, art, _ = evaluated
    ablation = pd.read_csv(art.path / "ablation.csv").set_index("d")
    table = pd.read_csv(art.path / "table1.csv").set_index("affordance")
    assert list(ablation.index) == [1, 3]
    assert ablation.loc[3, "mean_f1"] == pytest.approx(table.loc["average", "lmca_f1"], abs=1e-5)
    assert ablation.loc[3, "delta_f1_vs_d3"] == 0.0


def test_paper_comparison_sets_our_averages_beside_the_published_ones(evaluated):
    _, _, art, _ = evaluated
    comp = pd.read_csv(art.path / "paper_comparison.csv").set_index("method")
    table = pd.read_csv(art.path / "table1.csv").set_index("affordance")
    assert comp.loc["LMCA-R", "paper_f1"] == 0.70 and comp.loc["CNN-SVM", "paper_accuracy"] == 87.34
    assert comp.loc["kNN", "ours_f1"] == pytest.approx(table.loc["average", "knn_f1"], abs=1e-5)
    assert (comp["n_affordances"] == 2).all()


def test_same_config_twice_gives_identical_tables(evaluated):
    outputs, _, art, cfg = evaluated
    before = {name: artifacts.sha256_file(art.path / name) for name in TABLES + ["per_split.csv"]}
    cfg.force = True
    again = evaluate.run(cfg)
    assert again.key == art.key
    after = {name: artifacts.sha256_file(again.path / name) for name in TABLES + ["per_split.csv"]}
    assert before == after


def test_without_a_cnn_model_the_column_says_so(tmp_path):
    fakes.make_features_artifact(tmp_path, with_cnn=False)
    train.run(fakes.compose("train", tmp_path, [*fakes.FAST, "+affordance=stirring", "split.n_splits=2"]))
    art = evaluate.run(fakes.compose("evaluate", tmp_path, ["n_jobs=1"]))
    md = (art.path / "table1.md").read_text().splitlines()
    assert md[2].endswith("| not run |") and md[-1].endswith("| not run: no CNN model |")
    assert not (art.path / "ablation.md").exists()
    comp = (art.path / "paper_comparison.md").read_text()
    assert "| CNN-SVM | not run: no CNN model |" in comp
    assert art.manifest["notes"]["cnn_svm"] == "not run: no CNN model"


def test_evaluate_needs_a_train_artifact(tmp_path):
    with pytest.raises(AffordlearnError, match="no complete train artifact"):
        evaluate.run(fakes.compose("evaluate", tmp_path))
