"""Global shape groups on ray-cast single views with known answers."""

import numpy as np
import pytest

from affordlearn.geometry.plane import fit_table_plane, height_above_plane, table_frame
from affordlearn.geometry.primitives import primitive_scores
from affordlearn.geometry.shape import convex_hull_volume, principal_elongation, table_aligned_box
from affordlearn.geometry.voxel import estimate_normals, voxel_downsample


def _grid(xyz, voxel=0.004):
    centres, _ = voxel_downsample(xyz, voxel)
    return centres, estimate_normals(centres, 2 * voxel)


@pytest.mark.parametrize("shape, index", [("cylinder", 0), ("sphere", 1), ("box", 2)])
def test_each_primitive_scores_highest_on_its_own_shape(views, shape, index):
    xyz, _, plane, _ = views[shape]
    centres, normals = _grid(xyz)
    scores = primitive_scores(centres, normals, plane, seed=0)
    assert int(np.argmax(scores)) == index, scores
    assert scores[index] > 0.85
    assert np.all((scores >= 0) & (scores <= 1))


def test_primitive_scores_are_reproducible_and_seeded(views):
    xyz, _, plane, _ = views["cylinder"]
    centres, normals = _grid(xyz)
    a = primitive_scores(centres, normals, plane, seed=3)
    b = primitive_scores(centres, normals, plane, seed=3)
    np.testing.assert_array_equal(a, b)


def test_convex_hull_volume_of_box_and_cylinder_within_15_percent(views):
    xyz, _, plane, _ = views["box"]
    assert convex_hull_volume(xyz, plane) == pytest.approx(0.10 * 0.06 * 0.15, rel=0.15)
    xyz, _, plane, _ = views["cylinder"]
    assert convex_hull_volume(xyz, plane) == pytest.approx(np.pi * 0.04**2 * 0.12, rel=0.15)


def test_box_dimensions_within_1cm(views):
    xyz, _, plane, _ = views["box"]
    sides, _, height = table_aligned_box(xyz, plane)
    np.testing.assert_allclose(sides, [0.15, 0.10, 0.06], atol=0.01)
    assert height == pytest.approx(0.15, abs=0.01)


def test_thin_rod_elongation_below_0_2_and_sphere_round(views):
    xyz, _, _, _ = views["rod"]
    assert np.all(principal_elongation(xyz) < 0.2)
    xyz, _, _, _ = views["sphere"]
    assert principal_elongation(xyz)[0] > 0.8  # a sphere's view is a round cap: two equal axes


def test_degenerate_clouds_give_finite_zeros():
    one = np.array([[0.0, 0.0, 0.7]])
    plane = np.array([0.0, -0.7071, -0.7071, 0.5])
    plane[:3] /= np.linalg.norm(plane[:3])
    assert convex_hull_volume(one, plane) == 0.0
    np.testing.assert_array_equal(principal_elongation(one), [0.0, 0.0])
    flat = np.array([[0, 0, 0.7], [0.1, 0, 0.7], [0, 0.1, 0.7], [0.1, 0.1, 0.7]], dtype=float)
    table = np.array([0.0, 0.0, -1.0, 0.7])  # the points lie on the table: no volume
    assert convex_hull_volume(flat, table) == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.isfinite(primitive_scores(one, -one / 0.7, plane)))


def test_plane_ransac_recovers_a_known_plane_with_clutter():
    rng = np.random.default_rng(0)
    frame_plane = np.array([0.0, -0.6, -0.8, 0.6])  # unit normal, towards the camera (d > 0)
    uv = rng.uniform(-0.4, 0.4, size=(5000, 2))
    axes = table_frame(frame_plane)
    origin = -frame_plane[3] * frame_plane[:3]
    table = origin + uv @ axes[:2] + rng.normal(0, 0.002, size=(5000, 1)) * frame_plane[:3]
    clutter = origin + rng.uniform(-0.1, 0.1, size=(1500, 3)) + 0.1 * frame_plane[:3]
    xyz = np.concatenate([table, clutter])
    plane, inliers = fit_table_plane(xyz, 0.01, 300, seed=0)
    assert plane[3] > 0
    assert abs(plane[:3] @ frame_plane[:3]) > 0.999
    assert plane[3] == pytest.approx(0.6, abs=0.003)
    assert inliers[:5000].mean() > 0.99
    h = height_above_plane(clutter, plane)
    assert np.median(h) == pytest.approx(0.1, abs=0.01)  # positive: the camera's side
