"""The synth stage end to end: a small dataset that ingest indexes with zero skips, byte-identical
across runs and worker counts."""

import csv
import json

import cv2
import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from affordlearn.errors import AffordlearnError
from affordlearn.stages._common import CONF_DIR

SMALL = ["synth.n_objects=2", "synth.n_captures=5", "synth.materials.crops_per_class=1",
         "synth.plan.iterations=300", "synth.contact_sheet.n=4"]


def compose_cfg(stage, overrides):
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose(stage, overrides=overrides)


@pytest.fixture(scope="module")
def small_synth(tmp_path_factory):
    from affordlearn.stages import synth

    root = tmp_path_factory.mktemp("synth")
    return synth.run(compose_cfg("synth", [f"outputs_root={root}", "n_jobs=1", *SMALL])), root


def content_hashes(art):
    return {f: v["sha256"] for f, v in art.manifest["files"].items()
            if not f.startswith(".hydra") and not f.endswith(".log")}


def test_writes_the_capture_format(small_synth):
    art, _ = small_synth
    cap = art.path / "captures"
    intr = json.loads((cap / "intrinsics.json").read_text())
    assert set(intr) == {"width", "height", "fx", "fy", "cx", "cy", "depth_scale", "depth_max_m"}
    rows = list(csv.DictReader(open(cap / "labels.csv")))
    assert len(rows) == 2
    assert list(rows[0])[:3] == ["object", "category", "material"] and len(rows[0]) == 26
    truth = list(csv.DictReader(open(art.path / "truth" / "truth.csv")))
    assert len(truth) == 5
    for t in truth:
        rgb = cv2.imread(str(cap / t["object"] / f"{t['capture']}_rgb.jpg"), cv2.IMREAD_COLOR)
        depth = cv2.imread(str(cap / t["object"] / f"{t['capture']}_depth.png"), cv2.IMREAD_UNCHANGED)
        mask = cv2.imread(str(art.path / t["mask"]), cv2.IMREAD_UNCHANGED)
        assert rgb.shape == (480, 640, 3) and depth.dtype == np.uint16 and depth.shape == (480, 640)
        assert set(np.unique(mask)) <= {0, 255} and (mask > 0).sum() == int(t["object_pixels"]) > 200
        valid = depth[(depth > 0) & (mask == 0)]
        assert 400 <= np.median(valid) <= 2000  # the table, in millimetres
        json.loads(t["pose"]), json.loads(t["camera"]), json.loads(t["instance"])
        parts = cv2.imread(str(art.path / t["parts"]), cv2.IMREAD_UNCHANGED)
        # part labels cover exactly the object pixels (same depth frame as the mask)
        assert parts.dtype == np.uint8 and np.array_equal(parts > 0, mask > 0)
    names = list(csv.DictReader(open(art.path / "truth" / "part_names.csv")))
    assert names[0] == {"label": "0", "part": "none"} and names[2]["part"] == "handle"
    for m in ("glass", "carton", "porcelain", "metal", "plastic", "wood"):
        crops = list((art.path / "materials" / m).glob("*.png"))
        assert len(crops) == 1 and cv2.imread(str(crops[0])).shape == (96, 96, 3)
    sheet = cv2.imread(str(art.path / "contact_sheet.png"))
    assert sheet.shape[1] > 1000
    assert art.manifest["counts"]["captures"] == 5


def test_ingest_indexes_it_with_zero_skips(small_synth):
    from affordlearn.stages import ingest

    art, root = small_synth
    idx = ingest.run(compose_cfg("ingest", [f"outputs_root={root}"]))
    assert idx.manifest["skipped"]["count"] == 0
    assert idx.manifest["counts"]["captures"] == 5
    assert idx.manifest["inputs"]["synth"]["key"] == art.key


def test_same_config_gives_byte_identical_files_serial_or_parallel(small_synth, tmp_path):
    from affordlearn.stages import synth

    art, _ = small_synth
    again = synth.run(compose_cfg("synth", [f"outputs_root={tmp_path}", "n_jobs=2", *SMALL]))
    assert again.key == art.key
    assert content_hashes(again) == content_hashes(art)


@pytest.mark.parametrize("bad,match", [("synth.n_captures=9", "2-3 views"), ("synth.rgb_format=bmp", "rgb_format"),
                                       ("synth.n_objects=0", "at least 1"),
                                       ("synth.view.exposure=[1.2,0.9]", "view.exposure"),
                                       ("synth.view.white_balance=1.5", "view.white_balance"),
                                       ("synth.view.mean_grey=[100,300]", "view.mean_grey"),
                                       ("synth.plan.min_per_type=2", "plan.min_per_type=2 needs n_objects >= 84"),
                                       ("synth.plan.min_per_type=17", "plan.min_per_type=17 must be 1 to")])
def test_bad_config_is_a_one_line_error(tmp_path, bad, match):
    from affordlearn.stages import synth

    cfg = compose_cfg("synth", [f"outputs_root={tmp_path}", *SMALL, bad])
    with pytest.raises(AffordlearnError, match=match):
        synth.run(cfg)
    assert not (tmp_path / "synth").exists() or not any((tmp_path / "synth").iterdir())


def test_colour_camera_ranges_are_drawn_per_capture_and_leave_the_views_alone(small_synth, tmp_path):
    from affordlearn.stages import synth

    art, _ = small_synth
    randomised = synth.run(compose_cfg("synth", [f"outputs_root={tmp_path}", *SMALL,
                                                 "synth.colour.noise=[0.0,0.03]", "synth.colour.blur_sigma=[0.5,1.5]"]))

    def scenes(artifact):
        rows = list(csv.DictReader(open(artifact.path / "truth" / "truth.csv")))
        return {r["capture"]: json.loads(r["scene"]) for r in rows}

    fixed, drawn = scenes(art), scenes(randomised)
    assert {s["colour_noise"] for s in fixed.values()} == {0.016} and {s["blur_sigma"] for s in fixed.values()} == {0.8}
    noise = [s["colour_noise"] for s in drawn.values()]
    blur = [s["blur_sigma"] for s in drawn.values()]
    assert len(set(noise)) == len(noise) == 5 and all(0.0 <= v <= 0.03 for v in noise)
    assert len(set(blur)) == 5 and all(0.5 <= v <= 1.5 for v in blur)
    # every other draw of the views (light, surface, exposure, noise seed, ...) is the default run's
    strip = ("colour_noise", "blur_sigma")
    assert {c: {k: v for k, v in s.items() if k not in strip} for c, s in drawn.items()} == \
           {c: {k: v for k, v in s.items() if k not in strip} for c, s in fixed.items()}
