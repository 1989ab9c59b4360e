"""The support plane directly under the object: a raised platform on a table, a box on a table."""

from __future__ import annotations

import numpy as np
import pytest

from affordlearn.geometry.segment import segment_given_mask, segment_on_support, support_top
from tests.geometry.scenes import FOCAL, HEIGHT, WIDTH, box, cylinder, look_at

o3d = pytest.importorskip("open3d")
K = {"fx": FOCAL, "fy": FOCAL, "cx": WIDTH / 2, "cy": HEIGHT / 2, "depth_scale": 1000.0, "depth_max_m": 2.0}


def platform_scene(height: float, azimuth: float, object_mesh=None):
    """Depth (mm) and the object's true mask: ``object_mesh`` standing on a 40 x 40 cm platform
    ``height`` high on a 1.2 m table (the table top at z = -height, the platform top at z = 0)."""
    scene = o3d.t.geometry.RaycastingScene()
    table = o3d.geometry.TriangleMesh.create_box(1.2, 1.2, 0.02)
    table.translate([-0.6, -0.6, -height - 0.02])
    platform = o3d.geometry.TriangleMesh.create_box(0.4, 0.4, height)
    platform.translate([-0.2, -0.2, -height])
    for mesh in (table, platform):
        scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    obj_id = scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(object_mesh)) if object_mesh else -1
    el, az = np.deg2rad(50.0), np.deg2rad(azimuth)
    eye = np.array([0, 0, 0.05]) + 0.8 * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    ext = look_at(eye, np.array([0.0, 0.0, 0.05]))
    intr = np.array([[FOCAL, 0, WIDTH / 2], [0, FOCAL, HEIGHT / 2], [0, 0, 1.0]])
    hit = scene.cast_rays(scene.create_rays_pinhole(o3d.core.Tensor(intr), o3d.core.Tensor(ext), WIDTH, HEIGHT))
    t = hit["t_hit"].numpy()
    rays = scene.create_rays_pinhole(o3d.core.Tensor(intr), o3d.core.Tensor(ext), WIDTH, HEIGHT).numpy()
    world = rays[..., :3] + np.where(np.isfinite(t), t, 0.0)[..., None] * rays[..., 3:]
    z = (world @ ext[:3, :3].T + ext[:3, 3])[..., 2]
    depth = np.where(np.isfinite(t), np.round(z * 1000), 0).astype(np.uint16)
    return depth, np.isfinite(t) & (hit["geometry_ids"].numpy() == obj_id)


def iou(mask, truth):
    return (mask & truth).sum() / (mask | truth).sum()


@pytest.mark.parametrize("height,azimuth", [(0.05, 20.0), (0.10, 140.0), (0.15, 250.0)])
def test_object_on_a_raised_platform_is_segmented_not_the_platform(height, azimuth):
    depth, truth = platform_scene(height, azimuth, cylinder(0.04, 0.12))
    seg = segment_on_support(depth, K, seed=0)
    assert iou(seg.mask > 0, truth) > 0.8
    camera_height = 0.05 + 0.8 * np.sin(np.deg2rad(50.0))  # above the platform top (z = 0)
    assert seg.plane[3] == pytest.approx(camera_height, abs=0.005)
    # against the largest plane (the table) the segment is platform and object together
    largest = segment_on_support(depth, K, seed=0, support_levels=0)
    assert largest.plane[3] == pytest.approx(camera_height + height, abs=0.005)
    assert iou(largest.mask > 0, truth) < 0.3 and (largest.mask > 0).sum() > 3 * truth.sum()


def test_a_flat_topped_object_with_nothing_on_it_stays_the_object():
    depth, truth = platform_scene(0.0001, 30.0, box(0.25, 0.18, 0.06, yaw_deg=15.0))  # a low box on the table
    seg = segment_on_support(depth, K, seed=0)
    assert support_top(seg) is not None  # its top is a support candidate ...
    assert iou(seg.mask > 0, truth) > 0.8  # ... but nothing stands on it: the box stays the object


def test_given_mask_keeps_the_mask_and_fits_the_plane_round_it():
    depth, truth = platform_scene(0.10, 60.0, cylinder(0.04, 0.12))
    seg = segment_given_mask(depth, K, truth, seed=0)
    assert np.array_equal(seg.mask > 0, truth)
    assert not seg.filled.any() and len(seg.xyz) == int((truth & (depth > 0)).sum())
    # the plane is the platform's top (the surface round the mask), so the cylinder is 12 cm tall above it
    heights = seg.xyz @ seg.plane[:3] + seg.plane[3]
    assert heights.max() == pytest.approx(0.12, abs=0.01) and heights.min() == pytest.approx(0.0, abs=0.01)


def tray(w=0.30, d=0.22, base=0.02, wall_h=0.05, wall_t=0.01, yaw_deg=10.0):
    """An open tray: a ``base`` thick floor plate with four walls ``wall_h`` high round it."""
    parts = [box(w, d, base, yaw_deg=0.0)]
    for (bw, bd, x, y) in ((w, wall_t, 0, (d - wall_t) / 2), (w, wall_t, 0, -(d - wall_t) / 2),
                           (wall_t, d, (w - wall_t) / 2, 0), (wall_t, d, -(w - wall_t) / 2, 0)):
        wall = box(bw, bd, base + wall_h, yaw_deg=0.0)
        wall.translate([x, y, 0])
        parts.append(wall)
    mesh = parts[0]
    for part in parts[1:]:
        mesh += part
    mesh.rotate(mesh.get_rotation_matrix_from_xyz((0, 0, np.deg2rad(yaw_deg))), center=(0, 0, 0))
    return mesh


@pytest.mark.parametrize("azimuth", [30.0, 200.0])
def test_a_container_floor_is_not_a_support(azimuth):
    # the tray's floor is a flat, raised, large patch like a platform's top, but walls rise round it
    depth, truth = platform_scene(0.0001, azimuth, tray())
    seg = segment_on_support(depth, K, seed=0)
    assert iou(seg.mask > 0, truth) > 0.8  # the whole tray, not its walls alone
    assert support_top(seg) is None


@pytest.mark.parametrize("height,azimuth", [(0.05, 20.0), (0.10, 0.0)])
def test_an_object_at_the_edge_of_a_platform_is_still_on_a_support(height, azimuth):
    # the object rises over one stretch of the top's border: one or two sectors, not walls
    tall_box = box(0.06, 0.06, 0.20, yaw_deg=0.0)
    tall_box.translate([0.17, 0.0, 0.0])  # its outer face 3 cm inside the platform's edge (x = 0.2)
    depth, truth = platform_scene(height, azimuth, tall_box)
    seg = segment_on_support(depth, K, seed=0)
    assert iou(seg.mask > 0, truth) > 0.8
