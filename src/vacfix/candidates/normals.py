"""Step 1.2: point normals from the SVD of each k-nearest-neighbour patch."""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from vacfix._cores import allowed_threads

_ROWS_PER_CHUNK = 4_096
"""Points per batch of covariances: (c, K, 3) temporaries of a few MB, reused, not paged in anew."""

_KNN_ROWS_PER_CHUNK = 16_384
"""Points per batch of k-NN queries."""

_KNN_EXTRA = 16
"""Neighbours queried beyond k; a tie at the k-th distance reaching the last one is queried again
with 4x as many. On a regular grid up to ~16 points share a distance, so one query settles almost all."""

KnnTies = Literal["index", "include"]



def query_workers() -> int:
    """Threads for the k-d tree queries: ``VACFIX_WORKERS`` (a batch's workers set 1), else every core (-1)."""
    allowed = allowed_threads()
    return -1 if allowed is None else allowed

def knn_neighbourhoods(
    points: NDArray[np.float64], k: int, ties: KnnTies = "index"
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Each point's k nearest neighbours in 3D, itself included.

    Args:
        points: (N, 3).
        k: neighbourhood size.
        ties: how to treat points tied with the k-th distance (frequent on a
            regular grid). ``"index"`` (SPEC): keep the lower point indices,
            exactly k neighbours. ``"include"``: keep every tied point, so
            the neighbourhood depends only on the geometry, not on the order
            of the points or the orientation of the grid.

    Returns:
        idx: (N, K) neighbour indices sorted by (distance, index), K >= k;
        member: (N, K) which of them belong to the neighbourhood.
    """
    n = points.shape[0]
    k = min(k, n)
    tree = cKDTree(points)
    columns = [np.ascontiguousarray(points[:, d]) for d in range(3)]
    parts: list[tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]] = []
    width = k
    for start in range(0, n, _KNN_ROWS_PER_CHUNK):
        pending = np.arange(start, min(n, start + _KNN_ROWS_PER_CHUNK))
        extra = _KNN_EXTRA
        while pending.size:
            kq = min(n, k + extra)
            _, idx = tree.query(points[pending], k=kq, workers=query_workers())
            idx = np.asarray(idx, dtype=np.int64).reshape(pending.size, kq)
            # Exact squared distances from the coordinates, so equal distances compare equal
            # (summed x, y, z in that order, as np.sum over the coordinate axis does).
            d2 = np.zeros(idx.shape)  # (P, kq)
            for column in columns:
                diff = column[idx] - column[pending][:, None]
                d2 += diff * diff
            order = np.lexsort((idx, d2), axis=1)
            idx = np.take_along_axis(idx, order, axis=1)
            d2 = np.take_along_axis(d2, order, axis=1)
            # A tie at the k-th distance that reaches the last queried neighbour may hide more.
            unsure = (d2[:, k - 1] == d2[:, kq - 1]) & (kq < n)
            if ties == "index":
                member = np.zeros_like(idx, dtype=bool)
                member[:, :k] = True
            else:
                member = d2 <= d2[:, k - 1 : k]
            done = ~unsure
            parts.append((pending[done], idx[done], member[done]))
            width = max(width, kq)
            pending = pending[unsure]
            extra *= 4
    out_idx = np.zeros((n, width), dtype=np.int64)
    out_mem = np.zeros((n, width), dtype=bool)
    for which, idx_part, mem_part in parts:
        out_idx[which, : idx_part.shape[1]] = idx_part
        out_mem[which, : mem_part.shape[1]] = mem_part
    if ties == "index":
        out_idx, out_mem = out_idx[:, :k], out_mem[:, :k]
    else:
        used = int(out_mem.sum(axis=1).max()) if n else k
        out_idx, out_mem = out_idx[:, :used], out_mem[:, :used]
    return out_idx, out_mem


def knn_indices(points: NDArray[np.float64], k: int) -> NDArray[np.int64]:
    """(N, k) indices of each point's k nearest neighbours, ties broken by index."""
    return knn_neighbourhoods(points, k, "index")[0]


def estimate_normals(points: NDArray[np.float64], k: int, ties: KnnTies = "index") -> NDArray[np.float64]:
    """(N, 3) unit normals, oriented so that n·z >= 0.

    The normal of point i is the right singular vector of the smallest
    singular value of its centred k-neighbourhood, computed as the
    eigenvector of the smallest eigenvalue of the 3x3 covariance (the same
    vector), batched over all points.
    """
    n = points.shape[0]
    normals = np.zeros((n, 3))
    if n == 0:
        return normals
    if n < 3:
        normals[:, 2] = 1.0
        return normals
    idx, member = knn_neighbourhoods(points, k, ties)
    for start in range(0, n, _ROWS_PER_CHUNK):
        sl = slice(start, start + _ROWS_PER_CHUNK)
        w = member[sl].astype(np.float64)[:, :, None]  # (c, K, 1)
        nb = points[idx[sl]]  # (c, K, 3)
        mean = (nb * w).sum(axis=1, keepdims=True) / w.sum(axis=1, keepdims=True)
        centred = (nb - mean) * w
        cov = np.einsum("nki,nkj->nij", centred, centred)  # (c, 3, 3)
        _, vecs = np.linalg.eigh(cov)
        normals[sl] = vecs[:, :, 0]
    normals[normals[:, 2] < 0] *= -1.0
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals


def inclination_deg(normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) angle between each normal and +Z, degrees."""
    return np.degrees(np.arccos(np.clip(normals[:, 2], -1.0, 1.0)))
