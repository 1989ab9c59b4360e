from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

import _evaluation_fakes as fakes  # noqa: E402

from affordlearn import artifacts, files  # noqa: E402
from affordlearn.errors import AffordlearnError  # noqa: E402
from affordlearn.evaluation import methods as mt  # noqa: E402
from affordlearn.stages import predict  # noqa: E402
from affordlearn.pipeline import extract_config  # noqa: E402
from affordlearn.stages._new_captures import MODEL_ARRAYS  # noqa: E402


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("outputs")
    return (outputs, *fakes.make_trained(outputs))


def _new_features(outputs: Path, objects: list[int]) -> artifacts.Artifact:
    """Fresh views (new noise) of known objects, as extract would write them."""
    X, _, captures, labels = fakes.dataset()
    rng = np.random.default_rng(42)
    rows = [i for i, obj in enumerate(labels["object"]) if int(obj[3:]) in objects and captures[i].endswith("001")]
    X_new = X[rows] + 0.1 * rng.normal(size=(len(rows), X.shape[1]))
    names = np.array([f"New{int(labels['object'][i][3:]):02d}" for i in rows])
    with np.load(next(outputs.glob("features/*/features.npz"))) as npz:
        columns = npz["columns"]

    def build(out):
        np.savez(out.dir / "features.npz", X=X_new, captures=names, columns=columns)
        pd.DataFrame({"capture": names, "object": names}).to_csv(out.dir / "labels.csv", index=False)

    return artifacts.produce({"outputs_root": str(outputs)}, "features", config={"new": objects}, build=build)


def test_predict_scores_with_every_split(trained, tmp_path, monkeypatch):
    outputs, features, art = trained
    new_objects = [0, 1, 2, 6]  # 0, 6: stirring and pouring; 1: neither; 2: pouring only
    new = _new_features(outputs, new_objects)
    calls = []

    def fake_extract(cfg):
        calls.append(cfg)
        return new

    from affordlearn import pipeline
    monkeypatch.setattr(pipeline, "extract", fake_extract)
    captures = tmp_path / "captures"
    captures.mkdir()
    result = predict.run(fakes.compose("predict", outputs, [f"model={art.key}", f"captures={captures}", "method=lmca"]))
    # extract was asked to reuse the model's codebooks and material model, without labels
    assert calls[0].features.reuse_models_from == features.key
    assert calls[0].ingest.require_labels is False
    assert calls[0].purpose == "predict"  # its artifacts never become the "latest" features
    assert calls[0].captures == str(captures.resolve())

    written = json.loads((result.path / "predictions.json").read_text())
    assert written["method"] == "lmca" and written["threshold"] == 0.5
    per_capture = written["captures"]
    assert per_capture["New00"]["affordances"] == ["stirring", "pouring"]
    assert per_capture["New01"]["affordances"] == []
    assert per_capture["New02"]["affordances"] == ["pouring"]
    assert per_capture["New06"]["affordances"] == ["stirring", "pouring"]
    long = pd.read_csv(result.path / "predictions.csv")
    assert set(long["affordance"]) == {"stirring", "pouring"} and set(long["method"]) == {"lmca"}
    assert (long["n_models"] == 3).all() and long["score"].between(0, 1).all()
    assert (long["predicted"] == (long["score"] >= 0.5)).all()
    skipped = {s["item"] for s in result.manifest["skipped"]["items"]}
    assert skipped == {"spraying", "eating_from"}
    wide = pd.read_csv(result.path / "affordances.csv").set_index("capture")
    assert wide.loc["New02", "predicted"] == "pouring"

    # a train artifact folder works as model= too and lands on the same artifact
    again = predict.run(fakes.compose("predict", outputs, [f"model={art.path}", f"captures={captures}", "method=lmca"]))
    assert again.key == result.key

    # the score is the mean over the trained splits of each split model's soft vote (evaluation/methods.py)
    X_train, _, _, _ = files.load_features(features)
    X_new, _, _ = files.read_feature_matrix(new)
    model = files.read_model(art, "stirring", MODEL_ARRAYS)
    trained_splits = [s for s, status in enumerate(model["status"]) if str(status) == "ok"]
    assert len(trained_splits) == 3
    expected = np.mean([mt.score("lmca", mt.lmca_state(X_train, model, s), X_new, None) for s in trained_splits], axis=0)
    got = long[long["affordance"] == "stirring"]["score"].to_numpy(float)
    np.testing.assert_allclose(got, expected, rtol=1e-5)


