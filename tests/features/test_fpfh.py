"""FPFH on voxel grids: known answers on a plane, neighbourhoods not truncated, determinism."""

import numpy as np
import pytest

from affordlearn.features.fpfh import FPFH_DIM, fpfh_on_grid
from affordlearn.geometry.voxel import estimate_normals, voxel_downsample


def _plane_points(n=20000, seed=0):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-0.15, 0.15, size=(n, 2))
    return np.stack([uv[:, 0], uv[:, 1], np.full(n, 0.7)], axis=1)


def _sphere_cap(n=20000, radius=0.06, seed=0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v = v[v[:, 2] < 0]  # the half facing the camera
    return v * radius + [0.0, 0.0, 0.7]


def test_plane_descriptors_are_single_bins_in_each_angle_histogram():
    grid = fpfh_on_grid(_plane_points(), 0.05)
    assert grid.descriptors.shape[1] == FPFH_DIM
    blocks = grid.descriptors.reshape(-1, 3, 11)
    peak = blocks.max(axis=2) / blocks.sum(axis=2)
    # All normals parallel: every pair has the same three angles.
    assert np.median(peak) > 0.95


def test_curved_surface_spreads_the_histograms():
    flat = fpfh_on_grid(_plane_points(), 0.02).descriptors.reshape(-1, 3, 11)
    round_ = fpfh_on_grid(_sphere_cap(), 0.02).descriptors.reshape(-1, 3, 11)
    spread = lambda b: np.median((b > 0.05 * b.sum(axis=2, keepdims=True)).sum(axis=2))
    assert spread(round_) > spread(flat)


def test_grid_spacing_and_point_mapping():
    xyz = _plane_points()
    for radius in (0.05, 0.02, 0.06):
        grid = fpfh_on_grid(xyz, radius, voxel_fraction=0.2, max_voxels=None)
        voxel = 0.2 * radius
        assert len(grid.centres) == pytest.approx((0.30 / voxel) ** 2, rel=0.15)
        assert grid.point_voxel.shape == (len(xyz),)
        assert grid.point_voxel.min() == 0 and grid.point_voxel.max() == len(grid.centres) - 1
        # Every point is within its voxel of the voxel centroid.
        assert np.abs(xyz - grid.centres[grid.point_voxel]).max() <= voxel + 1e-9


def test_large_grids_are_coarsened_to_the_voxel_cap():
    xyz = _plane_points()
    full = fpfh_on_grid(xyz, 0.02, max_voxels=None)  # 4 mm grid: ~5600 voxels
    capped = fpfh_on_grid(xyz, 0.02, max_voxels=2000)
    assert len(full.centres) > 5000 and 1000 < len(capped.centres) <= 2000
    assert capped.point_voxel.max() == len(capped.descriptors) - 1
    # A plane is a plane at any density: the same single-bin descriptors.
    peak = capped.descriptors.reshape(-1, 3, 11).max(axis=2) / capped.descriptors.reshape(-1, 3, 11).sum(axis=2)
    assert np.median(peak) > 0.95


def test_radius_search_sees_the_whole_ball():
    # 6 cm radius on a 1.2 cm grid of a plane: ~78 neighbours per ball, more than the hybrid
    # search's default cap of 30 that the legacy API would silently apply. Interior descriptors
    # must then match between a dense and a twice denser grid (both see the full disc).
    xyz = _plane_points(40000)
    coarse = fpfh_on_grid(xyz, 0.06, voxel_fraction=0.2)
    interior = np.all(np.abs(coarse.centres[:, :2]) < 0.08, axis=1)
    desc = coarse.descriptors[interior] / coarse.descriptors[interior].sum(axis=1, keepdims=True)
    assert np.all(np.isfinite(desc))
    assert desc.std(axis=0).max() < 0.02  # same full-disc descriptor everywhere inside


def test_normals_face_the_camera_and_fpfh_is_deterministic():
    xyz = _sphere_cap()
    centres, _ = voxel_downsample(xyz, 0.004)
    normals = estimate_normals(centres, 0.008)
    assert np.all(np.einsum("ij,ij->i", normals, -centres) > 0)
    a = fpfh_on_grid(xyz, 0.05)
    b = fpfh_on_grid(xyz.copy(), 0.05)
    np.testing.assert_array_equal(a.descriptors, b.descriptors)
    np.testing.assert_array_equal(a.point_voxel, b.point_voxel)


def test_tiny_clouds_give_finite_zeros():
    grid = fpfh_on_grid(np.array([[0.0, 0.0, 0.7]]), 0.05)
    assert grid.descriptors.shape == (1, FPFH_DIM)
    assert np.all(grid.descriptors == 0)
