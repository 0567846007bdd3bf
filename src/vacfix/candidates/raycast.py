"""Exact vertical ray casting by scan conversion.

Every ray vacfix casts is vertical (+Z, from below the mesh). Such a ray at
(x, y) meets a triangle exactly when (x, y) lies in the triangle's XY
projection, at the height given by the triangle's plane there. So instead of
a general ray tracer (trimesh's Embree path drops hits in multiple-hit mode,
and ``embreex`` has no wheels for some platforms), the rays are answered by
2D point-in-triangle tests, batched in numpy.

Tie rule. A grid laid on the bounding box puts rays exactly on edges and
vertices of CAD triangles, and along vertical walls. Triangles are taken as
closed (a ray on an edge or vertex meets every triangle that has it), and
the hits of one ray that coincide in z (within ``MERGE_TOL`` mm) are merged
into one. So a ray through a shared edge or vertex of a continuous surface
counts one crossing; a ray grazing a silhouette counts one touching hit; a
ray running along a vertical wall meets the surfaces at both ends of the
wall. Unlike a half-open ("top-left") rule this does not depend on the
direction of the axes, so turning a part by 90 degrees about Z (or
mirroring it) moves every hit with it. Edge functions are evaluated on a
canonical (lexicographically sorted) endpoint order, so two triangles
sharing an edge compute bit-identical values of opposite sign, exactly zero
at the edge's endpoints. Triangles whose projection has zero area (vertical
walls) are never hit themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

MERGE_TOL = 1e-7
"""Hits of one ray closer than this in z (mm) are one hit (a shared edge or vertex)."""

_PAIR_CHUNK = 4_000_000
"""Point-triangle pairs tested per batch; bounds memory at a few hundred MB."""


@dataclass(frozen=True)
class GridSpec:
    """A regular XY grid of ray origins anchored at (x0, y0)."""

    x0: float
    """x of column i = 0 (mm)."""
    y0: float
    """y of row j = 0 (mm)."""
    step: float
    """Grid spacing g (mm)."""
    nx: int
    """Number of columns (i = 0 .. nx-1)."""
    ny: int
    """Number of rows (j = 0 .. ny-1)."""

    @property
    def n_rays(self) -> int:
        """Number of grid rays, nx * ny."""
        return self.nx * self.ny

    def ray_xy(self, ray_index: NDArray[np.int64]) -> NDArray[np.float64]:
        """(M, 2) XY of rays given their flat index i * ny + j."""
        i, j = np.divmod(ray_index, self.ny)
        return np.column_stack([self.x0 + i * self.step, self.y0 + j * self.step])

    @staticmethod
    def over_bounds(lo: NDArray[np.float64], hi: NDArray[np.float64], step: float) -> GridSpec:
        """The grid (x_min + i·g, y_min + j·g) covering the XY box [lo, hi]."""
        eps = 1e-9
        nx = int(np.floor((hi[0] - lo[0]) / step + eps)) + 1
        ny = int(np.floor((hi[1] - lo[1]) / step + eps)) + 1
        return GridSpec(float(lo[0]), float(lo[1]), float(step), nx, ny)


@dataclass(frozen=True)
class Hits:
    """All intersections of a batch of vertical rays, sorted by ray then z."""

    ray: NDArray[np.int64]
    """(H,) index of the ray (query point or flat grid index) of each hit."""
    z: NDArray[np.float64]
    """(H,) height of the hit (mm, mesh frame)."""
    face: NDArray[np.int64]
    """(H,) index of the mesh face that was hit."""
    facing_down: NDArray[np.bool_]
    """(H,) True where the face's outward normal points down (the ray enters)."""

    def __len__(self) -> int:
        return int(self.ray.shape[0])

    def hit_order(self) -> NDArray[np.int64]:
        """(H,) rank of each hit within its ray, 0 = lowest."""
        n = len(self)
        if n == 0:
            return np.zeros(0, dtype=np.int64)
        start = np.r_[True, self.ray[1:] != self.ray[:-1]]
        first = np.maximum.accumulate(np.where(start, np.arange(n), 0))
        return np.arange(n) - first


