"""capture-ingest: a good folder is indexed; every kind of bad input is one line naming the file."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest

from affordlearn import artifacts
from affordlearn.errors import AffordlearnError
from affordlearn.stages import ingest
from tests.conftest import DOA, affordlearn, need_shared


def _ingest(compose_cfg, data, out, *extra):
    cfg = compose_cfg("ingest", [f"captures={data}", f"outputs_root={out}", *extra])
    return ingest.run(cfg)


def _index(art):
    with open(art.path / "index.csv") as f:
        return list(csv.DictReader(f))


def test_good_folder_is_indexed(compose_cfg, tiny_dataset, tmp_path):
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    rows = _index(art)
    assert [r["capture"] for r in rows] == ["Cup001", "Cup002", "Knife001", "Knife002"]
    assert rows[0]["rgb"] == "Cup/Cup001_rgb.png" and rows[0]["containing"] == "1"
    assert rows[2]["cutting"] == "1" and rows[2]["pouring"] == "0"
    assert rows[0]["rgb_sha256"] == artifacts.sha256_file(tiny_dataset / "Cup" / "Cup001_rgb.png")
    assert json.loads((art.path / "affordances.json").read_text()) == ["containing", "cutting", "pouring"]
    assert json.loads((art.path / "intrinsics.json").read_text())["width"] == 64
    assert art.manifest["skipped"]["count"] == 0
    # second run reuses; force makes a new one with identical content
    again = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    assert again.key == art.key
    before = (art.path / "index.csv").read_bytes()
    forced = _ingest(compose_cfg, tiny_dataset, tmp_path / "out", "force=true")
    assert forced.key == art.key and (forced.path / "index.csv").read_bytes() == before


def _skip_reasons(art):
    return [s["reason"] for s in art.manifest["skipped"]["items"]]


def _assert_one_skip(art, *needles):
    reasons = _skip_reasons(art)
    assert len(reasons) == 1, reasons
    assert "\n" not in reasons[0]
    for n in needles:
        assert n in reasons[0], (n, reasons[0])


# Per-capture problems: each is skipped with one reason naming the file; the rest is indexed.
def test_truncated_png(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "Cup" / "Cup001_depth.png"
    p.write_bytes(p.read_bytes()[:200])
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, str(p), "truncated PNG")
    assert len(_index(art)) == 3


def test_truncated_jpeg(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "Cup" / "Cup001_rgb.png"
    jpg = tiny_dataset / "Cup" / "Cup001_rgb.jpg"
    ok, buf = cv2.imencode(".jpg", cv2.imread(str(p)))
    jpg.write_bytes(buf.tobytes()[:-300])
    p.unlink()
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, str(jpg), "truncated JPEG")


def test_non_image_file(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "Knife" / "Knife002_rgb.png"
    p.write_text("this is not an image")
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, str(p), "not a PNG or JPEG")


def test_8bit_depth(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "Cup" / "Cup002_depth.png"
    cv2.imwrite(str(p), np.full((48, 64), 100, np.uint8))
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, str(p), "8-bit, expected 16-bit")


def test_size_mismatch(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "Cup" / "Cup002_depth.png"
    cv2.imwrite(str(p), np.full((40, 64), 900, np.uint16))
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, str(p), "differs from colour image")


def test_colour_without_depth_and_depth_without_colour(compose_cfg, tiny_dataset, tmp_path):
    (tiny_dataset / "Cup" / "Cup001_depth.png").unlink()
    (tiny_dataset / "Knife" / "Knife001_rgb.png").unlink()
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    reasons = sorted(_skip_reasons(art))
    assert len(reasons) == 2
    assert "Cup001_rgb.png: colour image without a depth image" in reasons[0]
    assert "Knife001_depth.png: depth image without a colour image" in reasons[1]


def test_object_without_label_row(compose_cfg, tiny_dataset, tmp_path):
    (tiny_dataset / "Bowl").mkdir()
    for kind in ("rgb", "depth"):
        src = tiny_dataset / "Cup" / f"Cup001_{kind}.png"
        (tiny_dataset / "Bowl" / f"Bowl001_{kind}.png").write_bytes(src.read_bytes())
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, "labels.csv", "no label row for object 'Bowl'")


def test_label_not_binary(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "labels.csv"
    p.write_text(p.read_text().replace("Knife,knife,metal,0,1,0", "Knife,knife,metal,0,2,0"))
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    reasons = _skip_reasons(art)
    assert len(reasons) == 2  # both captures of the knife
    assert all("labels.csv: line 3: label 'cutting' is '2', expected 0 or 1" in r for r in reasons)


def test_duplicated_object_rows(compose_cfg, tiny_dataset, tmp_path):
    p = tiny_dataset / "labels.csv"
    p.write_text(p.read_text() + "Cup,cup,porcelain,0,0,0\n")
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    reasons = _skip_reasons(art)
    assert len(reasons) == 2 and all("object 'Cup' has duplicated rows (lines 2 and 4)" in r for r in reasons)


def test_symlink_outside_root(compose_cfg, tiny_dataset, tmp_path):
    outside = tmp_path / "elsewhere.png"
    target = tiny_dataset / "Cup" / "Cup002_rgb.png"
    outside.write_bytes(target.read_bytes())
    target.unlink()
    target.symlink_to(outside)
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    _assert_one_skip(art, str(target), "points outside the dataset root")


def test_index_file_path_outside_root(compose_cfg, tiny_dataset, tmp_path):
    (tiny_dataset / "captures.csv").write_text(
        "capture,object,rgb,depth\n"
        "Cup001,Cup,Cup/Cup001_rgb.png,Cup/Cup001_depth.png\n"
        "Cup002,Cup,../../etc/passwd,Cup/Cup002_depth.png\n"
    )
    art = _ingest(compose_cfg, tiny_dataset, tmp_path / "out", "ingest.index_file=captures.csv")
    _assert_one_skip(art, "captures.csv", "rgb path '../../etc/passwd' points outside the dataset root")
    assert [r["capture"] for r in _index(art)] == ["Cup001"]


# Dataset-level problems stop the stage with one line and write nothing.
@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda d: (d / "intrinsics.json").unlink(), "intrinsics.json: missing"),
        (lambda d: (d / "intrinsics.json").write_text('{"width": 64, "height": 48, "fx": NaN, "fy": 1,'
                                                      ' "cx": 1, "cy": 1, "depth_scale": 1000, "depth_max_m": 1}'),
         "intrinsics.json: fx is not finite"),
        (lambda d: (d / "labels.csv").write_text("object,cutting,cutting\nCup,1,1\n"), "duplicated column 'cutting'"),
        (lambda d: (d / "labels.csv").unlink(), "labels.csv: missing"),
    ],
)
def test_dataset_level_errors(compose_cfg, tiny_dataset, tmp_path, mutate, needle):
    mutate(tiny_dataset)
    with pytest.raises(AffordlearnError, match=needle.replace("(", r"\(")):
        _ingest(compose_cfg, tiny_dataset, tmp_path / "out")
    assert not (tmp_path / "out" / "ingest").exists() or artifacts.find_latest(tmp_path / "out", "ingest") is None


def test_unknown_column(compose_cfg, tiny_dataset, tmp_path):
    with pytest.raises(AffordlearnError, match="labels.csv: unknown column 'pouring'"):
        _ingest(compose_cfg, tiny_dataset, tmp_path / "out", "ingest.affordance_columns=[containing,cutting]")


def test_empty_folder(compose_cfg, tmp_path):
    d = tmp_path / "empty"
    d.mkdir()
    (d / "intrinsics.json").write_text(json.dumps({k: 1 for k in
        ("width", "height", "fx", "fy", "cx", "cy", "depth_scale", "depth_max_m")}))
    (d / "labels.csv").write_text("object,cutting\n")
    with pytest.raises(AffordlearnError, match="no captures found"):
        _ingest(compose_cfg, d, tmp_path / "out")


def _cli(args, cwd):
    return affordlearn("ingest", *args, cwd=cwd)


def test_on_error_fail_exits_nonzero_with_one_line(tiny_dataset, tmp_path):
    cv2.imwrite(str(tiny_dataset / "Cup" / "Cup002_depth.png"), np.full((48, 64), 1, np.uint8))
    r = _cli([f"captures={tiny_dataset}", f"outputs_root={tmp_path / 'out'}", "on_error=fail"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    err = [l for l in r.stderr.splitlines() if "error:" in l]
    assert len(err) == 1 and "Cup002_depth.png" in err[0] and "8-bit" in err[0]
    assert artifacts.find_latest(tmp_path / "out", "ingest") is None
    r = _cli([f"captures={tiny_dataset}", f"outputs_root={tmp_path / 'out'}"], tmp_path)
    assert r.returncode == 0 and "skipped Cup002" in r.stderr


@pytest.mark.slow
def test_sigkill_mid_write_leaves_no_complete_artifact(compose_cfg, tiny_dataset, tmp_path):
    # Make the stage slow enough to kill mid-write: 400 full-size captures (hard links, no disk).
    rng = np.random.default_rng(1)
    big_rgb = tiny_dataset / "big_rgb.jpg"
    big_depth = tiny_dataset / "big_depth.png"
    cv2.imwrite(str(big_rgb), rng.integers(0, 255, (480, 640, 3), dtype=np.uint8))
    cv2.imwrite(str(big_depth), rng.integers(800, 810, (480, 640)).astype(np.uint16))
    (tiny_dataset / "intrinsics.json").write_text(json.dumps({
        "width": 640, "height": 480, "fx": 570.0, "fy": 570.0, "cx": 320, "cy": 240,
        "depth_scale": 1000.0, "depth_max_m": 1.5}))
    for obj in ("Cup", "Knife"):
        for f in (tiny_dataset / obj).iterdir():
            f.unlink()
        for i in range(1, 201):
            os.link(big_rgb, tiny_dataset / obj / f"{obj}{i:03d}_rgb.jpg")
            os.link(big_depth, tiny_dataset / obj / f"{obj}{i:03d}_depth.png")
    out = tmp_path / "out"
    # stderr to a file: a pipe nobody reads could fill and stall the child before it starts writing
    with open(tmp_path / "killed.stderr", "w") as stderr:
        proc = subprocess.Popen([sys.executable, "-m", "affordlearn", "ingest", f"captures={tiny_dataset}",
                                 f"outputs_root={out}"], cwd=tmp_path, stderr=stderr, text=True)
    # Kill on the child's own sign that it is writing (its staging log exists) while it still runs,
    # however long a loaded machine takes to get it there; the bound only catches a hang.
    hang_guard = time.monotonic() + 900
    while proc.poll() is None and not list((out / "ingest").glob(".staging-*/ingest.log")):
        assert time.monotonic() < hang_guard, "ingest never started writing"
        time.sleep(0.02)
    assert proc.poll() is None, "ingest finished before the kill: " + (tmp_path / "killed.stderr").read_text()[-2000:]
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert list((out / "ingest").glob(".staging-*")), "the kill should have hit mid-write"
    assert artifacts.find_latest(out, "ingest") is None
    # The rerun is about the artifact store, not the CLI: in this process, no subprocess timeout.
    art = _ingest(compose_cfg, tiny_dataset, out)
    assert art is not None and art.manifest["counts"]["captures"] == 400
    assert artifacts.find_latest(out, "ingest").key == art.key
    assert not list((out / "ingest").glob(".staging-*"))  # the dead run's staging was cleaned


def test_doa_rgbd_indexes_all_142(compose_cfg, tmp_path):
    need_shared(DOA)
    art = _ingest(compose_cfg, DOA, tmp_path / "out")
    rows = _index(art)
    assert len(rows) == 142 and len({r["object"] for r in rows}) == 10
    assert art.manifest["skipped"]["count"] == 0
