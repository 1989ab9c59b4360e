"""The named feature vector: group table, assembly on rendered captures, bad input."""

from dataclasses import replace

import numpy as np
import pytest

from affordlearn.features.material import MATERIAL_GROUP_CLASSES, MaterialClassifier
from affordlearn.features.vector import (
    FeatureParams,
    assemble_vector,
    column_names,
    describe_capture,
    fit_codebooks,
    group_table,
    point_group_names,
)
from affordlearn.geometry.segment import segment_object
from tests.geometry.scenes import box, cylinder, intrinsics_dict, render_view, scene_rgb, sphere

PAPER_WIDTHS = {
    "volume": 1, "shape_primitive": 3, "elongation": 2, "dimensions": 3, "intensity_grad1": 11,
    "intensity_grad2": 11, "intensity_grad3": 11, "brightness": 11, "color_quantization": 32,
    "color_stats": 3, "fpfh_r5cm": 40, "fpfh_r2cm": 20, "fpfh_r6cm": 40, "hog": 40, "material": 6,
}
# Small codebooks: three test captures have too few descriptors for the paper's 40 words.
SMALL = FeatureParams(fpfh_words=(6, 6, 6), hog_words=6)


def test_group_table_is_the_papers_234_columns_in_order():
    groups = group_table(FeatureParams(), n_materials=6)
    assert [g.name for g in groups] == list(PAPER_WIDTHS)
    assert {g.name: g.width for g in groups} == PAPER_WIDTHS
    assert groups[-1].stop == 234
    assert all(a.stop == b.start for a, b in zip(groups, groups[1:]))
    columns = column_names(groups)
    assert len(columns) == len(set(columns)) == 234
    assert columns[0] == "volume[0]" and columns[-1] == "material[5]" and "fpfh_r2cm[19]" in columns
    point_based = {g.name for g in groups if g.point_based}
    assert point_based == set(point_group_names(FeatureParams()))
    assert "hog" not in point_based and "color_stats" not in point_based


def test_material_group_has_one_column_per_class():
    assert group_table(FeatureParams(), n_materials=5)[-1].width == 5


@pytest.fixture(scope="module")
def captures():
    """Three rendered captures (cylinder, box, sphere) segmented like the stage does."""
    out = []
    for k, (mesh, colour) in enumerate([(cylinder(), (200, 40, 30)), (box(), (230, 200, 40)), (sphere(), (60, 160, 60))]):
        _, pixel, _, depth = render_view(mesh, with_table=True)
        rgb = scene_rgb(depth, pixel, colour, seed=k)
        seg = segment_object(depth, intrinsics_dict(), rgb=rgb)
        out.append((seg, rgb))
    return out


@pytest.fixture(scope="module")
def material():
    rng = np.random.default_rng(0)
    images, labels = [], []
    for name, base in [("metal", 180), ("plastic", 60)]:
        for _ in range(4):
            img = np.clip(base + rng.normal(0, 30, (64, 64, 3)), 0, 255).astype(np.uint8)
            images.append(img)
            labels.append(name)
    return MaterialClassifier(n_pca=8, n_gmm=2).fit(images, labels, seed=0)


@pytest.fixture(scope="module")
def described(captures):
    return [describe_capture(s.xyz, s.pixel, s.plane, rgb, s.mask, SMALL, seed=0) for s, rgb in captures]


def test_vectors_have_group_widths_finite_values_and_known_geometry(described, material):
    books = fit_codebooks(described, SMALL, seed=0)
    groups = group_table(SMALL, len(material.classes_))
    crops = [d.crop for d in described]
    scores = material.decision_scores(crops)
    names = {g.name: g for g in groups}
    for desc, score, truth in zip(described, scores, ["cylinder", "box", "sphere"]):
        x, codes = assemble_vector(desc, books, score, groups, SMALL)
        assert x.shape == (groups[-1].stop,)
        assert np.all(np.isfinite(x))
        for g in groups:
            assert x[g.start : g.stop].shape == (g.width,)
        for g in ("intensity_grad1", "brightness", "color_quantization", "fpfh_r5cm", "hog"):
            assert x[names[g].start : names[g].stop].sum() == pytest.approx(1.0)
        prim = x[names["shape_primitive"].start : names["shape_primitive"].stop]
        assert int(np.argmax(prim)) == ["cylinder", "sphere", "box"].index(truth)
        for g in point_group_names(SMALL):
            assert codes[g].shape == (desc.n_points,) and codes[g].dtype == np.int16
            assert codes[g].min() >= -1 and codes[g].max() < names[g].width
        # Points lie inside the mask, so their pixel bins are all defined.
        assert codes["color_quantization"].min() >= 0 and codes["fpfh_r2cm"].min() >= 0
    box_x, _ = assemble_vector(described[1], books, scores[1], groups, SMALL)
    dims = box_x[names["dimensions"].start : names["dimensions"].stop]
    np.testing.assert_allclose(dims, [0.15, 0.10, 0.06], atol=0.01)