class VerticalRayCaster:
    """Answers +Z rays against one triangle mesh, exactly and with every hit.

    Args:
        vertices: (V, 3) float mm.
        faces: (F, 3) int indices into vertices.
    """

    def __init__(self, vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> None:
        tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces, dtype=np.int64)]  # (F, 3, 3)
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        keep = area2 != 0.0
        self.n_faces_total = int(tri.shape[0])
        self.face_index: NDArray[np.int64] = np.flatnonzero(keep)
        """(F',) original index of each face that has a non-zero XY projection."""
        tri = tri[keep]
        area2 = area2[keep]
        # Orient every projection counter-clockwise; remember the 3D facing.
        self.facing_down: NDArray[np.bool_] = area2 < 0
        ccw = tri.copy()
        ccw[self.facing_down, 1], ccw[self.facing_down, 2] = tri[self.facing_down, 2], tri[self.facing_down, 1]
        # Directed edges u->v, opposite vertex order (a, b, c): bc, ca, ab.
        u = ccw[:, [1, 2, 0], :2]  # (F', 3, 2)
        v = ccw[:, [2, 0, 1], :2]
        swap = (u[..., 0] > v[..., 0]) | ((u[..., 0] == v[..., 0]) & (u[..., 1] > v[..., 1]))
        start = np.where(swap[..., None], v, u)  # canonical start (F', 3, 2)
        end = np.where(swap[..., None], u, v)  # canonical end
        # Per edge column e: start point, canonical direction, orientation sign, ownership.
        self._px = np.ascontiguousarray(start[..., 0].T)  # (3, F')
        self._py = np.ascontiguousarray(start[..., 1].T)
        self._dx = np.ascontiguousarray((end[..., 0] - start[..., 0]).T)
        self._dy = np.ascontiguousarray((end[..., 1] - start[..., 1]).T)
        self._sign = np.ascontiguousarray(np.where(swap, -1.0, 1.0).T)
        self._z = np.ascontiguousarray(ccw[:, :, 2].T)  # (3, F') z of a, b, c
        self._zmin = tri[:, :, 2].min(axis=1)  # (F',)
        self.lo = tri[:, :, :2].min(axis=1)  # (F', 2)
        self.hi = tri[:, :, :2].max(axis=1)
        self._buckets: tuple[float, NDArray[np.float64], int, int, NDArray[np.int64], NDArray[np.int64]] | None = None

    @property
    def n_faces(self) -> int:
        """Faces with a non-zero XY projection (the only ones a ray can hit)."""
        return int(self.face_index.shape[0])

    def _test(
        self, f: NDArray[np.int64], px: NDArray[np.float64], py: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Pairs (face f[k], point k) that hit (closed triangles), and their heights.

        Edges are tested one at a time on the survivors of the previous one,
        since most pairs from a bucket fail the first or second edge.

        Returns:
            hit: (H,) indices k of the hitting pairs; z: (H,) hit heights.
        """
        k = np.arange(f.shape[0])
        e_all: list[NDArray[np.float64]] = []
        for col in range(3):
            fk = f[k]
            # Canonical-order edge function: bit-identical (up to sign) for both
            # triangles sharing the edge, and exactly zero at its endpoints.
            e = (self._dx[col, fk] * (py[k] - self._py[col, fk]) - self._dy[col, fk] * (px[k] - self._px[col, fk]))
            e *= self._sign[col, fk]
            ok = e >= 0
            k = k[ok]
            e_all = [x[ok] for x in e_all] + [e[ok]]
        fk = f[k]
        e_bc, e_ca, e_ab = e_all
        z = (e_bc * self._z[0, fk] + e_ca * self._z[1, fk] + e_ab * self._z[2, fk]) / (e_bc + e_ca + e_ab)
        return k, z

    def _collect(
        self,
        pair_face: NDArray[np.int64],
        pair_ray: NDArray[np.int64],
        px: NDArray[np.float64],
        py: NDArray[np.float64],
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]:
        k, z = self._test(pair_face, px, py)
        return pair_ray[k], z, pair_face[k]

    def _finish(self, parts: list[tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]]) -> Hits:
        """Sort hits by ray then z and merge coincident ones (see the tie rule)."""
        if parts:
            ray = np.concatenate([x[0] for x in parts])
            z = np.concatenate([x[1] for x in parts])
            f = np.concatenate([x[2] for x in parts])
        else:
            ray, z, f = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
        face = self.face_index[f]
        down = self.facing_down[f]
        order = np.lexsort((face, z, ray))
        ray, z, face, down = ray[order], z[order], face[order], down[order]
        if ray.size:
            new_group = np.r_[True, (ray[1:] != ray[:-1]) | (np.diff(z) > MERGE_TOL)]
            group = np.cumsum(new_group) - 1
            first = np.flatnonzero(new_group)
            # A merged hit faces down if any of its faces does, so the flag
            # does not depend on the order of the mesh's faces.
            down_any = np.zeros(first.size, dtype=bool)
            np.logical_or.at(down_any, group, down)
            ray, z, face, down = ray[first], z[first], face[first], down_any
        return Hits(ray=ray, z=z, face=face, facing_down=down)

    def cast_grid(self, grid: GridSpec) -> Hits:
        """Every hit of every grid ray; ``Hits.ray`` is the flat index i * ny + j."""
        eps = 1e-7
        i0 = np.maximum(np.ceil((self.lo[:, 0] - grid.x0) / grid.step - eps), 0).astype(np.int64)
        i1 = np.minimum(np.floor((self.hi[:, 0] - grid.x0) / grid.step + eps), grid.nx - 1).astype(np.int64)
        j0 = np.maximum(np.ceil((self.lo[:, 1] - grid.y0) / grid.step - eps), 0).astype(np.int64)
        j1 = np.minimum(np.floor((self.hi[:, 1] - grid.y0) / grid.step + eps), grid.ny - 1).astype(np.int64)
        ni = np.maximum(i1 - i0 + 1, 0)
        nj = np.maximum(j1 - j0 + 1, 0)
        count = ni * nj
        parts = []
        for faces in _chunks_by_count(count, _PAIR_CHUNK):
            c = count[faces]
            pair_face = np.repeat(faces, c)
            local = np.arange(pair_face.shape[0]) - np.repeat(np.cumsum(c) - c, c)
            di, dj = np.divmod(local, nj[pair_face])
            gi = i0[pair_face] + di
            gj = j0[pair_face] + dj
            px = grid.x0 + gi * grid.step
            py = grid.y0 + gj * grid.step
            parts.append(self._collect(pair_face, gi * grid.ny + gj, px, py))
        return self._finish(parts)

    def _bucket_index(self) -> tuple[float, NDArray[np.float64], int, int, NDArray[np.int64], NDArray[np.int64]]:
        """A uniform 2D bucket grid over the faces' projections (CSR)."""
        if self._buckets is None:
            lo = self.lo.min(axis=0) if self.n_faces else np.zeros(2)
            hi = self.hi.max(axis=0) if self.n_faces else np.ones(2)
            ext = np.maximum(hi - lo, 1e-9)
            # Buckets of about a third of a typical face: each face registers in
            # ~16 buckets, each query meets few faces beyond those it is in.
            typical = float(np.median(np.max(self.hi - self.lo, axis=1))) if self.n_faces else 1.0
            size = max(typical / 3.0, 1e-6)
            size = max(size, float(np.sqrt(ext[0] * ext[1] / 4e6)))  # at most ~4M buckets
            nbx = int(ext[0] // size) + 1
            nby = int(ext[1] // size) + 1
            b0 = np.floor((self.lo - lo) / size).astype(np.int64)
            b1 = np.floor((self.hi - lo) / size).astype(np.int64)
            nbi = b1[:, 0] - b0[:, 0] + 1
            nbj = b1[:, 1] - b0[:, 1] + 1
            count = nbi * nbj
            face = np.repeat(np.arange(self.n_faces), count)
            local = np.arange(face.shape[0]) - np.repeat(np.cumsum(count) - count, count)
            di, dj = np.divmod(local, nbj[face])
            bucket = (b0[face, 0] + di) * nby + (b0[face, 1] + dj)
            order = np.argsort(bucket, kind="stable")
            start = np.searchsorted(bucket[order], np.arange(nbx * nby + 1))
            self._buckets = (size, lo, nbx, nby, start.astype(np.int64), face[order])
        return self._buckets

    def cast_points(self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None = None) -> Hits:
        """Every hit of a +Z ray at each (x, y); ``Hits.ray`` indexes ``xy``.

        With ``z_max`` (one per ray), faces lying wholly above it are skipped:
        every hit at or below z_max is still found.
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if self.n_faces == 0 or xy.shape[0] == 0:
            return self._finish([])
        size, lo, nbx, nby, start, face_sorted = self._bucket_index()
        bxy = np.floor((xy - lo) / size).astype(np.int64)
        valid = (bxy[:, 0] >= 0) & (bxy[:, 0] < nbx) & (bxy[:, 1] >= 0) & (bxy[:, 1] < nby)
        bucket = np.where(valid, bxy[:, 0] * nby + bxy[:, 1], 0)
        count = np.where(valid, start[bucket + 1] - start[bucket], 0)
        parts = []
        for rays in _chunks_by_count(count, _PAIR_CHUNK):
            c = count[rays]
            pair_ray = np.repeat(rays, c)
            local = np.arange(pair_ray.shape[0]) - np.repeat(np.cumsum(c) - c, c)
            pair_face = face_sorted[start[bucket[pair_ray]] + local]
            if z_max is not None:
                low = self._zmin[pair_face] <= z_max[pair_ray]
                pair_face, pair_ray = pair_face[low], pair_ray[low]
            parts.append(self._collect(pair_face, pair_ray, xy[pair_ray, 0], xy[pair_ray, 1]))
        return self._finish(parts)

    def first_hit_z(self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """(M,) height of the lowest hit of a +Z ray at each (x, y); +inf for a miss.

        With ``z_max``, a ray whose lowest hit is above its z_max may report
        +inf or any hit above z_max (callers only ask whether it is below).
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        hits = self.cast_points(xy, z_max)
        out = np.full(xy.shape[0], np.inf)
        np.minimum.at(out, hits.ray, hits.z)
        return out


def _chunks_by_count(count: NDArray[np.int64], budget: int) -> list[NDArray[np.int64]]:
    """Split indices 0..len(count)-1 into consecutive runs whose counts sum to about budget."""
    n = count.shape[0]
    if n == 0:
        return []
    total = np.cumsum(count)
    out = []
    begin = 0
    while begin < n:
        base = total[begin - 1] if begin else 0
        end = int(np.searchsorted(total, base + budget, side="right"))
        end = max(end, begin + 1)
        out.append(np.arange(begin, min(end, n)))
        begin = end
    return out
