"""A fact the README states lives once, elsewhere, and the README agrees with it.

The Python version is pyproject's, the object types are the catalogue's, LMCACV's defaults are
the class's, the licence is the LICENSE file's; the README is short, and neither it, the user
docs nor the configs point outside the repository.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
#: Pages a user reads (not the measurement diary, docs/EXPERIMENTS.md, whose commands may name data
#: beside the checkout), and every config and table the package ships.
USER_PAGES = [ROOT / "README.md", *(ROOT / "docs" / name for name in ("OWN_DATA.md", "AFFORDANCES.md", "RESULTS.md"))]
USER_TEXT = [*USER_PAGES,
             *sorted((ROOT / "affordlearn" / "conf").rglob("*.yaml")), *sorted((ROOT / "affordlearn" / "conf").rglob("*.csv"))]


def test_readme_is_at_most_250_lines():
    assert len(README.splitlines()) <= 250


def test_python_version_is_pyprojects():
    minimum = re.fullmatch(r">=(\d+\.\d+)", PYPROJECT["project"]["requires-python"]).group(1)
    assert f"Python {minimum} or newer" in README
    assert set(re.findall(r"Python (\d+\.\d+)", README)) == {minimum}


def test_object_type_count_is_the_catalogues():
    from affordlearn.synth.catalogue import CATALOGUE

    assert re.findall(r"the (\d+) types of `affordlearn/synth/catalogue.py`", README) == [str(len(CATALOGUE))]


def test_affordance_count_is_the_catalogues_and_the_labelling_guides():
    from affordlearn.synth.catalogue import AFFORDANCES

    guide = (ROOT / "docs" / "AFFORDANCES.md").read_text()
    rows = re.findall(r"^\| `(\w+)` \|", guide, flags=re.MULTILINE)
    assert rows == list(AFFORDANCES)
    assert sorted(p.stem for p in (ROOT / "affordlearn" / "conf" / "affordance").glob("*.yaml")) == sorted(AFFORDANCES)
    assert re.findall(r"the (\d+) affordances of \[docs/AFFORDANCES.md\]", README) == [str(len(AFFORDANCES))]


def test_lmcacv_defaults_are_the_classs():
    from affordlearn.learn import LMCACV

    params = LMCACV().get_params()
    line = next(line for line in README.splitlines() if "LMCACV(n_jobs=2)" in line)
    cs = tuple(float(c) for c in re.search(r"c in \(([^)]*)\)", line).group(1).split(","))
    assert cs == tuple(params["cs"])
    assert int(re.search(r"n_lams=(\d+)", line).group(1)) == params["n_lams"]
    assert float(re.search(r"eps=([0-9.e-]+)", line).group(1)) == params["eps"]


def test_licence_file_is_the_one_pyproject_names():
    assert PYPROJECT["project"]["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "the affordlearn developers" in text
    assert "[LICENSE](LICENSE)" in README and "Licence: MIT" in README


@pytest.mark.parametrize("path", USER_TEXT, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_user_text_points_outside_the_repository(path):
    text = path.read_text()
    for outside in ("../shared", "shared/data", "SPEC section", "SPEC.md"):
        assert outside not in text, f"{path.relative_to(ROOT)}: '{outside}'"


def test_readme_speaks_of_no_issue_numbers_or_work_history():
    assert not re.search(r"\bissue\b|\bissues\b|#\d+\b", README, flags=re.IGNORECASE)
    assert not re.search(r"\block `[0-9a-f]{12}`", README.split("<!-- readme-tables:")[0])  # no lock history


def test_every_relative_link_of_the_readme_and_docs_exists():
    for page in USER_PAGES:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if not re.match(r"[a-z]+://", target):
                assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: link to {target}"