@pytest.mark.parametrize("method", ["lmca", "knn", "svm", "cnn_svm", "lmca_shared"])
def test_predict_on_labelled_captures_gives_the_transfer_rows_scores(trained, tmp_path, monkeypatch, method):
    """transfer is predict scored against labels: predict method=<id> on the same captures gives every
    capture exactly the score of that method's transfer row (and the same calls)."""
    from test_transfer import _real_features

    from affordlearn import pipeline
    from affordlearn.stages import transfer

    outputs, _, art = trained
    real = _real_features(outputs, tag="predict-equals-transfer")
    monkeypatch.setattr(pipeline, "extract", lambda cfg: real)
    common = [f"captures={tmp_path}", "n_jobs=1", "evaluate.pca_max_components=3"]
    table = transfer.run(fakes.compose("transfer", outputs, [f"inputs.train={art.key}", *common]))
    row = pd.read_csv(table.path / "scores.csv").query("method == @method")
    assert len(row) == 2 * 48  # stirring and pouring, the scored affordances
    predicted = predict.run(fakes.compose("predict", outputs, [f"model={art.key}", f"method={method}", *common]))
    got = pd.read_csv(predicted.path / "predictions.csv")
    merged = row.merge(got, on=["capture", "affordance"], suffixes=("_transfer", "_predict"), validate="1:1")
    assert len(merged) == len(row)
    np.testing.assert_array_equal(merged["score_transfer"], merged["score_predict"])
    np.testing.assert_array_equal(merged["predicted_transfer"], merged["predicted_predict"])
    if method == "lmca_shared":  # its groups are label-free, chosen against the batch itself
        note = predicted.manifest["notes"]["lmca_shared"]
        assert note["chosen_against"].startswith("the batch itself") and note["groups"] == table.manifest["notes"][
            "lmca_shared"]["groups"]


def test_predict_bad_input(trained, tmp_path):
    outputs, _, art = trained
    with pytest.raises(AffordlearnError, match="captures="):
        predict.run(fakes.compose("predict", outputs, [f"model={art.key}"]))
    with pytest.raises(AffordlearnError, match="no complete train artifact with key nope"):
        predict.run(fakes.compose("predict", outputs, ["model=nope", f"captures={tmp_path}"]))
    with pytest.raises(AffordlearnError, match="not a complete train artifact"):
        predict.run(fakes.compose("predict", outputs, [f"model={tmp_path}", f"captures={tmp_path}"]))


def test_predict_lmca_shared_needs_a_batch(trained, tmp_path, monkeypatch):
    outputs, _, art = trained
    one = _new_features(outputs, [3])
    from affordlearn import pipeline

    monkeypatch.setattr(pipeline, "extract", lambda cfg: one)
    with pytest.raises(AffordlearnError, match="method=lmca_shared chooses its feature groups against the batch and "
                                               "needs at least 2 captures, got 1"):
        predict.run(fakes.compose("predict", outputs, [f"model={art.key}", f"captures={tmp_path}"]))


def test_extract_config_copies_the_trained_feature_settings(trained, tmp_path):
    outputs, features, _ = trained
    cfg = fakes.compose("predict", outputs, [f"captures={tmp_path}"])
    ext = extract_config(cfg, features)
    assert ext.features.reuse_models_from == features.key
    assert ext.seed == 0 and ext.outputs_root == str(outputs)


