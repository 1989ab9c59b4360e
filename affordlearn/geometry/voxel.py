"""Voxel grids and normals, deterministic (same points in, same points out, in the same order)."""

from __future__ import annotations

import numpy as np


def voxel_downsample(xyz: np.ndarray, voxel_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Centroid of the points in every occupied voxel.

    Returns
    -------
    centres : ndarray (m, 3) float64
        One point per occupied voxel, voxels in lexicographic order of their grid index.
    point_voxel : ndarray (n,) int64
        Index into ``centres`` of the voxel each input point fell in.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    cells = np.floor(xyz / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    dims = cells.max(axis=0) + 1
    # One int64 key per cell, lexicographic in (x, y, z): np.unique on it is a plain 1-D sort.
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    _, point_voxel, counts = np.unique(keys, return_inverse=True, return_counts=True)
    point_voxel = point_voxel.ravel()
    centres = np.zeros((len(counts), 3))
    for dim in range(3):
        centres[:, dim] = np.bincount(point_voxel, weights=xyz[:, dim], minlength=len(counts))
    return centres / counts[:, None], point_voxel


def estimate_normals(xyz: np.ndarray, radius_m: float, max_nn: int = 30) -> np.ndarray:
    """Unit normals (PCA of the neighbourhood, open3d tensor API) oriented towards the camera.

    The camera is at the origin of the frame of ``xyz``. Points with too few neighbours get
    the direction to the camera as their normal.
    """
    import open3d as o3d

    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros((0, 3))
    to_camera = -xyz / np.maximum(np.linalg.norm(xyz, axis=1, keepdims=True), 1e-12)
    if len(xyz) < 3:
        return to_camera
    pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(xyz, dtype=o3d.core.float64))
    pcd.estimate_normals(max_nn=int(max_nn), radius=float(radius_m))
    normals = pcd.point.normals.numpy().astype(np.float64)
    norm = np.linalg.norm(normals, axis=1)
    bad = ~np.isfinite(norm) | (norm < 0.5)
    normals[bad] = to_camera[bad]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    flip = np.einsum("ij,ij->i", normals, to_camera) < 0
    normals[flip] *= -1.0
    return normals

