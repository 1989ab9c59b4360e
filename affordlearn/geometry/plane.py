"""The table: the dominant plane whose normal faces the camera, by vectorised RANSAC.

We run our own RANSAC rather than open3d's ``segment_plane`` so that the same seed gives the
same plane on any machine and thread count (open3d's sampling is seeded globally and runs in
parallel), and so that the facing-the-camera condition is part of the hypothesis test.
"""

from __future__ import annotations

import numpy as np


def _orient_towards_camera(normals: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # Plane n.x + d = 0; the camera (origin) is on the positive side when d > 0.
    flip = np.where(offsets < 0, -1.0, 1.0)
    return normals * flip[:, None], offsets * flip


def fit_table_plane(
    xyz: np.ndarray,
    distance_m: float = 0.01,
    iterations: int = 300,
    seed: int = 0,
    max_points: int = 8000,
    min_facing_cos: float = 0.3,
    max_down: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """RANSAC the plane with most inliers among those facing the camera (and, with ``max_down``,
    facing up in the image).

    Parameters
    ----------
    xyz : ndarray (n, 3)
        Points in the camera frame (metres).
    distance_m : float
        Inlier distance to the plane.
    iterations : int
        Number of 3-point hypotheses.
    seed : int
        Seeds the hypotheses and the scoring subsample.
    max_points : int
        Hypotheses are scored on a random subsample of this size.
    min_facing_cos : float
        A hypothesis counts only if the cosine between its normal and the direction from the
        plane's seed point to the camera is at least this (rejects walls seen edge-on).
    max_down : float, optional
        A hypothesis counts only if its unit normal's component along the camera's y axis (down
        the image) is at most this. A table seen from above faces up the image (negative y, 0
        looking straight down); a wall behind it, facing a camera tilted down by e, has +sin(e):
        an upright camera never takes the wall for the table, however much of the view it fills.

    Returns
    -------
    plane : ndarray (4,) float64
        ``[a, b, c, d]`` with unit normal ``(a, b, c)`` pointing towards the camera (d > 0).
    inliers : ndarray (n,) bool
    """
    xyz = np.asarray(xyz)
    if xyz.dtype not in (np.float32, np.float64):
        xyz = xyz.astype(np.float64)
    if len(xyz) < 3:
        raise ValueError(f"need at least 3 points to fit a plane, got {len(xyz)}")
    rng = np.random.default_rng(seed)
    sample = xyz if len(xyz) <= max_points else xyz[rng.choice(len(xyz), max_points, replace=False)]
    sample = sample.astype(np.float64)
    tri = sample[rng.integers(0, len(sample), size=(iterations, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-9
    normals = normals[ok] / norm[ok, None]
    seeds = tri[ok, 0]
    normals, offsets = _orient_towards_camera(normals, -np.einsum("ij,ij->i", normals, seeds))
    to_camera = -seeds / np.maximum(np.linalg.norm(seeds, axis=1, keepdims=True), 1e-9)
    facing = np.einsum("ij,ij->i", normals, to_camera) >= min_facing_cos
    if max_down is not None:
        facing &= normals[:, 1] <= max_down
    normals, offsets = normals[facing], offsets[facing]
    if len(normals) == 0:
        raise ValueError("no plane hypothesis faces the camera" + ("" if max_down is None else " and up the image"))
    counts = np.zeros(len(normals), dtype=np.int64)
    for start in range(0, len(normals), 64):  # chunks keep the (hypotheses x points) block small
        stop = start + 64
        dist = np.abs(sample @ normals[start:stop].T + offsets[start:stop])
        counts[start:stop] = (dist < distance_m).sum(axis=0)
    best = int(np.argmax(counts))
    plane = np.append(normals[best], offsets[best])
    # Refine on the subsample's inliers by total least squares, twice (the inlier set moves a little).
    for _ in range(2):
        inliers = np.abs(sample @ plane[:3] + plane[3]) < distance_m
        if inliers.sum() < 3:
            break
        centre = sample[inliers].mean(axis=0)
        _, _, vt = np.linalg.svd(sample[inliers] - centre, full_matrices=False)
        normal = vt[2]
        n, d = _orient_towards_camera(normal[None], np.array([-normal @ centre]))
        plane = np.append(n[0], d[0])
    inliers = np.abs(height_above_plane(xyz, plane)) < distance_m
    return plane, inliers


def height_above_plane(xyz: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Signed distance of every point to the plane, positive on the camera's side.

    Computed in the points' precision (float32 clouds stay float32: millimetres are plenty).
    """
    xyz = np.asarray(xyz)
    if xyz.dtype == np.float32:
        return xyz @ plane[:3].astype(np.float32) + np.float32(plane[3])
    return xyz.astype(np.float64) @ plane[:3] + plane[3]


def table_frame(plane: np.ndarray) -> np.ndarray:
    """Rotation (3 x 3, rows = axes) whose third axis is the plane normal.

    The first axis is the camera x axis projected onto the plane, so the frame is a fixed
    function of the plane (deterministic, no arbitrary choice left).
    """
    n = np.asarray(plane[:3], dtype=np.float64)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - (ref @ n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return np.stack([u, v, n])
