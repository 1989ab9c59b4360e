"""`affordlearn associate` on a small fake train + features artifact."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import _analysis_fakes as fakes  # noqa: E402

from affordlearn.config_check import preflight  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.stages import associate  # noqa: E402


@pytest.fixture(scope="module")
def artifact(pipeline):
    return associate.run(fakes.compose("associate", pipeline["outputs"]))


def test_kl_matrix_is_asymmetric_with_zero_diagonal(artifact):
    kl = pd.read_csv(artifact.file("kl.csv"), index_col="affordance")
    assert list(kl.index) == list(kl.columns) == fakes.TRAINED[::-1]
    matrix = kl.to_numpy()
    np.testing.assert_array_equal(np.diag(matrix), 0.0)
    off = ~np.eye(len(matrix), dtype=bool)
    assert (matrix[off] > 0).all()
    assert np.abs(matrix - matrix.T).max() > 1e-3 * matrix[off].max()


def test_table2_pairs_affordances_with_the_same_profile(artifact):
    table = pd.read_csv(artifact.file("table2.csv")).set_index("affordance")
    assert table.loc["rolling", "nearest_1"] == "tool"
    assert table.loc["tool", "nearest_1"] == "rolling"
    assert table.loc["stacking", "nearest_1"] == "stirring"
    assert table.loc["stirring", "nearest_1"] == "stacking"
    assert (table["kl_1"] <= table["kl_2"]).all() and (table["kl_2"] <= table["kl_3"]).all()
    # the paper lists tool's three nearest as handle grasping, scraping, stirring
    assert table.loc["tool", "paper_1"] == "handle_grasping"
    md = artifact.file("table2.md").read_text()
    assert "| **Rolling** | Tool (" in md
    tex = artifact.file("table2.tex").read_text()
    assert r"\begin{tabular}" in tex and r"\textbf{Rolling} & Tool" in tex
    assert artifact.file("kl_heatmap.png").stat().st_size > 1000


def test_manifest_names_the_estimator(artifact):
    assert artifact.manifest["notes"]["estimator"].startswith("oas:")
    assert artifact.manifest["notes"]["not_trained"] == ["spraying"]
    fits = pd.read_csv(artifact.file("gaussians.csv"))
    assert ((fits["shrinkage"] > 0) & (fits["shrinkage"] <= 1)).all()
    assert (fits["n_samples"] == fakes.N_SPLITS).all()


def test_ledoit_wolf_gives_the_same_nearest(pipeline, artifact):
    other = associate.run(fakes.compose("associate", pipeline["outputs"], ["associate.estimator=ledoit_wolf"]))
    assert other.key != artifact.key
    a = pd.read_csv(artifact.file("table2.csv"))["nearest_1"].tolist()
    b = pd.read_csv(other.file("table2.csv"))["nearest_1"].tolist()
    assert a == b


def test_unknown_estimator_is_a_one_line_error(pipeline):
    assert preflight("associate", ["associate.estimator=sample"]) == (
        "associate.estimator=sample: must be one of oas, ledoit_wolf")


def test_too_few_affordances(pipeline):
    with pytest.raises(AffordlearnError, match="Table 2 needs at least"):
        associate.run(fakes.compose("associate", pipeline["outputs"], ["associate.k_nearest=4"]))


def test_symmetric_kl_option_and_the_robustness_table(pipeline, artifact):
    other = associate.run(fakes.compose("associate", pipeline["outputs"], ["associate.divergence=symmetric_kl"]))
    kl = pd.read_csv(artifact.file("kl.csv"), index_col="affordance").to_numpy()
    sym = pd.read_csv(other.file("kl.csv"), index_col="affordance").to_numpy()
    np.testing.assert_allclose(sym, (kl + kl.T) / 2)
    # the profiles pair up either way
    table = pd.read_csv(other.file("table2.csv")).set_index("affordance")
    assert table.loc["rolling", "nearest_1"] == "tool" and table.loc["stacking", "nearest_1"] == "stirring"
    assert other.manifest["notes"]["divergence"].startswith("symmetric_kl:")
    robust = pd.read_csv(artifact.file("divergences.csv")).set_index("divergence")
    assert list(robust.index) == ["kl", "symmetric_kl"]
    assert (robust["rows_listing_spraying"] == 0).all()  # spraying has no model here
    assert (robust["claimed_total"] == 0).all()  # none of the singled-out rows was trained
    assert "| kl | " in artifact.file("divergences.md").read_text()
    assert preflight("associate", ["associate.divergence=js"]) == "associate.divergence=js: must be one of kl, symmetric_kl"