def test_extract_config_gives_keys_added_since_an_artifact_was_made_their_defaults(trained, tmp_path):
    import types

    outputs, features, _ = trained
    cfg = fakes.compose("predict", outputs, [f"captures={tmp_path}"])
    settings = OmegaConf.to_container(extract_config(cfg, features).features)
    assert settings["min_points"] == 10
    settings.pop("min_points")  # an artifact written before features.min_points existed ...
    settings["crop_pad"] = 0.2  # ... with a setting of its own, which must be kept
    made_earlier = types.SimpleNamespace(config={**features.config, "features": settings},
                                         manifest=features.manifest, key=features.key)
    ext = extract_config(cfg, made_earlier)
    assert ext.features.min_points == 10 and ext.features.crop_pad == 0.2
    assert ext.features.reuse_models_from == features.key


def test_predict_takes_the_ingest_options_extract_takes(trained, tmp_path, tiny_dataset, capsys):
    from affordlearn import files
    from affordlearn.stages import ingest
    from tests.test_config_check import assert_one_line, run_cli

    outputs, features, _ = trained
    (tiny_dataset / "captures.csv").write_text("capture,object,rgb,depth\n"
                                               "Cup001,Cup,Cup/Cup001_rgb.png,Cup/Cup001_depth.png\n"
                                               "Knife002,Knife,Knife/Knife002_rgb.png,Knife/Knife002_depth.png\n")
    cfg = fakes.compose("predict", outputs, [f"captures={tiny_dataset}", "ingest.index_file=captures.csv"])
    listed = ingest.run(extract_config(cfg, features))
    assert [r["capture"] for r in files.read_index(listed)[0]] == ["Cup001", "Knife002"]  # the index, not the folder
    umd = extract_config(fakes.compose("predict", outputs, [f"captures={tmp_path}", "ingest=umd"]), features)
    assert umd.ingest.labels == "parts" and umd.ingest.mask_pattern.endswith(r"_label\.mat$")
    assert umd.ingest.require_labels is False
    # on the command line too (it once said "Key 'ingest' is not in struct"): the run gets to the model
    code, err = run_cli(capsys, "predict", f"outputs_root={outputs}", "model=nope", f"captures={tiny_dataset}",
                        "ingest=umd", "ingest.index_file=captures.csv")
    assert_one_line(code, err, "affordlearn predict: error:", "no complete train artifact with key nope")


def test_extract_config_takes_the_new_rigs_segment_keys_over_the_models(trained, tmp_path, capsys):
    import types

    from tests.test_config_check import assert_one_line, run_cli

    outputs, features, _ = trained
    model_segment = OmegaConf.to_container(fakes.compose("extract", outputs, []).segment, resolve=True)
    model_segment.update(shadow_baseline_m=0.05, min_height_m=0.02)  # the model's own settings
    model_segment.pop("rest")  # made before segment.rest existed: today's default fills it in
    seg = artifacts.produce({"outputs_root": str(outputs)}, "segment", config={"segment": model_segment},
                            build=lambda out: None)
    made = types.SimpleNamespace(config=features.config, key=features.key,
                                 manifest={**features.manifest, "inputs": {"segment": {"key": seg.key}}})
    plain = extract_config(fakes.compose("predict", outputs, [f"captures={tmp_path}"]), made)
    assert plain.segment.shadow_baseline_m == 0.05 and plain.segment.min_height_m == 0.02
    assert plain.segment.rest.max_gap_m == 0.03
    rig = fakes.compose("predict", outputs, [f"captures={tmp_path}", "segment.shadow_baseline_m=0",
                                             "segment.registration_px=0", "segment.depth_max_m=2.5"])
    ext = extract_config(rig, made)
    assert ext.segment.shadow_baseline_m == 0 and ext.segment.registration_px == 0 and ext.segment.depth_max_m == 2.5
    assert ext.segment.min_height_m == 0.02  # not a rig key: the model's
    # a key that is not a rig's is refused on the command line, in one line
    code, err = run_cli(capsys, "predict", f"outputs_root={outputs}", f"captures={tmp_path}", "segment.min_height_m=0.03")
    assert_one_line(code, err, "affordlearn predict: error:", "segment.min_height_m")
