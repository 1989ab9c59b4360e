"""Global shape descriptors of an object cloud standing on the table (SPEC section 4)."""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from affordlearn.geometry.plane import height_above_plane, table_frame


def project_onto_plane(xyz: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Orthogonal projection of every point onto the plane."""
    xyz = np.asarray(xyz, dtype=np.float64)
    return xyz - height_above_plane(xyz, plane)[:, None] * plane[None, :3]


def hull_candidates(xyz: np.ndarray, voxel_m: float = 0.004) -> np.ndarray:
    """Per occupied voxel, the point farthest from the centroid: a small superset-like sample
    of the hull's vertices (the hull moves inward by less than one voxel)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    if voxel_m <= 0 or len(xyz) < 64:
        return xyz
    cells = np.floor((xyz - xyz.min(axis=0)) / voxel_m).astype(np.int64)
    dims = cells.max(axis=0) + 1
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    dist = np.einsum("ij,ij->i", xyz - xyz.mean(axis=0), xyz - xyz.mean(axis=0))
    order = np.lexsort((-dist, keys))
    first = np.ones(len(order), dtype=bool)
    first[1:] = keys[order][1:] != keys[order][:-1]
    return xyz[order[first]]


def convex_hull_volume(xyz: np.ndarray, plane: np.ndarray, voxel_m: float = 0.004) -> float:
    """Volume (m^3) of the convex hull of the points and their projection onto the table.

    A single view sees only the object's front; adding the footprint closes the hull down to
    the table, which is where the unseen back of a standing object ends. The hull is taken of
    one extreme point per ``voxel_m`` voxel (qhull is slow on dense, nearly coplanar clouds).
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) < 2:
        return 0.0
    pts = hull_candidates(xyz, voxel_m)
    # Projection is linear, so conv(P + proj P) = conv(V + proj V) for the hull vertices V of P:
    # the second hull sees a few hundred points instead of all of them.
    try:
        pts = pts[ConvexHull(pts).vertices]
    except (QhullError, ValueError):
        pass  # flat (an object lying on the table): its points are coplanar
    pts = np.concatenate([pts, project_onto_plane(pts, plane)])
    try:
        return float(ConvexHull(pts).volume)
    except (QhullError, ValueError):
        return 0.0  # flat or collinear: no volume


def principal_elongation(xyz: np.ndarray) -> np.ndarray:
    """``[mid/major, minor/major]`` of the principal half-axes (square roots of PCA variances)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) < 2:
        return np.zeros(2)
    var = np.linalg.eigvalsh(np.cov((xyz - xyz.mean(axis=0)).T))[::-1]
    axes = np.sqrt(np.clip(var, 0.0, None))
    if axes[0] <= 0:
        return np.zeros(2)
    return np.array([axes[1] / axes[0], axes[2] / axes[0]])


def table_aligned_box(xyz: np.ndarray, plane: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The smallest box standing on the table that holds the points.

    Returns
    -------
    sides : ndarray (3,)
        Side lengths sorted in decreasing order (m).
    axes : ndarray (2, 3)
        The box's two horizontal axes in the camera frame (unit vectors).
    height : float
        Height of the box top above the table (m).
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(3), np.eye(3)[:2], 0.0
    frame = table_frame(plane)
    uv = (xyz @ frame[:2].T).astype(np.float32)
    height = float(max(0.0, height_above_plane(xyz, plane).max()))
    if len(uv) >= 3:
        (_, _), (w, l), angle = cv2.minAreaRect(uv)
    else:
        w, l, angle = float(np.ptp(uv[:, 0])), float(np.ptp(uv[:, 1])), 0.0
    theta = np.deg2rad(angle)
    axes2 = np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]])
    axes = axes2 @ frame[:2]
    sides = np.sort(np.array([w, l, height], dtype=np.float64))[::-1]
    return sides, axes, height
