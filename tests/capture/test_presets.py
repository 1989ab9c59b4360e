"""Ingest presets on fixture folders written by the tests: UMD part labels, BOP instances, tables."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from affordlearn import artifacts
from affordlearn.capture.presets import part_labels, read_category_table
from affordlearn.errors import AffordlearnError
from affordlearn.stages import extract
from affordlearn.pipeline import extract_config
from affordlearn.stages._common import CONF_DIR
from tests.capture.public_fixtures import UMD_INTRINSICS, write_bop_fixture, write_umd_fixture
from tests.stages.test_features import SMALL_BOOKS, material_folder


def _extract(tmp, preset, data, extra=()):
    mats = tmp / "materials"
    if not mats.exists():
        material_folder(mats)
    overrides = [f"ingest={preset}", f"captures={data}", f"outputs_root={tmp / 'out'}", "n_jobs=1",
                 f"features.material.folder={mats}", f"features.cnn.model={tmp / 'absent.onnx'}", *SMALL_BOOKS,
                 *extra]
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return extract.run(compose("extract", overrides=overrides))


def _labels(art):
    with open(art.file("labels.csv"), newline="") as f:
        return {r["capture"]: r for r in csv.DictReader(f)}


@pytest.fixture(scope="module")
def umd(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("umd")
    return _extract(tmp, "umd", write_umd_fixture(tmp / "tools"), UMD_INTRINSICS)


def test_umd_parts_become_the_mapped_affordances(umd):
    labels = _labels(umd)
    assert sorted(labels) == ["cup_01_00000001", "cup_01_00000002", "knife_01_00000001", "knife_01_00000002"]
    knife, cup = labels["knife_01_00000002"], labels["cup_01_00000001"]
    # knife_01's frames show grasp (1) and cut (2): handle_grasping and cutting, in both frames
    assert (knife["handle_grasping"], knife["cutting"], knife["putting"], knife["umd_wrap_grasp"]) == ("1", "1", "0", "0")
    # cup_01: contain (4) -> putting; wrap-grasp (7) has no counterpart -> umd_wrap_grasp
    assert (cup["putting"], cup["umd_wrap_grasp"], cup["handle_grasping"], cup["umd_scoop"]) == ("1", "1", "0", "0")
    assert list(knife)[2:] == ["handle_grasping", "cutting", "putting", "pounding", "umd_scoop", "umd_support",
                               "umd_wrap_grasp"]


def test_umd_bad_frame_is_skipped_by_reason_and_masks_come_from_the_labels(umd):
    outputs = umd.path.parent.parent
    ing = artifacts.upstream(outputs, umd, "ingest")
    skipped = ing.manifest["skipped"]["items"]
    assert [s["item"] for s in skipped] == ["cup_01_00000003"]
    assert "cup_01_00000003_label.mat: no variable 'gt_label'" in skipped[0]["reason"]
    intr = json.loads(ing.file("intrinsics.json").read_text())
    assert (intr["width"], intr["fx"], intr["depth_scale"]) == (320, 285.0, 1000.0)  # overridden; mm kept
    seg = artifacts.upstream(outputs, umd, "segment")
    assert set(seg.manifest["notes"]["mask_source"].values()) == {"dataset"}
    with np.load(umd.file("features.npz"), allow_pickle=False) as npz:
        assert npz["X"].shape[0] == 4 and np.isfinite(npz["X"]).all()


def test_bop_one_capture_per_visible_instance_with_its_own_mask(tmp_path):
    data = write_bop_fixture(tmp_path / "ycbv")
    art = _extract(tmp_path, "bop", data)
    labels = _labels(art)
    assert sorted(labels) == ["000048_000000_000000", "000048_000000_000001", "000048_000001_000000"]
    assert labels["000048_000000_000000"]["object"] == "025_mug"
    mug, box = labels["000048_000000_000000"], labels["000048_000000_000001"]
    # the ycb table: a mug is drunk from and has a loop; a cracker box contains and opens
    assert (mug["drinking"], mug["loop_grasping"], mug["containing"]) == ("1", "1", "0")
    assert (box["containing"], box["opening"], box["drinking"]) == ("1", "1", "0")
    outputs = tmp_path / "out"
    ing = artifacts.upstream(outputs, art, "ingest")
    reasons = {s["item"]: s["reason"] for s in ing.manifest["skipped"]["items"]}
    assert reasons["000048_000001_000001"].endswith("mask_visib/000001_000001.png: file not found")
    assert json.loads(ing.file("intrinsics.json").read_text())["depth_scale"] == pytest.approx(10000.0)
    seg = artifacts.upstream(outputs, art, "segment")
    # two objects in one image: each capture's cloud is its own instance, the mask as given
    sizes = {}
    for name in ("000048_000000_000000", "000048_000000_000001"):
        given = np.asarray(cv2.imread(str(data / "test/000048/mask_visib" / f"{name[7:]}.png"), 0)) > 0
        mask = cv2.imread(str(seg.path / "masks" / f"{name}.png"), 0) > 0
        assert np.array_equal(mask, given)
        with np.load(seg.path / "points" / f"{name}.npz") as npz:
            sizes[name] = np.ptp(npz["xyz"], axis=0)
            assert npz["xyz"][:, 2].min() > 0.4  # metres: BOP's 0.1 mm units read right
    # the carton (16 cm tall) is taller than the mug (10 cm): height above the plane differs
    assert max(sizes["000048_000000_000001"]) > max(sizes["000048_000000_000000"])


def test_category_table_errors_name_the_file_and_line(tmp_path):
    bad = tmp_path / "table.csv"
    bad.write_text("category,cutting,tool\nknife,1,1\nknife,1,0\n")
    with pytest.raises(AffordlearnError, match=r"table.csv: line 3: category 'knife' listed twice"):
        read_category_table(bad)
    bad.write_text("category,cutting\nknife,yes\n")
    with pytest.raises(AffordlearnError, match=r"line 2: label 'cutting' is not 0 or 1"):
        read_category_table(bad)
    affordances, table = read_category_table("umd")
    assert len(affordances) == 23 and len(table) == 17
    assert table["knife"]["cutting"] == 1 and table["mug"]["loop_grasping"] == 1 and table["bowl"]["tool"] == 0


def test_unknown_part_id_makes_its_object_bad():
    labels = part_labels({"a": {1, 9}, "b": {2}}, {}, ["grasp", "cut"], {"grasp": "handle_grasping", "cut": None},
                         "umd_")
    assert labels.affordances == ["handle_grasping", "umd_cut"]
    assert labels.rows == {"b": {"handle_grasping": 0, "umd_cut": 1}}
    assert "label id 9 is not a known part" in labels.bad_objects["a"]


def test_predict_takes_the_ingest_options():
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        cfg = compose("predict", overrides=["ingest=umd", "captures=/new", "ingest.intrinsics.fx=600"])
        features = artifacts.Artifact("features", "k", Path("/none"),
                                      {"config": {}, "inputs": {}})
        ext = extract_config(cfg, features)
    assert ext.ingest.mask_pattern == cfg.ingest.mask_pattern and ext.ingest.labels == "parts"
    assert ext.ingest.intrinsics.fx == 600 and ext.ingest.require_labels is False
    assert OmegaConf.select(ext, "features.reuse_models_from") == "k"
