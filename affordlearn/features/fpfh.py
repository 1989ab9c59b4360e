"""FPFH descriptors at several radii on voxel grids (open3d's tensor API).

The legacy ``open3d.pipelines.registration.compute_fpfh_feature`` takes a hybrid KNN search
that silently truncates large neighbourhoods; the tensor version with only a radius searches
the whole ball. Each radius gets its own grid of about radius/5 so every neighbourhood holds a
similar number of points (~80 on a surface) and the cost stays flat across radii.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affordlearn.geometry.voxel import estimate_normals, voxel_downsample

FPFH_DIM = 33


@dataclass(frozen=True)
class FpfhGrid:
    """FPFH of one radius.

    Attributes
    ----------
    descriptors : ndarray (m, 33) float32
        One FPFH per voxel of the grid.
    point_voxel : ndarray (n,) int64
        The voxel (row of ``descriptors``) of every input point.
    centres : ndarray (m, 3)
    normals : ndarray (m, 3)
        Oriented towards the camera.
    """

    descriptors: np.ndarray
    point_voxel: np.ndarray
    centres: np.ndarray
    normals: np.ndarray


def fpfh_on_grid(
    xyz: np.ndarray,
    radius_m: float,
    voxel_fraction: float = 0.2,
    normal_radius_voxels: float = 2.0,
    max_voxels: int | None = 3000,
) -> FpfhGrid:
    """FPFH of radius ``radius_m`` on a voxel grid of ``voxel_fraction * radius_m``.

    Normals are estimated on the same grid within ``normal_radius_voxels`` voxels and oriented
    towards the camera (the origin), so a descriptor does not flip with the PCA sign. A grid
    with more than ``max_voxels`` voxels (a large object close to the camera) is coarsened
    until it fits: the ball keeps its radius, it just holds fewer, sparser neighbours, which
    bounds the cost per capture.
    """
    import open3d as o3d

    voxel = radius_m * voxel_fraction
    centres, point_voxel = voxel_downsample(xyz, voxel)
    while max_voxels is not None and len(centres) > max_voxels:
        # A surface's voxel count scales with 1 / voxel^2.
        voxel *= max(1.05, float(np.sqrt(len(centres) / max_voxels)))
        centres, point_voxel = voxel_downsample(xyz, voxel)
    normals = estimate_normals(centres, normal_radius_voxels * voxel, max_nn=30)
    if len(centres) < 2:
        return FpfhGrid(np.zeros((len(centres), FPFH_DIM), np.float32), point_voxel, centres, normals)
    pcd = o3d.t.geometry.PointCloud(o3d.core.Tensor(centres, dtype=o3d.core.float64))
    pcd.point.normals = o3d.core.Tensor(normals, dtype=o3d.core.float64)
    fpfh = o3d.t.pipelines.registration.compute_fpfh_feature(pcd, max_nn=None, radius=float(radius_m))
    desc = fpfh.numpy().astype(np.float32)
    desc[~np.isfinite(desc)] = 0.0
    return FpfhGrid(desc, point_voxel, centres, normals)
