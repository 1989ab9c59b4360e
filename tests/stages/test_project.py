"""`affordlearn project` on a small fake pipeline with known per-point codes."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

import _analysis_fakes as fakes  # noqa: E402

from affordlearn.stages import project  # noqa: E402


@pytest.fixture(scope="module")
def artifact(pipeline):
    return project.run(fakes.compose("project", pipeline["outputs"], ["project.objects_per_affordance=3"]))


def test_renders_three_positive_objects_per_affordance(artifact):
    rendered = pd.read_csv(artifact.file("rendered.csv"))
    labels = pd.read_csv(Path(artifact.manifest["inputs"]["features"]["path"]) / "labels.csv").set_index("capture")
    for affordance in fakes.TRAINED:
        caps = rendered.loc[rendered["affordance"] == affordance, "capture"].tolist()
        n_positive_objects = labels.loc[labels[affordance] == 1, "object"].nunique()
        assert len(caps) == min(3, n_positive_objects)
        assert labels.loc[caps, affordance].eq(1).all()
        assert labels.loc[caps, "object"].is_unique  # one capture per object
        for capture in caps:
            assert artifact.file(f"maps/{affordance}/{capture}.png").stat().st_size > 100
        assert artifact.file(f"figures/{affordance}.png")


def test_importance_in_unit_interval_with_known_peak(artifact):
    rendered = pd.read_csv(artifact.file("rendered.csv"))
    for affordance, capture in rendered.itertuples(index=False):
        with np.load(artifact.file(f"importance/{affordance}/{capture}.npz"), allow_pickle=False) as data:
            importance = data["importance"]
        assert importance.min() >= 0.0 and importance.max() == pytest.approx(1.0)
    # rolling weighs FPFH codeword 0 most; the upper half of the object holds codeword 0
    capture = rendered.loc[rendered["affordance"] == "rolling", "capture"].iloc[0]
    with np.load(artifact.file(f"importance/rolling/{capture}.npz")) as data:
        importance = data["importance"]
    with np.load(Path(artifact.manifest["inputs"]["features"]["path"]) / "codes" / f"{capture}.npz") as data:
        xyz = data["xyz"]  # importance follows the point order of the features artifact's codes
    upper = xyz[:, 1] < np.median(xyz[:, 1])
    assert importance[upper].mean() > importance[~upper].mean() + 0.3


def test_map_is_red_on_top_blue_below(artifact):
    rendered = pd.read_csv(artifact.file("rendered.csv"))
    capture = rendered.loc[rendered["affordance"] == "rolling", "capture"].iloc[0]
    image = cv2.imread(str(artifact.file(f"maps/rolling/{capture}.png")))[..., ::-1].astype(int)
    red = (image[..., 0] > 150) & (image[..., 2] < 100)
    blue = (image[..., 2] > 150) & (image[..., 0] < 150)
    assert red.sum() > 50 and blue.sum() > 50
    assert np.nonzero(red)[0].mean() < np.nonzero(blue)[0].mean()


def test_point_weights_sum_to_one(artifact):
    weights = pd.read_csv(artifact.file("point_weights.csv"))
    np.testing.assert_allclose(weights.groupby("affordance")["weight"].sum(), 1.0)
    assert set(weights["group"]) == {"intensity_grad1", "color_quantization", "fpfh_r5cm"}


def test_missing_colour_image_is_skipped(tmp_path):
    pipeline = fakes.make_pipeline(tmp_path)
    (tmp_path / "dataset" / "Knife" / "Knife000_rgb.png").unlink()
    (tmp_path / "dataset" / "Knife" / "Knife001_rgb.png").unlink()
    art = project.run(fakes.compose("project", pipeline["outputs"]))
    reasons = [s["item"] for s in art.manifest["skipped"]["items"]]
    assert any(r.startswith("tool/Knife") for r in reasons)
    assert (art.path / "maps" / "tool").is_dir()  # the other objects still render


def test_rerun_gives_identical_files(pipeline, artifact):
    again = project.run(fakes.compose("project", pipeline["outputs"], ["project.objects_per_affordance=3", "force=true"]))
    keep = lambda files: {k: v["sha256"] for k, v in files.items() if k.startswith(("maps/", "importance/", "figures/"))}  # noqa: E731
    assert keep(again.manifest["files"]) == keep(artifact.manifest["files"]) and keep(again.manifest["files"])


def test_on_error_fail_stops_at_a_missing_image(tmp_path):
    from affordlearn.errors import ItemError

    pipeline = fakes.make_pipeline(tmp_path)
    (tmp_path / "dataset" / "Ball" / "Ball000_rgb.png").unlink()
    (tmp_path / "dataset" / "Ball" / "Ball001_rgb.png").unlink()
    with pytest.raises(ItemError, match="Ball00"):
        project.run(fakes.compose("project", pipeline["outputs"], ["on_error=fail"]))
    assert not list((pipeline["outputs"] / "project").glob("[!.]*"))  # no artifact left behind


def test_lift_of_a_part_that_holds_the_weighted_codeword(pipeline):
    art = project.run(fakes.compose("project", pipeline["outputs"], [
        "project.objects_per_affordance=1", "project.lift_bootstrap=200",
        "~project.part_bound", "+project.part_bound={rolling:[handle],spraying:[handle]}"]))
    lift = pd.read_csv(art.file("lift.csv")).set_index("affordance")
    rolling = lift.loc["rolling"]
    # the handle (upper third) lies inside the upper half, where rolling's FPFH codeword 0 sits
    assert rolling["status"] == "ok" and rolling["point_share"] == pytest.approx(6 / 20)  # 6 of the 20 grid rows
    assert rolling["lift"] > 1.3 and rolling["lift_low"] > 1.0 and rolling["lift_low"] <= rolling["lift"] <= rolling["lift_high"]
    assert rolling["n_objects"] == 3  # Ball, Can, Cup are rolling's positive objects
    assert lift.loc["spraying", "status"] == "not trained"
    assert "Rolling | handle | 3 (" in art.file("lift.md").read_text()
    assert art.file("figures/lift.png").stat().st_size > 1000


def test_no_lift_without_part_labels(tmp_path):
    pipeline = fakes.make_pipeline(tmp_path, with_parts=False)
    art = project.run(fakes.compose("project", pipeline["outputs"], ["project.objects_per_affordance=1"]))
    assert not (art.path / "lift.csv").exists()
    assert "no synth part labels" in art.manifest["notes"]["lift"]
