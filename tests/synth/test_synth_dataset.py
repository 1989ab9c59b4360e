"""The dataset plan: the default dataset's label counts land in the paper's ranges."""

import re
from dataclasses import replace

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from affordlearn.stages._common import CONF_DIR
from affordlearn.synth.catalogue import (
    AFFORDANCES, CATALOGUE, PAPER_COUNTS, build_parts, label_vector, sample_instance,
)
from affordlearn.synth.dataset import capture_counts, capture_jobs, plan_dataset, tolerance


@pytest.fixture(scope="module")
def default_cfg():
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose("synth")


@pytest.fixture(scope="module")
def default_plan(default_cfg):
    s = default_cfg.synth
    return plan_dataset(int(s.n_objects), int(s.n_captures), int(default_cfg.seed),
                        pool_per_type=int(s.plan.pool_per_type), iterations=int(s.plan.iterations))


def test_defaults_are_about_100_objects_and_266_captures(default_plan):
    assert len(default_plan.instances) == 100
    assert default_plan.n_captures == 266
    assert set(default_plan.views) <= {2, 3}


def test_default_positive_counts_within_20_percent_or_3_of_table_1(default_plan):
    counts = capture_counts(default_plan)
    off = {a: (counts[a], PAPER_COUNTS[a]) for a in AFFORDANCES
           if abs(counts[a] - PAPER_COUNTS[a]) > tolerance(PAPER_COUNTS[a])}
    assert not off, f"(synthetic, paper) counts out of range: {off}"


def test_every_type_and_every_affordance_on_two_types_in_the_default_dataset(default_plan):
    assert {i.type for i in default_plan.instances} == set(CATALOGUE)
    for a in AFFORDANCES:
        carriers = {i.type for i in default_plan.instances if a in i.labels}
        assert len(carriers) >= 2, a


def test_labels_follow_from_type_flags_and_material_not_shape_parameters():
    # Resampling an instance's shape parameters never changes its labels.
    rng = np.random.default_rng(0)
    for name in CATALOGUE:
        inst = sample_instance(name, rng)
        for _ in range(5):
            other = sample_instance(name, rng)
            same = replace(other, flags=inst.flags, material=inst.material)
            assert same.labels == inst.labels


def test_no_single_object_dimension_separates_an_affordance(default_plan):
    # Sorted box extents, height and box volume of every object: none alone is a perfect
    # threshold classifier for any affordance (the paper's questions stay real questions).
    dims = []
    for inst in default_plan.instances:
        v = np.vstack([p.mesh.vertices for p in build_parts(inst)])
        ext = v.max(axis=0) - v.min(axis=0)
        dims.append([*np.sort(ext), ext[2], np.prod(ext)])
    dims = np.array(dims)
    for a in AFFORDANCES:
        y = np.array([a in i.labels for i in default_plan.instances])
        for k, name in enumerate(["smallest", "middle", "largest", "height", "box volume"]):
            x = dims[:, k]
            separable = x[y].max() < x[~y].min() or x[~y].max() < x[y].min()
            assert not separable, (a, name)


def test_plan_is_deterministic_and_seed_dependent():
    a = plan_dataset(20, 50, 7, iterations=2000)
    b = plan_dataset(20, 50, 7, iterations=2000)
    c = plan_dataset(20, 50, 8, iterations=2000)
    assert a == b
    assert a != c


def test_capture_names_follow_the_capture_format(default_plan):
    jobs = capture_jobs(default_plan, 0)
    assert len(jobs) == 266
    assert len({j.capture for j in jobs}) == 266
    assert len(set(default_plan.object_ids)) == len(default_plan.object_ids)
    for j in jobs:
        assert re.fullmatch(r"[A-Z][A-Za-z]+\d{3}", j.object_id)
        assert re.fullmatch(re.escape(j.object_id) + r"\d{3}", j.capture)
    # Per-capture seeds depend on (seed, object, view) only.
    assert len({j.view_seed for j in jobs}) == 266


def test_counts_are_views_times_labels():
    plan = plan_dataset(5, 12, 3, iterations=500)
    expected = sum(v * label_vector(i.labels) for i, v in zip(plan.instances, plan.views))
    assert list(capture_counts(plan).values()) == expected.tolist()


@pytest.mark.parametrize("n_objects,n_captures", [(10, 19), (10, 31)])
def test_impossible_view_counts_are_refused(n_objects, n_captures):
    with pytest.raises(ValueError, match="views per object"):
        plan_dataset(n_objects, n_captures, 0)


def test_min_per_type_keeps_that_many_objects_of_every_type():
    n_types = len(CATALOGUE)
    plan = plan_dataset(3 * n_types + 10, 2 * (3 * n_types + 10), 5, iterations=3000, min_per_type=3)
    per_type = {t: sum(i.type == t for i in plan.instances) for t in CATALOGUE}
    assert all(v >= 3 for v in per_type.values()), per_type
    # the default (1) is the plan as before: every type at least once
    one = plan_dataset(n_types + 5, 2 * (n_types + 5), 5, iterations=3000)
    assert one == plan_dataset(n_types + 5, 2 * (n_types + 5), 5, iterations=3000, min_per_type=1)
    assert {i.type for i in one.instances} == set(CATALOGUE)


@pytest.mark.parametrize("n_objects,min_per_type,match", [(60, 2, f"needs n_objects >= {2 * len(CATALOGUE)}"),
                                                          (200, 0, "expected 1 to"), (200, 17, "expected 1 to")])
def test_min_per_type_out_of_range_is_refused(n_objects, min_per_type, match):
    with pytest.raises(ValueError, match=match):
        plan_dataset(n_objects, 2 * n_objects, 0, min_per_type=min_per_type)