def _vector(seg, rgb, books, material):
    """Both passes for one capture with given models, as the features stage runs them."""
    desc = describe_capture(seg.xyz, seg.pixel, seg.plane, rgb, seg.mask, SMALL, seed=0)
    scores = material.group_scores([desc.crop])[0]
    return assemble_vector(desc, books, scores, group_table(SMALL, len(MATERIAL_GROUP_CLASSES)), SMALL)


def test_same_input_gives_identical_features(captures, material):
    seg, rgb = captures[0]
    descs = [describe_capture(s.xyz, s.pixel, s.plane, r, s.mask, SMALL, seed=0) for s, r in captures]
    books = fit_codebooks(descs, SMALL, seed=0)
    a = _vector(seg, rgb, books, material)
    copied = replace(seg, xyz=seg.xyz.copy(), pixel=seg.pixel.copy(), plane=seg.plane.copy(), mask=seg.mask.copy())
    b = _vector(copied, rgb.copy(), books, material)
    np.testing.assert_array_equal(a[0], b[0])
    for g in a[1]:
        np.testing.assert_array_equal(a[1][g], b[1][g])
    again = fit_codebooks(descs, SMALL, seed=0)
    for name in books:
        np.testing.assert_array_equal(books[name], again[name])


@pytest.mark.parametrize("n_points, message", [(1, "only 1 point"), (0, "only 0 point")])
def test_too_few_points_is_a_one_line_reason(captures, n_points, message):
    seg, rgb = captures[0]
    with pytest.raises(ValueError, match=message):
        describe_capture(seg.xyz[:n_points], seg.pixel[:n_points], seg.plane, rgb, seg.mask, SMALL)


def test_nan_points_and_bad_plane_are_reasons(captures):
    seg, rgb = captures[0]
    xyz = seg.xyz.copy()
    xyz[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        describe_capture(xyz, seg.pixel, seg.plane, rgb, seg.mask, SMALL)
    with pytest.raises(ValueError, match="plane"):
        describe_capture(seg.xyz, seg.pixel, np.array([0.0, 0, 0, 1]), rgb, seg.mask, SMALL)


def test_material_group_is_the_papers_six_columns_whatever_the_model_knows(captures, material):
    # A two-class material folder still gives the paper's 6 columns in its order (234 in all with
    # the paper's settings); the classes it has no images of are constant 0 columns.
    seg, rgb = captures[0]
    descs = [describe_capture(s.xyz, s.pixel, s.plane, r, s.mask, SMALL, seed=0) for s, r in captures]
    books = fit_codebooks(descs, SMALL, seed=0)
    x, _ = _vector(seg, rgb, books, material)
    groups = {g.name: g for g in group_table(SMALL, len(MATERIAL_GROUP_CLASSES))}
    assert x.shape == (groups["material"].stop,) and groups["material"].width == 6
    scores = material.decision_scores([descs[0].crop])[0]
    block = x[groups["material"].start:groups["material"].stop]
    for j, name in enumerate(MATERIAL_GROUP_CLASSES):
        expected = scores[material.classes_.index(name)] if name in material.classes_ else 0.0
        assert block[j] == expected, name
    assert group_table(FeatureParams(), len(MATERIAL_GROUP_CLASSES))[-1].stop == 234


def test_the_crop_the_cnn_and_material_classifier_see_is_the_padded_mask_box(captures):
    from pathlib import Path

    import yaml

    from affordlearn.features.crop import object_crop

    seg, rgb = captures[1]  # the box: its image box is not square, and the crop keeps that
    described = describe_capture(seg.xyz, seg.pixel, seg.plane, rgb, seg.mask, SMALL, seed=0)
    np.testing.assert_array_equal(described.crop, object_crop(rgb, seg.mask, pad=0.1))
    assert described.crop.shape[0] != described.crop.shape[1]
    conf = yaml.safe_load((Path(__file__).parents[2] / "affordlearn/conf/features/default.yaml").read_text())
    assert conf["crop_pad"] == FeatureParams().crop_pad == 0.1  # the config's default is the dataclass's


def test_a_config_holding_a_retired_settings_other_value_is_refused():
    from pathlib import Path

    import yaml

    from affordlearn.errors import AffordlearnError

    conf = yaml.safe_load((Path(__file__).parents[2] / "affordlearn/conf/features/default.yaml").read_text())
    # what an artifact made before the retirement holds: its kept values are today's features
    assert FeatureParams.from_config({**conf, "crop_background": "keep", "crop_shape": "box"}) == FeatureParams.from_config(conf)
    with pytest.raises(AffordlearnError, match=r"^features.crop_shape=square: retired .* experiments-2026-12\); today's features use box$"):
        FeatureParams.from_config({**conf, "crop_shape": "square"})
    with pytest.raises(AffordlearnError, match=r"^features.crop_background=neutral: retired"):
        FeatureParams.from_config({**conf, "crop_background": "neutral"})
