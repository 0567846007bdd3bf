"""Tidying a mesh on load: merge duplicate vertices and drop zero-area faces.

- Vertices whose coordinates agree after rounding to 1e-8 file units
  (trimesh's ``tol.merge``) are merged, keeping the first occurrence's
  coordinates and numbering the merged vertices in order of first occurrence
  (exactly what ``trimesh.Trimesh(process=True)`` does); vertices no face uses
  are dropped.
- Faces of zero area (below 1e-12 of the largest side squared) are dropped from
  the mesh the pipeline uses, and counted. The mesh with them is returned too:
  watertightness, winding and the mass properties are judged on it (slivers
  are part of a closed surface's topology).

Faces keep the file's order, so a face index means the same in the file, the
mesh and the stage record.
"""

from __future__ import annotations

import logging

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.errors import MeshError

log = logging.getLogger("vacfix.inputs.mesh")  # the loader's logger, as before the loader was split

def _row_hash(columns: list[NDArray[np.int64]]) -> NDArray[np.int64]:
    """(U,) a 64-bit hash of each row of three int64 columns (wrapping arithmetic)."""
    h = columns[0] * np.int64(-7046029254386353131)
    h += columns[1] * np.int64(4354685564936845319)
    h ^= h >> 29
    h += columns[2] * np.int64(-4658895280553007687)
    return h


def _merge_groups(vertices: NDArray[np.float64], used: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Group vertices ``used`` (sorted indices) whose coordinates round alike at trimesh's tol.merge.

    Returns:
        order: (U,) the used vertices sorted by group;
        start: (G,) where each group begins in ``order``.
    """
    scale = 10 ** trimesh.util.decimal_to_digits(trimesh.tol.merge)
    # (U,) per coordinate, rounded as trimesh's merge rounds them.
    rounded = [(np.ascontiguousarray(vertices[:, d])[used] * scale).round().astype(np.int64) for d in range(3)]
    # One int64 hash per vertex, sorted; vertices sharing a hash are checked
    # equal, and a collision falls back to sorting the rows themselves.
    h = _row_hash(rounded)
    order = np.argsort(h)
    hs = h[order]
    new = np.r_[True, hs[1:] != hs[:-1]]
    start = np.flatnonzero(new)
    first = order[start[np.cumsum(new) - 1]]  # (U,) the first vertex of each one's hash run
    if not all(np.array_equal(r[order], r[first]) for r in rounded):
        order = np.lexsort(rounded[::-1])
        differs = np.zeros(order.shape[0] - 1, dtype=bool)
        for r in rounded:
            differs |= r[order][1:] != r[order][:-1]
        start = np.flatnonzero(np.r_[True, differs])
    return used[order], start


def _merged(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], order: NDArray[np.int64], start: NDArray[np.int64],
    used: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The mesh on merged vertices, keeping only the vertices flagged ``used``.

    Each group is represented by its first used vertex and the groups are
    numbered by it, which is how trimesh's merge (``unique_rows`` with
    ``keep_order``) numbers them.
    """
    big = np.iinfo(np.int64).max
    rep = np.minimum.reduceat(np.where(used[order], order, big), start)  # (G,)
    keep = rep != big
    is_start = np.zeros(order.shape[0], dtype=bool)
    is_start[start] = True
    group = np.cumsum(is_start) - 1  # (U,) group of each entry of order
    rank = np.full(rep.shape[0], -1, dtype=np.int64)
    kept = np.flatnonzero(keep)
    rank[kept[np.argsort(rep[kept], kind="stable")]] = np.arange(kept.shape[0])
    inverse = np.full(vertices.shape[0], -1, dtype=np.int64)
    inverse[order] = rank[group]
    return vertices[np.sort(rep[kept])], inverse[faces]


def _face_areas(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.float64]:
    """(F,) triangle areas, 0.5 |(b - a) x (c - a)|, per coordinate column (bit for bit
    what ``np.linalg.norm(np.cross(...), axis=1)`` gives, without (F, 3) temporaries)."""
    col = [np.ascontiguousarray(vertices[:, d]) for d in range(3)]
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    u = [w[b] - w[a] for w in col]
    v = [w[c] - w[a] for w in col]
    cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    return 0.5 * np.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])


def clean_mesh(mesh: trimesh.Trimesh, source: str) -> tuple[trimesh.Trimesh, trimesh.Trimesh, int]:
    """Validate and tidy a mesh.

    Returns:
        whole: the mesh with duplicate vertices merged and every face kept
            (zero-area slivers are part of a closed surface's topology, so
            watertightness and mass properties are judged on this one);
        clean: the same without degenerate faces (what the pipeline uses);
        n_bad: the number of degenerate faces dropped.
    """
    return clean_arrays(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64), source)


def clean_arrays(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], source: str
) -> tuple[trimesh.Trimesh, trimesh.Trimesh, int]:
    """:func:`clean_mesh` on arrays: one vertex merge serves both meshes."""
    if faces.size == 0:
        raise MeshError(f"{source}: the mesh has no faces: export the part as a surface mesh")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshError(f"{source}: faces must be triangles: triangulate the mesh when exporting it")
    if not np.isfinite(vertices).all():
        bad = int(np.count_nonzero(~np.all(np.isfinite(vertices), axis=1)))
        raise MeshError(
            f"{source}: {bad} vertices have NaN or infinite coordinates: repair or re-export the mesh"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(f"{source}: faces refer to vertices that do not exist (a corrupt file): export the part again from CAD")
    area = _face_areas(vertices, faces)
    referenced = np.zeros(len(vertices), dtype=bool)
    referenced[faces] = True
    used = np.flatnonzero(referenced)
    scale = float(np.max(np.ptp(vertices[used], axis=0))) or 1.0
    good = area > (1e-12 * scale * scale)
    n_bad = int(np.count_nonzero(~good))
    if not np.any(good):
        raise MeshError(f"{source}: all {len(faces)} faces are degenerate (zero area, a corrupt file): export the part again from CAD")
    if n_bad:
        log.info("%s: dropped %d degenerate faces", source, n_bad)
    order, start = _merge_groups(vertices, used)
    whole_v, whole_f = _merged(vertices, faces, order, start, referenced)
    if n_bad:
        in_good = np.zeros(len(vertices), dtype=bool)
        in_good[faces[good]] = True
        clean_v, clean_f = _merged(vertices, faces[good], order, start, in_good)
    else:
        clean_v, clean_f = whole_v.copy(), whole_f.copy()
    whole = trimesh.Trimesh(vertices=whole_v, faces=whole_f, process=False, validate=False)
    clean = trimesh.Trimesh(vertices=clean_v, faces=clean_f, process=False, validate=False)
    return whole, clean, n_bad
