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
