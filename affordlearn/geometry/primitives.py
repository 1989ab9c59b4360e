"""Shape primitives by vectorised RANSAC: inlier fractions of a cylinder, a sphere, a cuboid.

Every fit uses oriented normals: two points with normals fix a cylinder (axis = n1 x n2, centre
where the normal lines meet) or a sphere (centre where the normal lines pass closest), and the
table normal plus one side-face normal fix a table-aligned cuboid. All hypotheses are scored at
once as a (hypotheses x points) block, so a fit costs a few milliseconds. A point is an inlier
when it lies within ``tolerance_m`` of the surface and its normal is within ``max_angle_deg`` of
the surface normal there. Radii are capped by the object extent, else a huge cylinder or
sphere would pass for any flat face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affordlearn.geometry.plane import height_above_plane, table_frame

PRIMITIVES = ("cylinder", "sphere", "cuboid")


@dataclass(frozen=True)
class PrimitiveFit:
    """Best hypothesis of one primitive: its inlier fraction and parameters."""

    score: float
    params: np.ndarray


def _sample_pairs(rng: np.random.Generator, n: int, iterations: int) -> tuple[np.ndarray, np.ndarray]:
    i = rng.integers(0, n, size=iterations)
    j = rng.integers(0, n - 1, size=iterations)
    j = j + (j >= i)  # distinct from i
    return i, j


def _closest_points_on_lines(p1, n1, p2, n2):
    """Parameters t1, t2 of the closest points of lines p1 + t1 n1 and p2 + t2 n2 (unit n)."""
    w = p1 - p2
    b = np.einsum("ij,ij->i", n1, n2)
    d = np.einsum("ij,ij->i", n1, w)
    e = np.einsum("ij,ij->i", n2, w)
    denom = 1.0 - b * b
    safe = np.where(np.abs(denom) < 1e-9, np.nan, denom)
    t1 = (b * e - d) / safe
    t2 = (e - b * d) / safe
    return t1, t2


def _best(counts: np.ndarray, n_points: int, params: np.ndarray) -> PrimitiveFit:
    if len(counts) == 0:
        return PrimitiveFit(0.0, np.zeros(params.shape[1] if params.ndim == 2 else 0))
    k = int(np.argmax(counts))  # first maximum: deterministic
    return PrimitiveFit(float(counts[k]) / n_points, params[k])


def fit_cylinder(
    xyz: np.ndarray,
    normals: np.ndarray,
    max_radius: float,
    tolerance_m: float = 0.005,
    max_angle_deg: float = 30.0,
    iterations: int = 256,
    seed: int = 0,
    min_radius: float = 0.003,
) -> PrimitiveFit:
    """Best closed cylinder (side and flat caps); ``params`` = centre (3), axis (3), radius."""
    n = len(xyz)
    if n < 2:
        return PrimitiveFit(0.0, np.zeros(7))
    rng = np.random.default_rng(seed)
    i, j = _sample_pairs(rng, n, iterations)
    axis = np.cross(normals[i], normals[j])
    norm = np.linalg.norm(axis, axis=1)
    ok = norm > 0.05  # near-parallel normals do not fix an axis
    i, j, axis = i[ok], j[ok], axis[ok] / norm[ok, None]
    # Work in the plane orthogonal to the axis: project points and normals.
    def perp(v):
        return v - np.einsum("ij,ij->i", v, axis)[:, None] * axis

    n1, n2 = perp(normals[i]), perp(normals[j])
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 /= np.linalg.norm(n2, axis=1, keepdims=True)
    t1, t2 = _closest_points_on_lines(xyz[i], n1, xyz[j], n2)
    # Normals face the camera, i.e. outwards on the visible side: the axis lies behind (t < 0).
    radius = 0.5 * (-t1 - t2)
    centre = 0.5 * ((xyz[i] + t1[:, None] * n1) + (xyz[j] + t2[:, None] * n2))
    ok = np.isfinite(radius) & (radius >= min_radius) & (radius <= max_radius) & (t1 < 0) & (t2 < 0)
    centre, axis, radius = centre[ok], axis[ok], radius[ok]
    cos_min = np.cos(np.deg2rad(max_angle_deg))
    counts = np.zeros(len(radius), dtype=np.int64)
    for s in range(0, len(radius), 32):
        c, a, r = centre[s : s + 32], axis[s : s + 32], radius[s : s + 32]
        v = xyz[None, :, :] - c[:, None, :]  # (h, n, 3)
        along = np.einsum("hnk,hk->hn", v, a)
        radial = v - along[:, :, None] * a[:, None, :]
        dist = np.linalg.norm(radial, axis=2)
        cosang = np.einsum("hnk,nk->hn", radial, normals) / np.maximum(dist, 1e-12)
        side = (np.abs(dist - r[:, None]) < tolerance_m) & (cosang >= cos_min)
        # The cylinder is closed: its flat caps end where the side inliers end.
        top = np.where(side, along, -np.inf).max(axis=1, keepdims=True)
        bottom = np.where(side, along, np.inf).min(axis=1, keepdims=True)
        axial = np.abs(np.einsum("nk,hk->hn", normals, a)) >= cos_min
        cap = (
            ((np.abs(along - top) < tolerance_m) | (np.abs(along - bottom) < tolerance_m))
            & (dist <= r[:, None] + tolerance_m) & axial
        )
        counts[s : s + 32] = (side | cap).sum(axis=1)
    params = np.concatenate([centre, axis, radius[:, None]], axis=1) if len(radius) else np.zeros((0, 7))
    return _best(counts, n, params)


def fit_sphere(
    xyz: np.ndarray,
    normals: np.ndarray,
    max_radius: float,
    tolerance_m: float = 0.005,
    max_angle_deg: float = 30.0,
    iterations: int = 256,
    seed: int = 0,
    min_radius: float = 0.003,
) -> PrimitiveFit:
    """Best sphere; ``params`` = centre (3), radius."""
    n = len(xyz)
    if n < 2:
        return PrimitiveFit(0.0, np.zeros(4))
    rng = np.random.default_rng(seed + 1)
    i, j = _sample_pairs(rng, n, iterations)
    t1, t2 = _closest_points_on_lines(xyz[i], normals[i], xyz[j], normals[j])
    radius = 0.5 * (-t1 - t2)
    centre = 0.5 * ((xyz[i] + t1[:, None] * normals[i]) + (xyz[j] + t2[:, None] * normals[j]))
    gap = np.linalg.norm((xyz[i] + t1[:, None] * normals[i]) - (xyz[j] + t2[:, None] * normals[j]), axis=1)
    ok = (
        np.isfinite(radius) & (radius >= min_radius) & (radius <= max_radius)
        & (t1 < 0) & (t2 < 0) & (gap < 2 * tolerance_m)  # the normal lines must (nearly) meet
    )
    centre, radius = centre[ok], radius[ok]
    cos_min = np.cos(np.deg2rad(max_angle_deg))
    counts = np.zeros(len(radius), dtype=np.int64)
    for s in range(0, len(radius), 64):
        c, r = centre[s : s + 64], radius[s : s + 64]
        v = xyz[None, :, :] - c[:, None, :]
        dist = np.linalg.norm(v, axis=2)
        cosang = np.einsum("hnk,nk->hn", v, normals) / np.maximum(dist, 1e-12)
        counts[s : s + 64] = ((np.abs(dist - r[:, None]) < tolerance_m) & (cosang >= cos_min)).sum(axis=1)
    params = np.concatenate([centre, radius[:, None]], axis=1) if len(radius) else np.zeros((0, 4))
    return _best(counts, n, params)


def fit_table_cuboid(
    xyz: np.ndarray,
    normals: np.ndarray,
    plane: np.ndarray,
    tolerance_m: float = 0.005,
    max_angle_deg: float = 30.0,
    iterations: int = 64,
    seed: int = 0,
) -> PrimitiveFit:
    """Best box standing on the table; ``params`` = yaw (rad, in the table frame), then
    ``u_min, u_max, v_min, v_max, top`` in the rotated table frame.

    The yaw comes from the horizontal part of a sampled normal; the box is the tightest one
    at that yaw around the points, from the table up to the highest point. Inliers lie on its
    side faces or its top with matching normals.
    """
    n = len(xyz)
    if n < 1:
        return PrimitiveFit(0.0, np.zeros(6))
    frame = table_frame(plane)
    local = np.asarray(xyz, dtype=np.float64) @ frame[:2].T
    nloc = np.asarray(normals, dtype=np.float64) @ frame.T  # (n, 3): u, v, up
    height = height_above_plane(xyz, plane)
    rng = np.random.default_rng(seed + 2)
    idx = rng.integers(0, n, size=iterations)
    horiz = np.linalg.norm(nloc[idx, :2], axis=1)
    side = horiz > 0.5  # a side-face normal; top-face normals carry no yaw
    yaw = np.arctan2(nloc[idx[side], 1], nloc[idx[side], 0]) % (np.pi / 2)
    yaw = np.concatenate([[0.0], yaw])  # always one hypothesis, even for a flat top-only view
    cos_min = np.cos(np.deg2rad(max_angle_deg))
    top = float(height.max())
    counts = np.zeros(len(yaw), dtype=np.int64)
    bounds = np.zeros((len(yaw), 4))
    up_ok = (nloc[:, 2] >= cos_min) & (np.abs(height - top) < tolerance_m)
    for s in range(0, len(yaw), 64):
        c, sn = np.cos(yaw[s : s + 64]), np.sin(yaw[s : s + 64])
        u = local[None, :, 0] * c[:, None] + local[None, :, 1] * sn[:, None]  # (h, n)
        v = -local[None, :, 0] * sn[:, None] + local[None, :, 1] * c[:, None]
        nu = nloc[None, :, 0] * c[:, None] + nloc[None, :, 1] * sn[:, None]
        nv = -nloc[None, :, 0] * sn[:, None] + nloc[None, :, 1] * c[:, None]
        umin, umax = u.min(axis=1, keepdims=True), u.max(axis=1, keepdims=True)
        vmin, vmax = v.min(axis=1, keepdims=True), v.max(axis=1, keepdims=True)
        on_side = (
            ((np.abs(u - umin) < tolerance_m) & (-nu >= cos_min))
            | ((np.abs(u - umax) < tolerance_m) & (nu >= cos_min))
            | ((np.abs(v - vmin) < tolerance_m) & (-nv >= cos_min))
            | ((np.abs(v - vmax) < tolerance_m) & (nv >= cos_min))
        )
        counts[s : s + 64] = (on_side | up_ok[None, :]).sum(axis=1)
        bounds[s : s + 64] = np.concatenate([umin, umax, vmin, vmax], axis=1)
    params = np.concatenate([yaw[:, None], bounds, np.full((len(yaw), 1), top)], axis=1)
    return _best(counts, n, params)


def primitive_scores(
    xyz: np.ndarray,
    normals: np.ndarray,
    plane: np.ndarray,
    tolerance_m: float = 0.005,
    max_angle_deg: float = 30.0,
    iterations: int = 256,
    max_points: int = 1000,
    seed: int = 0,
) -> np.ndarray:
    """``[cylinder, sphere, cuboid]`` inlier fractions on (a subsample of) the object cloud.

    Radii are capped at half the object's largest extent.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    if len(xyz) < 3:
        return np.zeros(3)
    if len(xyz) > max_points:
        keep = np.random.default_rng(seed).choice(len(xyz), max_points, replace=False)
        keep.sort()
        xyz, normals = xyz[keep], normals[keep]
    max_radius = 0.5 * float(np.max(np.ptp(xyz, axis=0)))
    cyl = fit_cylinder(xyz, normals, max_radius, tolerance_m, max_angle_deg, iterations, seed)
    sph = fit_sphere(xyz, normals, max_radius, tolerance_m, max_angle_deg, iterations, seed)
    box = fit_table_cuboid(xyz, normals, plane, tolerance_m, max_angle_deg, max(16, iterations // 4), seed)
    return np.array([cyl.score, sph.score, box.score])
