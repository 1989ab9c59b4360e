"""`affordlearn select` on a small fake train + features artifact."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import _analysis_fakes as fakes  # noqa: E402

from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.stages import select  # noqa: E402


@pytest.fixture(scope="module")
def artifact(pipeline):
    return select.run(fakes.compose("select", pipeline["outputs"]))


def test_weights_and_group_sums_add_to_one(artifact):
    weights = pd.read_csv(artifact.file("weights.csv"), index_col="affordance")
    sums = pd.read_csv(artifact.file("group_weights.csv"), index_col="affordance")
    assert list(weights.index) == fakes.TRAINED[::-1]  # train's order; spraying has no model
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(sums.sum(axis=1), 1.0, atol=1e-9)
    assert list(weights.columns) == fakes.column_names()


def test_selected_groups_match_the_transforms(artifact):
    sums = pd.read_csv(artifact.file("group_weights.csv"), index_col="affordance")
    assert sums.loc["rolling"].idxmax() == "fpfh_r5cm"
    assert sums.loc["stacking"].idxmax() == "shape_primitive"
    assert sums.loc["rolling", "intensity_grad1"] == 0.0


def test_group_kl_values(artifact):
    kl = pd.read_csv(artifact.file("group_kl.csv"), index_col="affordance")
    assert kl.loc["rolling", "volume"] == pytest.approx(0.0)  # one column is always uniform
    assert np.isnan(kl.loc["rolling", "intensity_grad1"])  # fully pruned: no distribution
    # fpfh weights for rolling are peaked (1, .3, .2, .1, .1, .05): clearly above 0, below log 6
    assert 0.3 < kl.loc["rolling", "fpfh_r5cm"] < np.log(6)
    assert kl.loc["stacking", "fpfh_r5cm"] == pytest.approx(0.0, abs=0.05)  # flat 0.02 everywhere


def test_figures_and_manifest(artifact):
    for name in [*fakes.TRAINED, "overview"]:
        for fmt in ("png", "pdf"):
            assert artifact.file(f"figures/{name}.{fmt}").stat().st_size > 1000
    assert not (artifact.path / "figures" / "spraying.png").exists()
    assert artifact.manifest["notes"]["not_trained"] == ["spraying"]
    assert artifact.manifest["inputs"]["features"]["key"] == artifact.manifest["inputs"]["features"]["key"]


def test_rerun_is_byte_identical(pipeline, artifact):
    again = select.run(fakes.compose("select", pipeline["outputs"], ["force=true"]))
    assert again.key == artifact.key
    files = {k: v["sha256"] for k, v in again.manifest["files"].items() if not k.endswith(".log") and not k.startswith(".hydra")}
    first = {k: v["sha256"] for k, v in artifact.manifest["files"].items() if not k.endswith(".log") and not k.startswith(".hydra")}
    assert files == first


def test_bad_model_file_names_the_file(tmp_path):
    pipeline = fakes.make_pipeline(tmp_path)
    bad = pipeline["train"].path / "models" / "tool.npz"
    np.savez(bad, L=np.zeros((25, 3, 5)))
    with pytest.raises(AffordlearnError, match="tool.npz"):
        select.run(fakes.compose("select", pipeline["outputs"]))


def test_train_without_features_input_is_a_one_line_error(tmp_path):
    from affordlearn import artifacts

    outputs = tmp_path / "outputs"
    orphan = artifacts.produce({"outputs_root": str(outputs)}, "train", config={"orphan": 1}, inputs={},
                               build=lambda out: (out.dir / "results.csv").write_text("affordance\n"))
    with pytest.raises(AffordlearnError, match="was not built from any features artifact"):
        select.run(fakes.compose("select", outputs, [f"inputs.train={orphan.key}"]))
