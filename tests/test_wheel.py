"""The wheel carries everything the package reads: built from a copy of the checkout, installed
into a clean virtual environment, it runs ``ingest=bop`` and ``ingest=umd`` on the fixture folders.

The clean environment has no affordlearn but the wheel's; the dependencies (numpy, open3d, ...)
come from the environment running the tests, through a ``.pth`` line naming its site-packages,
so nothing is downloaded. A ``.pth`` path line adds that folder without running the ``.pth``
files inside it, so an editable install of the checkout there is not seen.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest

from tests.capture.public_fixtures import UMD_INTRINSICS, write_bop_fixture, write_umd_fixture

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "affordlearn"


def _build_requirement() -> int:
    """The setuptools major version pyproject's build-system asks for."""
    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    spec = next(r for r in requires if r.startswith("setuptools"))
    return int(spec.split(">=")[1].split(".")[0])


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    need = _build_requirement()
    have = version("setuptools")
    if int(have.split(".")[0]) < need:
        pytest.skip(f"building the wheel offline needs setuptools>={need} (pyproject's build-system; the dev extra "
                    f"installs it); this environment has {have}")
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"  # a copy, so the build leaves no build/ or egg-info in the checkout
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copyfile(ROOT / name, source / name)
    shutil.copytree(PACKAGE, source / "affordlearn", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                            "-q", "-w", str(tmp / "dist"), str(source)], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr[-3000:]
    wheel = next((tmp / "dist").glob("affordlearn-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    clean_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                              "--no-index", "-q", str(wheel)], capture_output=True, text=True, env=clean_env)
    assert install.returncode == 0, install.stderr[-3000:]
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True, env=clean_env).stdout.strip()
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (Path(site) / "_test_dependencies.pth").write_text("".join(f"{d}\n" for d in sorted(deps)))
    return wheel, venv, clean_env


def _run(venv: Path, env: dict, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(venv / "bin" / "affordlearn"), *args], cwd=cwd, env=env, capture_output=True, text=True)


def test_the_wheel_holds_every_file_of_the_package_and_the_licence(installed):
    wheel, _, _ = installed
    with zipfile.ZipFile(wheel) as whl:
        names = set(whl.namelist())
    package = {p.relative_to(ROOT).as_posix() for p in PACKAGE.rglob("*")
               if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"}
    assert package - names == set()
    assert {"affordlearn/conf/ingest/categories/ycb.csv", "affordlearn/conf/ingest/categories/umd.csv"} <= names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)


def test_the_installed_package_is_the_wheels_not_the_checkout(installed, tmp_path):
    _, venv, env = installed
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import affordlearn; print(affordlearn.__file__)"],
                           cwd=tmp_path, env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(where).is_relative_to(venv), where


def test_installed_ingest_reads_bop_through_the_shipped_ycb_table(installed, tmp_path):
    _, venv, env = installed
    data = write_bop_fixture(tmp_path / "ycbv")
    done = _run(venv, env, ["ingest", "ingest=bop", f"captures={data}", f"outputs_root={tmp_path / 'out'}"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    labels = next((tmp_path / "out" / "ingest").glob("*/labels.csv"))
    with open(labels, newline="") as f:
        rows = {r["object"]: r for r in csv.DictReader(f)}
    assert {"003_cracker_box", "025_mug"} <= set(rows)
    mug, box = rows["025_mug"], rows["003_cracker_box"]
    assert (mug["drinking"], mug["loop_grasping"], mug["containing"]) == ("1", "1", "0")  # ycb.csv's rows
    assert (box["containing"], box["opening"], box["drinking"]) == ("1", "1", "0")


def test_installed_ingest_reads_umd_by_parts_and_by_the_shipped_umd_table(installed, tmp_path):
    _, venv, env = installed
    data = write_umd_fixture(tmp_path / "tools")
    for labels in ("parts", "category"):
        extra = ["ingest.labels=category", "ingest.category_table=umd"] if labels == "category" else []
        done = _run(venv, env, ["ingest", "ingest=umd", f"captures={data}", f"outputs_root={tmp_path / labels}",
                                *UMD_INTRINSICS, *extra], tmp_path)
        assert done.returncode == 0, done.stderr[-2000:]
        with open(next((tmp_path / labels / "ingest").glob("*/labels.csv")), newline="") as f:
            knife = next(r for r in csv.DictReader(f) if r["object"] == "knife_01")
        assert (knife["handle_grasping"], knife["cutting"]) == ("1", "1")
