"""The object catalogue: enough types, every affordance on several types, labels from the object."""

import numpy as np
import pytest

from affordlearn.synth import catalogue as C
from affordlearn.synth import meshes as M
from affordlearn.synth.catalogue import AFFORDANCES, CATALOGUE, PAPER_COUNTS, build_parts, sample_instance
from affordlearn.synth.materials import MATERIALS


def variant_labels(t):
    """Every label set a type can produce over its flags and materials."""
    out = set()
    names = list(t.flags)
    for bits in range(2 ** len(names)):
        flags = {n: bool(bits >> k & 1) for k, n in enumerate(names)}
        for m in t.materials:
            out.add(t.labels(flags, m))
    return out


def test_at_least_25_types_with_valid_materials():
    assert len(CATALOGUE) >= 25
    for t in CATALOGUE.values():
        assert set(t.materials) <= set(MATERIALS), t.name
        for lo, hi in t.params.values():
            assert lo < hi


def test_affordance_order_is_alphabetical_and_matches_paper_table():
    assert list(AFFORDANCES) == sorted(AFFORDANCES) and len(AFFORDANCES) == 23
    assert set(PAPER_COUNTS) == set(AFFORDANCES)


def test_every_affordance_is_carried_by_at_least_two_types():
    carriers = {a: set() for a in AFFORDANCES}
    for t in CATALOGUE.values():
        for labels in variant_labels(t):
            for a in labels:
                carriers[a].add(t.name)
    thin = {a: sorted(c) for a, c in carriers.items() if len(c) < 2}
    assert not thin


def test_instance_variation_changes_affordances_as_in_real_life():
    cup = CATALOGUE["Cup"]
    with_handle = cup.labels({"handle": True}, "porcelain")
    without = cup.labels({"handle": False}, "porcelain")
    assert {"hanging", "loop_grasping"} <= with_handle - without
    assert "stacking" in without - with_handle
    bottle = CATALOGUE["Bottle"]
    assert "opening" in bottle.labels({"cap": True}, "glass") - bottle.labels({"cap": False}, "glass")
    assert "squeezing" in bottle.labels({"cap": True}, "plastic") - bottle.labels({"cap": True}, "glass")


def test_unknown_affordance_in_a_rule_is_caught():
    from dataclasses import replace

    bad = replace(CATALOGUE["Ball"], affords="playing flying")
    with pytest.raises(ValueError, match="flying"):
        bad.labels({}, "plastic")


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_every_type_builds_a_plausible_object(name):
    rng = np.random.default_rng(5)
    inst = sample_instance(name, rng)
    parts = build_parts(inst)
    v = np.vstack([p.mesh.vertices for p in parts])
    assert np.isfinite(v).all()
    assert v[:, 2].min() == pytest.approx(0.0, abs=1e-9)  # resting on the table
    extent = v.max(axis=0) - v.min(axis=0)
    assert 0.005 <= extent.min() and extent.max() <= 0.5, extent
    for p in parts:
        assert p.material in MATERIALS
        assert p.mesh.triangles.min() >= 0 and p.mesh.triangles.max() < len(p.mesh.vertices)
    assert inst.material in CATALOGUE[name].materials


def test_forcing_a_material_the_type_never_has_is_refused():
    with pytest.raises(ValueError):
        sample_instance("Knife", np.random.default_rng(0), material="glass")


def test_sampling_is_seeded():
    a = sample_instance("Mug", np.random.default_rng(3))
    b = sample_instance("Mug", np.random.default_rng(3))
    assert a == b


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_the_labelled_material_is_on_the_object(name):
    for material in CATALOGUE[name].materials:
        inst = sample_instance(name, np.random.default_rng(1), material=material)
        assert any(p.material == material for p in build_parts(inst)), (name, material)


def test_part_bound_affordances_have_their_parts():
    """The parts conf/project.yaml binds an affordance to exist on every object that has it, so the
    lift of handle_grasping, cutting and loop_grasping is measured on every positive object."""
    from omegaconf import OmegaConf

    from affordlearn.stages._common import CONF_DIR

    bound = OmegaConf.load(f"{CONF_DIR}/project.yaml").project.part_bound
    assert set(bound) >= {"handle_grasping", "cutting", "loop_grasping"}
    assert all(set(parts) <= set(C.PART_NAMES) for parts in bound.values())
    rng = np.random.default_rng(7)
    for name in C.CATALOGUE:
        for _ in range(6):
            inst = C.sample_instance(name, rng)
            names = {p.name for p in C.build_parts(inst)}
            assert names <= set(C.PART_NAMES)
            for affordance in ("handle_grasping", "cutting", "loop_grasping"):
                if affordance in inst.labels:
                    assert names & set(bound[affordance]), (name, affordance, names)


def test_unknown_part_name_is_caught():
    inst = C.sample_instance("Block", np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown part name"):
        C._part(M.box((0.1, 0.1, 0.1), (0, 0, 0.05)), inst, name="handel")


#: The instance flags of doa-rgbd's objects, read off their images: the turner's handle ends in a
#: hanging hole (labelled hanging, as AFFORDANCES.md says), and so does the putty knife's. Every other
#: doa-rgbd object's rule has no flag that changes labels.
DOA_FLAGS = {"Scraper": {"hole": True}, "Trowel": {"hole": True}}


def test_catalogue_rule_of_every_doa_rgbd_category_gives_its_labels_row():
    import pandas as pd

    from affordlearn.synth.catalogue import AFFORDANCES
    from tests.conftest import DOA, need_shared

    labels = pd.read_csv(need_shared(DOA / "labels.csv"))
    by_category = {t.category: t for t in CATALOGUE.values()}
    assert list(labels.columns[3:]) == list(AFFORDANCES)
    for _, row in labels.iterrows():
        assert row["category"] in by_category, f"no catalogue type for doa-rgbd category {row['category']}"
        kind = by_category[row["category"]]
        assert row["material"] in kind.materials, (row["object"], row["material"])
        got = kind.labels(DOA_FLAGS.get(row["object"], {}), row["material"])
        expected = {a for a in AFFORDANCES if int(row[a]) == 1}
        assert got == expected, f"{row['object']}: extra {sorted(got - expected)}, missing {sorted(expected - got)}"


def test_vocabulary_fixes_follow_affordances_md():
    # a capped bottle's cap comes off upwards; a lidded saucepan stores like a lidded pot
    assert "lifting_top" in CATALOGUE["Bottle"].labels({"cap": True}, "plastic")
    assert "lifting_top" not in CATALOGUE["Bottle"].labels({"cap": False}, "plastic")
    assert "containing" in CATALOGUE["Saucepan"].labels({"lid": True}, "metal")
    assert "containing" not in CATALOGUE["Saucepan"].labels({"lid": False}, "metal")
    saw = CATALOGUE["Saw"].labels({}, "metal")
    assert saw == {"cutting", "handle_grasping", "hanging", "loop_grasping", "tool"}


def test_saw_is_long_flat_and_saw_sized():
    rng = np.random.default_rng(3)
    for _ in range(5):
        parts = build_parts(sample_instance("Saw", rng))
        v = np.vstack([p.mesh.vertices for p in parts])
        extent = v.max(axis=0) - v.min(axis=0)
        assert 0.35 <= extent[0] <= 0.5      # blade plus grip: 35-50 cm
        assert 0.08 <= extent[1] <= 0.14     # heel or grip height
        assert extent[2] <= 0.03             # lying flat
