"""The features stage on a rendered capture folder: contract files, skips, model reuse, CNN."""

import csv
import json

import cv2
import numpy as np
import pytest

from affordlearn.stages import extract, features, segment
from tests.conftest import SHARED_MODEL, need_shared
from tests.stages.test_segment import rendered_dataset

PAPER_CLASSES = ("glass", "carton", "porcelain", "metal", "plastic", "wood")
SMALL_BOOKS = ["features.fpfh.words=[6,6,6]", "features.hog.words=6",  # few test descriptors
               "features.material.classifier.n_pca=8", "features.material.classifier.n_gmm=2"]


def material_folder(root):
    rng = np.random.default_rng(0)
    for k, name in enumerate(PAPER_CLASSES):
        (root / name).mkdir(parents=True)
        for i in range(3):
            img = np.clip(40 * k + rng.normal(0, 25, (48, 48, 3)), 0, 255).astype(np.uint8)
            cv2.imwrite(str(root / name / f"{i}.png"), img)
    return root


@pytest.fixture(scope="module")
def extracted(tmp_path_factory):
    from hydra import compose, initialize_config_dir

    from affordlearn.stages._common import CONF_DIR

    tmp = tmp_path_factory.mktemp("features")
    data = rendered_dataset(tmp / "data")
    mats = material_folder(tmp / "materials")
    overrides = [f"outputs_root={tmp / 'out'}", f"captures={data}", "n_jobs=1",
                 f"features.material.folder={mats}", f"features.cnn.model={tmp / 'absent.onnx'}", *SMALL_BOOKS]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("extract", overrides=overrides)
    art = extract.run(cfg)
    return cfg, art, overrides


def test_extract_writes_the_feature_contract(extracted):
    _, art, _ = extracted
    with np.load(art.path / "features.npz", allow_pickle=False) as d:
        X, captures, columns = d["X"], d["captures"], d["columns"]
    assert X.shape == (4, 1 + 3 + 2 + 3 + 44 + 32 + 3 + 18 + 6 + 6)
    assert np.all(np.isfinite(X))
    assert sorted(captures) == ["Box001", "Box002", "Cyl001", "Cyl002"]
    with open(art.path / "groups.csv") as f:
        groups = list(csv.DictReader(f))
    assert [g["group"] for g in groups][:4] == ["volume", "shape_primitive", "elongation", "dimensions"]
    assert groups[-1]["group"] == "material" and int(groups[-1]["width"]) == 6
    assert int(groups[-1]["stop"]) == len(columns) == X.shape[1]
    assert columns[int(groups[1]["start"])] == "shape_primitive[0]"
    with open(art.path / "labels.csv") as f:
        labels = list(csv.DictReader(f))
    assert [r["capture"] for r in labels] == list(captures)
    assert set(labels[0]) == {"capture", "object", "containing", "rolling"}
    point_groups = [g["group"] for g in groups if g["point_based"] == "1"]
    assert len(point_groups) == 8
    for name in captures:
        with np.load(art.path / "codes" / f"{name}.npz", allow_pickle=False) as d:
            n = len(d["xyz"])
            assert d["pixel"].shape == (n, 2)
            for g in point_groups:
                assert d[g].shape == (n,) and d[g].dtype == np.int16
    for f in ("codebooks.npz", "material_model.npz", "intrinsics.json"):
        assert (art.path / f).is_file()
    # No CNN model: no cnn.npz, and the manifest says so.
    assert not (art.path / "cnn.npz").exists()
    assert "absent" in art.manifest["notes"]["cnn"]
    assert "without labels" in art.manifest["notes"]["codebooks"]
    # Box vs cylinder: the primitive group tells them apart.
    prim = X[:, int(groups[1]["start"]) : int(groups[1]["stop"])]
    for name, row in zip(captures, prim):
        assert int(np.argmax(row)) == (2 if name.startswith("Box") else 0), (name, row)


def test_features_alone_reuses_extracts_artifact(extracted, compose_cfg):
    _, art, overrides = extracted
    cfg = compose_cfg("features", [o for o in overrides if not o.startswith("captures=")])
    assert features.run(cfg).key == art.key


def test_reused_models_give_identical_features_and_bad_points_are_skipped(extracted, compose_cfg):
    cfg, art, overrides = extracted
    seg = segment.run(cfg)
    # A 1-point object: featurising it is a one-line reason, the rest carries on.
    broken = seg.path / "points" / "Cyl002.npz"
    with np.load(broken, allow_pickle=False) as d:
        saved = {k: d[k] for k in d.files}
    np.savez(broken, **{**saved, "xyz": saved["xyz"][:1], "pixel": saved["pixel"][:1]})
    try:
        cfg2 = compose_cfg("features", [*[o for o in overrides if not o.startswith("captures=")],
                                        f"features.reuse_models_from={art.key}"])
        again = features.run(cfg2)
    finally:
        np.savez(broken, **saved)
    assert again.key != art.key
    skipped = {s["item"]: s["reason"] for s in again.manifest["skipped"]["items"]}
    assert list(skipped) == ["Cyl002"] and "only 1 point" in skipped["Cyl002"]
    with np.load(art.path / "features.npz") as a, np.load(again.path / "features.npz") as b:
        keep = [list(a["captures"]).index(c) for c in b["captures"]]
        np.testing.assert_array_equal(a["X"][keep], b["X"])
    for f in ("codebooks.npz",):
        assert (again.path / f).read_bytes() == (art.path / f).read_bytes()


def test_cnn_embedding_when_the_model_exists(extracted, compose_cfg):
    model = need_shared(SHARED_MODEL)
    _, _, overrides = extracted
    cfg = compose_cfg("features", [*[o for o in overrides if not o.startswith(("captures=", "features.cnn"))],
                                   f"features.cnn.model={model}"])
    art = features.run(cfg)
    with np.load(art.path / "cnn.npz", allow_pickle=False) as d:
        assert d["E"].shape == (4, 1280) and d["E"].dtype == np.float32
        assert np.all(np.isfinite(d["E"]))
    assert "1280" in art.manifest["notes"]["cnn"]
    assert "CNN" in art.manifest["notes"]["material"]
    json.dumps(art.manifest)
