"""The meshes the 3D view shows: the part decimated for display, and the cups as closed cylinders.

The part's mesh is decimated by vertex clustering with each cluster's vertex
placed by its quadric error (so flat faces, edges and the silhouette stay
where they are); the cups are drawn below their contacts, each top disk in
the local tangent plane.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

MAX_DISPLAY_FACES = 24_000
"""Faces of the mesh shown in the 3D view (the mesh is decimated above this)."""


def decimate(vertices: NDArray[np.float64], faces: NDArray[np.int64], max_faces: int = MAX_DISPLAY_FACES
             ) -> tuple[NDArray[np.float64], NDArray[np.int64], float]:
    """A display mesh of at most max_faces faces by vertex clustering on a grid.

    Each cluster's vertex minimises the summed squared distance to the planes
    of the faces around its vertices (Lindstrom's out-of-core simplification),
    regularised toward the cluster's mean and clamped to its cell, so every
    output vertex stays within one cell of the surface and sharp edges and the
    silhouette are kept rather than rounded off.

    Returns:
        (V', 3) vertices, (F', 3) faces, and the cell size used (mm; 0 when the
        mesh was small enough as it was).
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if len(f) <= max_faces:
        return v, f, 0.0
    tri = v[f]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    normal = cross / np.where(twice_area > 0, twice_area, 1.0)[:, None]
    plane = np.column_stack([normal, -np.einsum("ij,ij->i", normal, tri[:, 0])])  # (F, 4)
    quad_face = 0.5 * twice_area[:, None, None] * plane[:, :, None] * plane[:, None, :]  # (F, 4, 4), area-weighted
    lo = v.min(axis=0)
    cell = math.sqrt(0.5 * float(twice_area.sum()) / (0.5 * max_faces))  # a cluster per two output faces, on the surface
    for _ in range(40):
        key = np.floor((v - lo) / cell).astype(np.int64)
        dims = key.max(axis=0) + 1
        flat = (key[:, 0] * dims[1] + key[:, 1]) * dims[2] + key[:, 2]
        cells, cluster = np.unique(flat, return_inverse=True)
        cluster = cluster.reshape(-1)
        g = cluster[f]
        ok = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])
        g = g[ok]
        _, first = np.unique(np.sort(g, axis=1), axis=0, return_index=True)
        g = g[np.sort(first)]
        if len(g) <= max_faces:
            break
        cell *= max(1.05, math.sqrt(len(g) / max_faces))
    k = len(cells)
    # Each face's quadric goes to the clusters of its three corners: bincounts per entry, no per-vertex array.
    owner = cluster[f]  # (F, 3)
    weights = quad_face.reshape(-1, 16)
    quad = np.zeros((k, 16))
    for e in range(16):
        for c in range(3):
            quad[:, e] += np.bincount(owner[:, c], weights=weights[:, e], minlength=k)
    quad3 = quad.reshape(k, 4, 4)
    count = np.bincount(cluster, minlength=k).astype(np.float64)
    mean = np.column_stack([np.bincount(cluster, weights=v[:, c], minlength=k) for c in range(3)]) / count[:, None]
    a = quad3[:, :3, :3]
    b = -quad3[:, :3, 3]
    # Regularise toward the mean: where the faces pin only one or two directions (a flat patch, an edge),
    # the free directions take the mean.
    lam = 1e-3 * np.trace(a, axis1=1, axis2=2)[:, None] / 3.0 + 1e-12
    x = np.linalg.solve(a + lam[:, :, None] * np.eye(3), (b + lam * mean)[:, :, None])[:, :, 0]
    home = np.floor((mean - lo) / cell)
    x = np.clip(x, lo + home * cell, lo + (home + 1) * cell)
    x = np.where(np.isfinite(x), x, mean)
    used, g = np.unique(g, return_inverse=True)
    return x[used], g.reshape(-1, 3).astype(np.int64), float(cell)


def cup_meshes(points: NDArray[np.float64], normals: NDArray[np.float64], radius: float, height: float = 6.0, k: int = 24
                ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closed cylinders below the contacts, each top disk in the local tangent plane, as one mesh."""
    verts: list[NDArray[np.float64]] = []
    tris: list[list[int]] = []
    for p, nrm in zip(points, normals):
        n = nrm / np.linalg.norm(nrm)
        a = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        t = np.linspace(0, 2 * np.pi, k, endpoint=False)
        top = p + radius * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)
        base = int(sum(len(x) for x in verts))
        verts.append(np.vstack([top, top - [0, 0, height], p, p - [0, 0, height]]))
        for i in range(k):
            j = (i + 1) % k
            tris += [[base + i, base + j, base + k + i], [base + j, base + k + j, base + k + i], [base + 2 * k, base + i, base + j],
                     [base + 2 * k + 1, base + k + j, base + k + i]]
    return np.vstack(verts), np.array(tris, dtype=np.int64)
