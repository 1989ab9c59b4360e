"""`affordlearn project` on a small fake pipeline with known per-point codes."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import _analysis_fakes as fakes  # noqa: E402

from affordlearn.stages import project  # noqa: E402


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    return fakes.make_pipeline(tmp_path_factory.mktemp("project"))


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
