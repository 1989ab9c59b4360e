"""Fixtures the stage tests share; puts this folder on sys.path, so test modules import the fakes
(``_analysis_fakes``, ``_evaluation_fakes``) directly."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import _analysis_fakes  # noqa: E402


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory, request):
    """The fake upstream pipeline of the analysis stages, one per test module (its own outputs root)."""
    return _analysis_fakes.make_pipeline(tmp_path_factory.mktemp(request.module.__name__.rpartition(".")[2]))
