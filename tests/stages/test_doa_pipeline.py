"""End to end on the real doa-rgbd captures with object-level splits (skips without the data).

extract -> train (split.group_by=object) -> evaluate on 4 views of each of the 10 objects: the
affordances with at least 3 positive objects (so every CV fold still trains on a positive
object) get Table 1 rows with numbers; the rest are rows that say why not.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import _evaluation_fakes as fakes  # noqa: E402

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
DOA = SHARED / "data" / "doa-rgbd"
TRASHNET = SHARED / "data" / "materials-trashnet"
CNN = SHARED / "models" / "mobilenetv2-12-int8.onnx"
VIEWS_PER_OBJECT = 4
PREDICT_VIEWS = 2  # predict's captures: the first views of each object (more than one, for the per-object mean)
IMAGES_PER_MATERIAL = 4


def _index(path: Path, views: int) -> Path:
    """An index file of the first ``views`` views of each object."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["capture", "object", "rgb", "depth"])
        for obj in sorted(p for p in DOA.iterdir() if p.is_dir()):
            for rgb in sorted(obj.glob("*_rgb.jpg"))[:views]:
                stem = rgb.name[: -len("_rgb.jpg")]
                writer.writerow([stem, obj.name, f"{obj.name}/{rgb.name}", f"{obj.name}/{stem}_depth.png"])
    return path


def _subset(tmp_path: Path) -> tuple[Path, Path]:
    """An index file of 4 views per object and a small material folder (symlinks, in tmp only)."""
    index = _index(tmp_path / "index.csv", VIEWS_PER_OBJECT)
    materials = tmp_path / "materials"
    for cls in sorted(p for p in TRASHNET.iterdir() if p.is_dir()):
        (materials / cls.name).mkdir(parents=True)
        for image in sorted(cls.glob("*.jpg"))[:IMAGES_PER_MATERIAL]:
            (materials / cls.name / image.name).symlink_to(image)
    return index, materials


@pytest.mark.slow
@pytest.mark.shared
def test_doa_rgbd_end_to_end_with_object_splits(tmp_path):
    for path in (DOA, TRASHNET):
        if not path.exists():
            pytest.skip(f"needs {path} (the shared data beside the checkout), which is absent")
    try:
        from affordlearn.stages import evaluate, extract, train
    except ImportError as err:  # the upstream stages are written in parallel
        pytest.skip(f"upstream stage missing: {err}")
    index, materials = _subset(tmp_path)
    outputs = tmp_path / "outputs"
    extract.run(fakes.compose("extract", outputs, [
        f"captures={DOA}", f"ingest.index_file={index}", f"features.material.folder={materials}",
        f"features.cnn.model={CNN if CNN.exists() else 'null'}", "n_jobs=2",
    ]))
    trained = train.run(fakes.compose("train", outputs, [
        "split.group_by=object", "split.n_splits=3", "lmca.cs=[1.0]", "lmca.lams=[1.0,10.0]", "n_jobs=2",
    ]))
    art = evaluate.run(fakes.compose("evaluate", outputs, ["n_jobs=2"]))

    table = pd.read_csv(art.path / "table1.csv").set_index("affordance")
    labels = pd.read_csv(DOA / "labels.csv").set_index("object")
    positive_objects = labels.drop(columns=["category", "material"]).sum()
    for affordance, n_objects in positive_objects.items():
        status = table.loc[affordance, "status"]
        if n_objects == 0:
            assert status == "no positives"
        elif n_objects < 2:
            assert status == f"not trainable: {n_objects} positive object"
        if status == "ok":
            assert n_objects >= 3  # fewer cannot keep a positive object in every CV fold's training part
            for method in ("knn", "lmca", "svm"):
                assert 0.0 <= table.loc[affordance, f"{method}_f1"] <= 1.0
    # containing, cutting, hanging, loop grasping, scraping have >= 3 positive objects of 10
    assert (table.drop(index="average")["status"] == "ok").sum() >= 3
    md = (art.path / "table1.md").read_text()
    assert "| Containing (" in md and "not trainable" in md and "| **Average** |" in md
    # object-level splits: an object's views are all on one side of every split
    features_labels = pd.read_csv(next((outputs / "features").glob("*/labels.csv")))
    object_of = dict(zip(features_labels["capture"].astype(str), features_labels["object"].astype(str)))
    for model in (trained.path / "models").glob("*.npz"):
        with np.load(model, allow_pickle=False) as m:
            captures = m["captures"].astype(str)
            for row in m["train"]:
                train_objects = {object_of[c] for c in captures[row]}
                test_objects = {object_of[c] for c in captures[~row]}
                assert not train_objects & test_objects

    # predict on the first views of those objects (the model's codebooks and material model reused): a
    # picture per capture, the contact sheet and the per-object table; evaluate's fitted kNN scores them
    # without a refit
    from affordlearn.evaluation.methods import METHODS
    from affordlearn.stages import predict

    few = _index(tmp_path / "predict_index.csv", PREDICT_VIEWS)
    made = predict.run(fakes.compose("predict", outputs, [
        f"model={trained.key}", f"captures={DOA}", f"ingest.index_file={few}", "method=knn", "n_jobs=2"]))  # a real-data model: named
    assert made.manifest["notes"]["fitted_knn"] == f"evaluate {art.key}"
    long = pd.read_csv(made.path / "predictions.csv")
    captures = sorted(set(long["capture"]))
    assert len(captures) == 10 * PREDICT_VIEWS
    assert sorted(p.stem for p in (made.path / "pictures").glob("*.png")) == captures
    assert (made.path / "contact_sheet.png").stat().st_size > 0
    per_object = pd.read_csv(made.path / "per_object.csv")
    assert set(per_object["n_views"]) == {PREDICT_VIEWS} and per_object["object"].nunique() == 10
    assert ((per_object["score"] >= METHODS["knn"].threshold) == per_object["predicted"]).all()
