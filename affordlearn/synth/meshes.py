"""Procedural triangle meshes: lathe profiles, boxes, swept tubes, extrusions.

Every builder returns a :class:`Mesh` in metres in its own frame. Winding is not relied on
(the renderer orients normals towards the camera), so builders only need closed-looking shells
that a ray caster hits where a real object's surface would be.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """Vertices (n x 3, float64, metres) and triangles (m x 3, int32 vertex indices)."""

    vertices: np.ndarray
    triangles: np.ndarray

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


def rotation(axis: str | np.ndarray, angle: float) -> np.ndarray:
    """3x3 rotation matrix about ``axis`` ("x", "y", "z" or a vector) by ``angle`` radians."""
    if isinstance(axis, str):
        axis = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}[axis]
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) * c + s * k + (1 - c) * np.outer(a, a)


def transform(mesh: Mesh, rot: np.ndarray | None = None, shift=(0.0, 0.0, 0.0)) -> Mesh:
    """Rotate then translate a mesh."""
    v = mesh.vertices if rot is None else mesh.vertices @ np.asarray(rot).T
    return Mesh(v + np.asarray(shift, float), mesh.triangles)


def scale(mesh: Mesh, factors) -> Mesh:
    return Mesh(mesh.vertices * np.asarray(factors, float), mesh.triangles)


def merge(meshes: list[Mesh]) -> tuple[Mesh, np.ndarray]:
    """One mesh from many, plus the index of the source mesh of every triangle."""
    verts, tris, owner, offset = [], [], [], 0
    for i, m in enumerate(meshes):
        verts.append(m.vertices)
        tris.append(m.triangles + offset)
        owner.append(np.full(len(m.triangles), i, np.int32))
        offset += len(m.vertices)
    return Mesh(np.concatenate(verts), np.concatenate(tris).astype(np.int32)), np.concatenate(owner)


def _grid_triangles(rows: int, cols: int, wrap_cols: bool, wrap_rows: bool = False) -> np.ndarray:
    """Two triangles per cell of a rows x cols vertex grid (row-major indices)."""
    r = np.arange(rows if wrap_rows else rows - 1)
    c = np.arange(cols if wrap_cols else cols - 1)
    rr, cc = np.meshgrid(r, c, indexing="ij")
    r1 = (rr + 1) % rows
    c1 = (cc + 1) % cols
    a, b = rr * cols + cc, rr * cols + c1
    d, e = r1 * cols + cc, r1 * cols + c1
    t = np.stack([np.stack([a, b, e], -1), np.stack([a, e, d], -1)], axis=2)
    return t.reshape(-1, 3).astype(np.int32)


def lathe(profile: np.ndarray, segments: int = 48, arc: float = 2 * np.pi) -> Mesh:
    """Revolve a (radius, z) polyline about the z axis.

    A profile that starts and ends at radius 0 gives a closed shell; a cup is one polyline
    outside-up, over the rim and inside-down.
    """
    profile = np.asarray(profile, float)
    full = np.isclose(arc, 2 * np.pi)
    n_theta = segments if full else segments + 1
    theta = np.linspace(0.0, arc, n_theta, endpoint=not full)
    r, z = profile[:, 0:1], profile[:, 1:2]
    x = r * np.cos(theta)[None, :]
    y = r * np.sin(theta)[None, :]
    zz = np.broadcast_to(z, x.shape)
    verts = np.stack([x, y, zz], -1).reshape(-1, 3)
    return Mesh(verts, _grid_triangles(len(profile), n_theta, wrap_cols=full))


def cylinder(radius: float, length: float, segments: int = 32) -> Mesh:
    """Closed cylinder along z from 0 to ``length``."""
    return lathe(np.array([[0, 0], [radius, 0], [radius, length], [0, length]]), segments)


def cone_frustum(r0: float, r1: float, length: float, segments: int = 32) -> Mesh:
    """Closed frustum along z: radius ``r0`` at 0, ``r1`` at ``length``."""
    return lathe(np.array([[0, 0], [r0, 0], [r1, length], [0, length]]), segments)


def sphere(radius: float, rings: int = 16, segments: int = 32) -> Mesh:
    """Sphere centred at the origin."""
    phi = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)
    return lathe(np.stack([radius * np.cos(phi), radius * np.sin(phi)], 1), segments)


def box(size, center=(0.0, 0.0, 0.0)) -> Mesh:
    """Axis-aligned box with side lengths ``size`` centred at ``center``."""
    sx, sy, sz = np.asarray(size, float) / 2
    v = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    t = [(a, b, c) for a, b, c, d in faces] + [(a, c, d) for a, b, c, d in faces]
    return Mesh(v + np.asarray(center, float), np.array(t, np.int32))


def _frames(path: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Parallel-transport normal/binormal frames along a polyline (no twisting)."""
    if closed:
        tangent = np.roll(path, -1, 0) - np.roll(path, 1, 0)
    else:
        tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    seed = np.array([0, 0, 1.0]) if abs(tangent[0, 2]) < 0.9 else np.array([1.0, 0, 0])
    normal = np.cross(tangent[0], seed)
    normal /= np.linalg.norm(normal)
    normals = np.empty_like(path)
    for i, t in enumerate(tangent):
        normal = normal - t * np.dot(normal, t)
        normal /= np.linalg.norm(normal)
        normals[i] = normal
    return normals, np.cross(tangent, normals)


