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


def _predict_artifact(pipeline, root: Path):
    """A predict artifact of two new objects (three views of one, one of the other), made with the
    fake train artifact: new colour images, masks and per-point codes whose FPFH codewords are
    flipped against the training captures' (codeword 0, rolling's, now on the lower half)."""
    from affordlearn import artifacts

    outputs, cfg = pipeline["outputs"], {"outputs_root": str(pipeline["outputs"])}
    dataset = root / "new_captures"
    new = [("Jar000", "Jar", 0), ("Jar001", "Jar", 1), ("Jar002", "Jar", 2), ("Top000", "Top", 4)]
    for capture, obj, _ in new:
        (dataset / obj).mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(dataset / obj / f"{capture}_rgb.png"), np.full((120, 160, 3), 90, np.uint8))

    def build_ingest(out):
        (out.dir / "dataset.json").write_text(f'{{"root": "{dataset}"}}')
        pd.DataFrame([{"capture": c, "object": o, "rgb": f"{o}/{c}_rgb.png", "depth": f"{o}/{c}_depth.png"}
                      for c, o, _ in new]).to_csv(out.dir / "index.csv", index=False)

    ingest = artifacts.produce(cfg, "ingest", config={"new": 1}, inputs={}, build=build_ingest)
    segment = artifacts.produce(cfg, "segment", config={"new": 1}, inputs={"ingest": ingest}, build=lambda out: None)

    def build_features(out):
        train_features = pipeline["features"]
        with np.load(train_features.file("features.npz")) as data:
            columns = data["columns"]
        np.savez(out.dir / "features.npz", X=np.zeros((len(new), columns.size)), captures=np.array([c for c, _, _ in new]),
                 columns=columns)
        (out.dir / "groups.csv").write_bytes(train_features.file("groups.csv").read_bytes())
        (out.dir / "intrinsics.json").write_bytes(train_features.file("intrinsics.json").read_bytes())
        pd.DataFrame({"capture": [c for c, _, _ in new], "object": [o for _, o, _ in new]}).to_csv(out.dir / "labels.csv", index=False)
        (out.dir / "codes").mkdir()
        for capture, _, index in new:
            xyz, pixel = fakes.object_points(index)
            if capture == "Jar001":  # the view of Jar with most points: a second grid below the first
                xyz = np.vstack([xyz, xyz + [0, 0.05, 0]]).astype(np.float32)
                pixel = np.vstack([pixel, pixel + [9, 0]]).astype(np.int32)
            codes = fakes.point_codes(pixel)
            codes["fpfh_r5cm"] = np.where(codes["fpfh_r5cm"] == 0, 5, 0).astype(np.int16)
            np.savez(out.dir / "codes" / f"{capture}.npz", pixel=pixel, xyz=xyz, **codes)

    features = artifacts.produce({**cfg, "purpose": "predict"}, "features", config={"new": 1}, inputs={"segment": segment},
                                 build=build_features)

    def build_predict(out):
        pd.DataFrame({"capture": [c for c, _, _ in new], "affordance": "rolling", "vote_share": 0.5}).to_csv(
            out.dir / "predictions.csv", index=False)

    return artifacts.produce(cfg, "predict", config={"new": 1}, inputs={"train": pipeline["train"], "features": features},
                             build=build_predict)


def test_a_predict_artifact_gets_maps_of_its_new_captures_with_its_models_transforms(pipeline, tmp_path):
    predicted = _predict_artifact(pipeline, tmp_path)
    art = project.run(fakes.compose("project", pipeline["outputs"], [f"inputs.predict={predicted.key}"]))
    inputs = art.manifest["inputs"]
    assert inputs["predict"]["key"] == predicted.key and inputs["train"]["key"] == pipeline["train"].key
    assert inputs["features"]["key"] == predicted.manifest["inputs"]["features"]["key"] != pipeline["features"].key
    rendered = pd.read_csv(art.file("rendered.csv"))
    # Every trained affordance on every new object, each object by its view with most points.
    assert set(rendered["affordance"]) == set(fakes.TRAINED)
    for affordance in fakes.TRAINED:
        assert rendered.loc[rendered["affordance"] == affordance, "capture"].tolist() == ["Jar001", "Top000"]
        assert art.file(f"maps/{affordance}/Jar001.png").stat().st_size > 100
    # The model's weights, the new captures' codes: rolling's codeword 0 now lies on the lower half.
    with np.load(art.file("importance/rolling/Top000.npz")) as data:
        importance = data["importance"]
    with np.load(Path(inputs["features"]["path"]) / "codes" / "Top000.npz") as data:
        lower = data["pixel"][:, 0] >= np.median(data["pixel"][:, 0])
    assert importance[lower].mean() > importance[~lower].mean() + 0.3
    # The point weights are the train artifact's: the same as project on the train artifact gives.
    on_train = project.run(fakes.compose("project", pipeline["outputs"], ["project.objects_per_affordance=1"]))
    assert art.file("point_weights.csv").read_bytes() == on_train.file("point_weights.csv").read_bytes()
    assert "not measured on a predict artifact" in art.manifest["notes"]["lift"] and not (art.path / "lift.csv").exists()
    assert art.key != on_train.key


def test_a_predict_artifact_and_another_train_artifact_are_refused(pipeline, tmp_path):
    from affordlearn.errors import AffordlearnError

    predicted = _predict_artifact(pipeline, tmp_path)
    with pytest.raises(AffordlearnError, match="mixed inputs"):
        project.run(fakes.compose("project", pipeline["outputs"], [f"inputs.predict={predicted.key}", "inputs.train=0123abcd"]))
    with pytest.raises(AffordlearnError, match="no complete predict artifact with key nope"):
        project.run(fakes.compose("project", pipeline["outputs"], ["inputs.predict=nope"]))
