"""Procedural meshes: closed shells with the right size and volume, unit normals."""

import numpy as np
import pytest

from affordlearn.synth import meshes as M


def signed_volume(mesh: M.Mesh) -> float:
    """Divergence theorem over the triangles (exact for a closed, consistently wound shell)."""
    v = mesh.vertices[mesh.triangles]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6)


def test_cylinder_volume_and_bounds():
    m = M.cylinder(0.04, 0.1, segments=256)
    assert abs(abs(signed_volume(m)) - np.pi * 0.04**2 * 0.1) / (np.pi * 0.04**2 * 0.1) < 1e-3
    lo, hi = m.bounds
    np.testing.assert_allclose(lo, [-0.04, -0.04, 0], atol=1e-4)
    np.testing.assert_allclose(hi, [0.04, 0.04, 0.1], atol=1e-4)


def test_sphere_volume():
    m = M.sphere(0.05, rings=64, segments=128)
    assert abs(abs(signed_volume(m)) - 4 / 3 * np.pi * 0.05**3) / (4 / 3 * np.pi * 0.05**3) < 5e-3


def test_box_volume_and_centre():
    m = M.box((0.1, 0.2, 0.3), (1, 2, 3))
    assert abs(signed_volume(m)) == pytest.approx(0.006, rel=1e-9)
    np.testing.assert_allclose(m.vertices.mean(axis=0), [1, 2, 3])


def test_closed_torus_volume():
    # Pappus: 2 pi R * pi r^2
    m = M.torus_arc(0.05, 0.01, steps=200, segments=64)
    assert abs(abs(signed_volume(m)) - 2 * np.pi**2 * 0.05 * 0.01**2) / (2 * np.pi**2 * 0.05 * 0.01**2) < 5e-3


def test_extrude_area_times_thickness():
    square = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    assert abs(signed_volume(M.extrude(square, 0.02))) == pytest.approx(0.1 * 0.1 * 0.02, rel=1e-9)


def test_rotation_is_orthonormal_and_turns_x_to_y():
    r = M.rotation("z", np.pi / 2)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_merge_keeps_owner_of_each_triangle():
    a, b = M.box((1, 1, 1)), M.cylinder(0.1, 0.2, 8)
    merged, owner = M.merge([a, b])
    assert len(merged.triangles) == len(a.triangles) + len(b.triangles)
    assert (owner[: len(a.triangles)] == 0).all() and (owner[len(a.triangles):] == 1).all()
    assert merged.triangles.max() == len(merged.vertices) - 1


def test_vertex_normals_point_outward_on_a_sphere():
    m = M.sphere(1.0, 16, 32)
    n = M.vertex_normals(m)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1, atol=1e-9)
    radial = m.vertices / np.linalg.norm(m.vertices, axis=1, keepdims=True)
    # Consistent winding: every normal is (anti-)parallel to the radius with the same sign.
    cos = np.sum(n * radial, axis=1)
    assert (np.abs(cos) > 0.95).mean() > 0.95 and (np.sign(cos[np.abs(cos) > 0.95]) == np.sign(cos[0])).all()


def test_extrude_with_hole_volume_is_the_plate_less_the_hole():
    outline = M.rounded_rect(0.04, 0.024, 0.008, steps=64)
    plate_area = 0.04 * 0.024 - (4 - np.pi) * 0.008**2
    m = M.extrude_with_hole(outline, (0.005, 0.0), (0.009, 0.004), 0.016, n=512)
    # Divergence theorem: a consistently outward shell, so the signed volume is positive.
    assert signed_volume(m) == pytest.approx((plate_area - np.pi * 0.009 * 0.004) * 0.016, rel=2e-3)
    lo, hi = m.bounds
    np.testing.assert_allclose(lo, [-0.02, -0.012, -0.008], atol=1e-4)
    np.testing.assert_allclose(hi, [0.02, 0.012, 0.008], atol=1e-4)


def test_extrude_with_hole_lets_a_ray_through_the_hole_only():
    o3d = pytest.importorskip("open3d")
    m = M.extrude_with_hole(M.rounded_rect(0.04, 0.024, 0.008), (0.005, 0.0), (0.006, 0.006), 0.01)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(m.vertices.astype(np.float32)), o3d.core.Tensor(m.triangles.astype(np.uint32)))
    # Straight down onto the hole's centre, onto the solid beside it, and beside the plate.
    rays = np.array([[0.005, 0, 1, 0, 0, -1], [-0.012, 0, 1, 0, 0, -1], [0.03, 0, 1, 0, 0, -1]], np.float32)
    t_hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
    assert np.isinf(t_hit[0]) and np.isinf(t_hit[2])
    assert t_hit[1] == pytest.approx(1 - 0.005, abs=1e-5)


def test_extrude_with_hole_refuses_a_hole_wider_than_the_plate():
    with pytest.raises(ValueError, match="does not fit"):
        M.extrude_with_hole(M.rounded_rect(0.04, 0.024, 0.008), (0.0, 0.0), (0.009, 0.013), 0.01)