def sweep(path, radius, segments: int = 12, closed: bool = False, caps: bool = True) -> Mesh:
    """A tube of (possibly varying) ``radius`` along a 3-D polyline: handles, loops, wires."""
    path = np.asarray(path, float)
    radius = np.broadcast_to(np.asarray(radius, float), (len(path),))
    normals, binormals = _frames(path, closed)
    theta = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.cos(theta)[None, :, None] * normals[:, None, :] + np.sin(theta)[None, :, None] * binormals[:, None, :]
    verts = (path[:, None, :] + radius[:, None, None] * ring).reshape(-1, 3)
    tris = _grid_triangles(len(path), segments, wrap_cols=True, wrap_rows=closed)
    if caps and not closed:
        n = len(verts)
        verts = np.vstack([verts, path[0], path[-1]])
        k = np.arange(segments)
        k1 = (k + 1) % segments
        last = (len(path) - 1) * segments
        cap0 = np.stack([np.full(segments, n), k1, k], 1)
        cap1 = np.stack([np.full(segments, n + 1), last + k, last + k1], 1)
        tris = np.vstack([tris, cap0, cap1]).astype(np.int32)
    return Mesh(verts, tris)


def torus_arc(major: float, minor: float, start: float = 0.0, stop: float = 2 * np.pi,
              steps: int = 32, segments: int = 12) -> Mesh:
    """A torus (or an arc of one) in the xz plane centred at the origin: loop handles."""
    closed = np.isclose(stop - start, 2 * np.pi)
    a = np.linspace(start, stop, steps, endpoint=not closed)
    path = np.stack([major * np.cos(a), np.zeros_like(a), major * np.sin(a)], 1)
    return sweep(path, minor, segments, closed=closed)


def extrude(polygon, thickness: float) -> Mesh:
    """Extrude a star-shaped polygon (k x 2, in the xy plane) along z, centred on z = 0.

    Caps are fans from the polygon's centroid, so the polygon must be star-shaped about it
    (blades, spatula heads and handles all are).
    """
    poly = np.asarray(polygon, float)
    k = len(poly)
    c = poly.mean(axis=0)
    h = thickness / 2
    bottom = np.column_stack([poly, np.full(k, -h)])
    top = np.column_stack([poly, np.full(k, h)])
    verts = np.vstack([bottom, top, [[c[0], c[1], -h], [c[0], c[1], h]]])
    i = np.arange(k)
    j = (i + 1) % k
    side = np.vstack([np.stack([i, j, k + j], 1), np.stack([i, k + j, k + i], 1)])
    cap_b = np.stack([np.full(k, 2 * k), j, i], 1)
    cap_t = np.stack([np.full(k, 2 * k + 1), k + i, k + j], 1)
    return Mesh(verts, np.vstack([side, cap_b, cap_t]).astype(np.int32))


