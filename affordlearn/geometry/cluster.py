"""Object clusters: connected components of occupied voxels (DBSCAN on a voxel grid).

Two points are in one cluster when their voxels touch (26-neighbourhood). This is DBSCAN with
``eps`` = one voxel and ``min_samples`` = 1 on the voxel centres, but linear in the number of
occupied voxels and exactly reproducible.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

# Half of the 26 neighbour offsets: the other half gives the same edges reversed.
_OFFSETS = np.array(
    [o for o in itertools.product((-1, 0, 1), repeat=3) if o > (0, 0, 0)], dtype=np.int64
)


def voxel_clusters(xyz: np.ndarray, voxel_m: float, min_points: int = 1) -> np.ndarray:
    """Cluster label of every point (0, 1, ... by decreasing size; -1 for clusters below ``min_points``).

    Parameters
    ----------
    xyz : ndarray (n, 3)
    voxel_m : float
        Voxel edge (metres): clusters separated by a gap of more than a voxel stay apart.
    min_points : int
        Clusters with fewer points are labelled -1.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, dtype=np.int64)
    cells = np.floor((xyz - xyz.min(axis=0)) / voxel_m).astype(np.int64) + 1
    dims = cells.max(axis=0) + 2
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    voxels, point_voxel = np.unique(keys, return_inverse=True)
    vcells = np.stack(np.unravel_index(voxels, dims), axis=1)
    rows, cols = [], []
    for off in _OFFSETS:
        nb = vcells + off
        nkeys = (nb[:, 0] * dims[1] + nb[:, 1]) * dims[2] + nb[:, 2]
        pos = np.searchsorted(voxels, nkeys)
        pos = np.minimum(pos, len(voxels) - 1)
        hit = voxels[pos] == nkeys
        rows.append(np.nonzero(hit)[0])
        cols.append(pos[hit])
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(len(voxels),) * 2)
    _, voxel_label = connected_components(graph, directed=False)
    point_label = voxel_label[point_voxel]
    sizes = np.bincount(point_label)
    # Relabel by decreasing size (ties by first occurrence) so labels do not depend on scan order.
    order = np.lexsort((np.arange(len(sizes)), -sizes))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    labels = rank[point_label]
    labels[sizes[point_label] < min_points] = -1
    return labels


def isolated_points(xyz: np.ndarray, voxel_m: float, min_neighbours: int) -> np.ndarray:
    """True for points with fewer than ``min_neighbours`` other points in the 3 x 3 x 3 voxels
    of edge ``voxel_m`` around their own.

    A surface the camera samples puts dozens of points in such a block around each of its
    points; a flying pixel (a depth reading mixed between a near edge and the surface behind
    it) lies nearly alone in the gap between them. Counting by voxels is linear in the points.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0 or min_neighbours <= 0:
        return np.zeros(len(xyz), dtype=bool)
    cells = np.floor((xyz - xyz.min(axis=0)) / voxel_m).astype(np.int64) + 1
    dims = cells.max(axis=0) + 2
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    voxels, point_voxel, counts = np.unique(keys, return_inverse=True, return_counts=True)
    vcells = np.stack(np.unravel_index(voxels, dims), axis=1)
    block = counts.copy()
    for off in np.concatenate([_OFFSETS, -_OFFSETS]):
        nb = vcells + off
        nkeys = (nb[:, 0] * dims[1] + nb[:, 1]) * dims[2] + nb[:, 2]
        pos = np.minimum(np.searchsorted(voxels, nkeys), len(voxels) - 1)
        block += np.where(voxels[pos] == nkeys, counts[pos], 0)
    return block[point_voxel.ravel()] - 1 < min_neighbours


def object_inliers(
    xyz: np.ndarray, voxel_m: float = 0.01, min_neighbours: int = 8, gap_m: float = 0.02,
    min_cluster_share: float = 0.02,
) -> np.ndarray:
    """Points of the object body: not isolated, and in a cluster holding a fair share of them.

    First the isolated points go (:func:`isolated_points`); then the rest are clustered with
    voxels of ``gap_m`` and clusters holding less than ``min_cluster_share`` of the points are
    dropped too (a few flying pixels close together, a speck of background the image mask
    touched). When every point would go (a tiny cloud), all are kept.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    keep = ~isolated_points(xyz, voxel_m, min_neighbours)
    if keep.any() and min_cluster_share > 0:
        labels = voxel_clusters(xyz[keep], gap_m)
        share = np.bincount(labels) / float(keep.sum())
        index = np.nonzero(keep)[0]
        keep[index[share[labels] < min_cluster_share]] = False
    if not keep.any():
        return np.ones(len(xyz), dtype=bool)
    return keep
