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


def cluster_nearest_centre(
    labels: np.ndarray, pixel: np.ndarray, centre_rc: tuple[float, float]
) -> int:
    """Label of the cluster whose pixel centroid lies nearest the image centre (-1 if none).

    Parameters
    ----------
    labels : ndarray (n,)
        Cluster labels, -1 = noise.
    pixel : ndarray (n, 2)
        ``(row, col)`` of each point.
    centre_rc : (float, float)
        Image centre as (row, col).
    """
    valid = labels >= 0
    if not valid.any():
        return -1
    lab = labels[valid]
    n = lab.max() + 1
    counts = np.bincount(lab, minlength=n).astype(np.float64)
    present = counts > 0
    mean_r = np.bincount(lab, weights=pixel[valid, 0], minlength=n)[present] / counts[present]
    mean_c = np.bincount(lab, weights=pixel[valid, 1], minlength=n)[present] / counts[present]
    dist = np.hypot(mean_r - centre_rc[0], mean_c - centre_rc[1])
    return int(np.nonzero(present)[0][np.argmin(dist)])
