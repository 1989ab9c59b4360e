"""A fit gives the same bytes whether numba compiles its kernels afresh or loads them from cache.

A fresh clone compiles; every later run loads the cached machine code. When the two differed
(literal-specialised overloads of a fastmath kernel), a fresh clone's Table 2 differed from the
locked run's in the 9th digit, and no amount of rerunning on the warm machine showed it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

pytest.importorskip("numba")

FIT = """
import hashlib, json
from sklearn.datasets import make_classification
from affordlearn.learn import LMCA
X, y = make_classification(200, 60, n_informative=10, n_classes=3, random_state=0)
print(json.dumps({impostors: hashlib.sha256(LMCA(n_components=3, lam=1.0, impostors=impostors,
                                                  random_state=0).fit(X, y).components_.tobytes()).hexdigest()
                  for impostors in ("all", 5)}))
"""


def _fit_in_a_fresh_process(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", FIT], env=env, capture_output=True, text=True, timeout=300,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cold_and_warm_numba_caches_give_identical_fits(tmp_path):
    cold = _fit_in_a_fresh_process(tmp_path)  # compiles every kernel and writes the cache
    assert any(tmp_path.rglob("*.nbi")), "the first run wrote no numba cache"
    warm = _fit_in_a_fresh_process(tmp_path)  # loads them
    assert cold == warm
    assert set(cold) == {"all", "5"}