def extrude_with_hole(outline, hole_centre, hole_radii, thickness: float, n: int = 32) -> Mesh:
    """Extrude a convex outline (k x 2, xy plane) with an elliptical hole through it, along z.

    The part of a handle that a hook goes through: a flat grip with a round or slotted hole.
    The outline is resampled at ``n`` directions from ``hole_centre`` (it must be convex, or
    star-shaped about that point), and the hole, with semi-axes ``hole_radii`` (x, y), at the
    same directions, so top and bottom are quad strips between the two rings and the hole's
    wall is open to the camera.
    """
    poly = np.asarray(outline, float)
    c = np.asarray(hole_centre, float)
    rx, ry = hole_radii
    rel = poly - c
    if np.cross(rel, np.roll(rel, -1, axis=0)).sum() < 0:  # clockwise: walk it the other way
        rel = rel[::-1]
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    direction = np.stack([np.cos(theta), np.sin(theta)], 1)
    # The outline's edge each direction leaves through, then where: c + t d = p_k + s (p_k+1 - p_k).
    vertex_angle = np.mod(np.arctan2(rel[:, 1], rel[:, 0]), 2 * np.pi)
    first = int(np.argmin(vertex_angle))
    rel, vertex_angle = np.roll(rel, -first, axis=0), np.roll(vertex_angle, -first)
    k = np.searchsorted(vertex_angle, theta, side="right") - 1
    k = np.where(k < 0, len(rel) - 1, k)  # before the first vertex: the closing edge
    start, edge = rel[k], np.roll(rel, -1, axis=0)[k] - rel[k]
    r_out = np.cross(start, edge) / np.cross(direction, edge)
    outer = c + direction * r_out[:, None]
    r_in = 1 / np.sqrt((direction[:, 0] / rx) ** 2 + (direction[:, 1] / ry) ** 2)  # the ellipse along each ray
    if np.any(r_in >= r_out):
        raise ValueError("the hole does not fit inside the outline")
    inner = c + direction * r_in[:, None]
    h = thickness / 2
    rings = [np.column_stack([ring, np.full(n, z)]) for ring in (outer, inner) for z in (-h, h)]
    verts = np.vstack(rings)  # outer bottom, outer top, inner bottom, inner top: n each
    i = np.arange(n)
    j = (i + 1) % n

    def strip(a, b):  # the quads between rings a and b (offsets of n), as two triangles each
        return np.vstack([np.stack([a + i, a + j, b + j], 1), np.stack([a + i, b + j, b + i], 1)])

    def flipped(t):
        return t[:, [0, 2, 1]]

    # Outward everywhere: the outer wall away from the hole, its wall towards it, top up, bottom down.
    tris = np.vstack([strip(0, n), flipped(strip(2 * n, 3 * n)), flipped(strip(0, 2 * n)), strip(n, 3 * n)])
    return Mesh(verts, tris.astype(np.int32))


def rounded_rect(length: float, width: float, corner: float, steps: int = 4) -> np.ndarray:
    """Outline (k x 2) of a rectangle with rounded corners centred at the origin."""
    corner = min(corner, length / 2, width / 2)
    cx, cy = length / 2 - corner, width / 2 - corner
    pts = []
    for (sx, sy, a0) in ((1, 1, 0.0), (-1, 1, np.pi / 2), (-1, -1, np.pi), (1, -1, 1.5 * np.pi)):
        a = np.linspace(a0, a0 + np.pi / 2, steps)
        pts.append(np.stack([sx * cx + corner * np.cos(a), sy * cy + corner * np.sin(a)], 1))
    return np.vstack(pts)


def vertex_normals(mesh: Mesh) -> np.ndarray:
    """Area-weighted unit vertex normals (used for smooth shading)."""
    v, t = mesh.vertices, mesh.triangles
    face = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, t[:, k], face)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.maximum(norm, 1e-12)
