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

Cost. Which (triangle, ray) pairs get the edge test is decided by scan
conversion, so a triangle costs about the rays it covers, however large:

- ``cast_grid`` (the step-1 grid) walks each triangle's rows j and, per row,
  only the columns i0..i1 that the triangle's edges cut from it;
- ``cast_points`` (arbitrary rays: the seal ring, ...) sorts the rays into
  horizontal strips about one ray spacing high and by x within a strip;
  each triangle is sliced by the strips it spans, and the rays of a strip
  inside the slice's x-range are one contiguous run of the sorted rays.
  Memory is O(faces + rays) plus a bounded batch of pairs; nothing is sized
  by the area of the faces.

Exactness. The row (or strip) slice of a triangle is widened by a margin
(``_MARGIN_REL`` of the coordinates' magnitude, far above the rounding of
the edge functions) and every candidate pair is decided by the same closed
edge-function test. So the hits are those an exhaustive test of every
(triangle, ray) pair gives, bit for bit. Needle triangles (an XY angle below
``_NEEDLE_SIN``), near which rounding reaches farther, fall back to their
bounding box.

The grid, the hits and their merge live in :mod:`vacfix.candidates.rayhits`
(``GridSpec``, ``Hits`` and ``MERGE_TOL`` are importable from here too), the
chunking and the strip table of rays in :mod:`vacfix.candidates.raybatch`.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.raybatch import (
    PAIR_CHUNK,
    SLICE_CHUNK,
    blocks,
    chunks_by_count,
    expand_runs,
    finite_rays,
    grid_coord,
    strip_table,
)
from vacfix.candidates.rayhits import MERGE_TOL, GridSpec, Hits, merge_hits

__all__ = ["MERGE_TOL", "GridSpec", "Hits", "VerticalRayCaster"]


_MARGIN_REL = 1e-9
"""Widening of each slice, relative to the largest |coordinate| (+1 mm). The
edge functions round at ~1e-15 of it, so no hit can fall outside."""

_NEEDLE_SIN = 1e-4
"""Triangles whose smallest XY angle has a smaller sine use their bounding box:
near such a tip rounding reaches ~1/sin times farther than elsewhere."""


class VerticalRayCaster:
    """Answers +Z rays against one triangle mesh, exactly and with every hit.

    Args:
        vertices: (V, 3) float mm.
        faces: (F, 3) int indices into vertices.
    """

    def __init__(self, vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> None:
        vertices = np.asarray(vertices, dtype=np.float64)
        faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        col = [np.ascontiguousarray(vertices[:, d]) for d in range(3)]
        area2 = np.empty(faces.shape[0])
        for block in blocks(faces.shape[0]):
            x, y = (c[faces[block].T] for c in col[:2])  # (3, B) per corner a, b, c
            area2[block] = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0])
        keep = area2 != 0.0
        self.n_faces_total = int(faces.shape[0])
        self.face_index: NDArray[np.int64] = np.flatnonzero(keep)
        """(F',) original index of each face that has a non-zero XY projection."""
        area2 = area2[keep]
        n = self.face_index.shape[0]
        # Orient every projection counter-clockwise; remember the 3D facing.
        self.facing_down: NDArray[np.bool_] = area2 < 0
        # Per edge row e (bc, ca, ab: opposite corner a, b, c): canonical start p and end q,
        # the sign that restores the counter-clockwise direction, and the corner heights.
        self._px, self._py, self._qx, self._qy, self._z = (np.empty((3, n)) for _ in range(5))
        self._sign = np.empty((3, n), dtype=np.int8)
        self._zmin, self._xlo, self._xhi, self._ylo, self._yhi = (np.empty(n) for _ in range(5))
        self._needle: NDArray[np.bool_] = np.empty(n, dtype=bool)
        """(F',) triangles scanned by their bounding box instead of their slices."""
        for block in blocks(n):
            x, y, z = (c[faces[self.face_index[block]].T] for c in col)  # (3, B)
            down = self.facing_down[block]
            for w in (x, y, z):
                w[1, down], w[2, down] = w[2, down], w[1, down]
            # Directed edges u -> v: b -> c, c -> a, a -> b.
            ux, uy, vx, vy = x[[1, 2, 0]], y[[1, 2, 0]], x[[2, 0, 1]], y[[2, 0, 1]]
            swap = (ux > vx) | ((ux == vx) & (uy > vy))
            self._px[:, block] = np.where(swap, vx, ux)
            self._py[:, block] = np.where(swap, vy, uy)
            self._qx[:, block] = np.where(swap, ux, vx)
            self._qy[:, block] = np.where(swap, uy, vy)
            self._sign[:, block] = np.where(swap, -1, 1)
            self._z[:, block] = z
            self._zmin[block] = z.min(axis=0)
            self._xlo[block], self._xhi[block] = x.min(axis=0), x.max(axis=0)
            self._ylo[block], self._yhi[block] = y.min(axis=0), y.max(axis=0)
            # Smallest XY angle: sin = |area2| / (product of its two edges' lengths), largest product.
            len2 = (vx - ux) ** 2 + (vy - uy) ** 2  # (3, B) squared lengths of bc, ca, ab
            longest_pair = np.maximum(np.maximum(len2[1] * len2[2], len2[2] * len2[0]), len2[0] * len2[1])
            self._needle[block] = np.abs(area2[block]) < _NEEDLE_SIN * np.sqrt(longest_pair)
        reach = max(np.abs(self._xlo).max(), np.abs(self._xhi).max(), np.abs(self._ylo).max(), np.abs(self._yhi).max()) if n else 0.0
        self._scale = 1.0 + float(reach)
        self._zscale = float(np.abs(self._z).max()) if n else 0.0

    @property
    def lo(self) -> NDArray[np.float64]:
        """(F', 2) XY minimum corner of each face that a ray can hit."""
        return np.column_stack([self._xlo, self._ylo])

    @property
    def hi(self) -> NDArray[np.float64]:
        """(F', 2) XY maximum corner of each face that a ray can hit."""
        return np.column_stack([self._xhi, self._yhi])

    @property
    def n_faces(self) -> int:
        """Faces with a non-zero XY projection (the only ones a ray can hit)."""
        return int(self.face_index.shape[0])

    def _margin(self, query_scale: float) -> float:
        """Widening (mm) of every slice, for rays whose coordinates reach query_scale."""
        return _MARGIN_REL * (self._scale + query_scale)

    def _test(
        self, f: NDArray[np.int64], px: NDArray[np.float64], py: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Pairs (face f[k], point k) that hit (closed triangles), and their heights.

        Edges are tested one at a time on the survivors of the previous one.

        Returns:
            hit: (H,) indices k of the hitting pairs; z: (H,) hit heights.
        """
        k = np.arange(f.shape[0])
        e_all: list[NDArray[np.float64]] = []
        for col in range(3):
            fk = f[k]
            # Canonical-order edge function: bit-identical (up to sign) for both
            # triangles sharing the edge, and exactly zero at its endpoints.
            sx, sy = self._px[col, fk], self._py[col, fk]
            e = (self._qx[col, fk] - sx) * (py[k] - sy) - (self._qy[col, fk] - sy) * (px[k] - sx)
            e *= self._sign[col, fk]
            ok = e >= 0
            k = k[ok]
            e_all = [x[ok] for x in e_all] + [e[ok]]
        fk = f[k]
        e_bc, e_ca, e_ab = e_all
        z = (e_bc * self._z[0, fk] + e_ca * self._z[1, fk] + e_ab * self._z[2, fk]) / (e_bc + e_ca + e_ab)
        return k, z

    def _slice_x(
        self, f: NDArray[np.int64], ya: NDArray[np.float64], yb: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """x-range of triangle f[k] cut to the band ya[k] <= y <= yb[k]; (+inf, -inf) when they miss.

        The cut is a convex polygon whose corners lie on the triangle's edges,
        so its x-range is that of the edges clipped to the band.
        """
        xl = np.full(f.shape[0], np.inf)
        xr = np.full(f.shape[0], -np.inf)
        for col in range(3):
            sx, sy = self._px[col, f], self._py[col, f]
            ex, ey = self._qx[col, f], self._qy[col, f]
            dy = ey - sy
            y0 = np.maximum(ya, np.minimum(sy, ey))
            y1 = np.minimum(yb, np.maximum(sy, ey))
            meets = y0 <= y1
            flat = dy == 0.0  # a horizontal edge in the band: all of it
            safe = np.where(flat, 1.0, dy)
            t0 = np.where(flat, 0.0, np.clip((y0 - sy) / safe, 0.0, 1.0))
            t1 = np.where(flat, 1.0, np.clip((y1 - sy) / safe, 0.0, 1.0))
            x0 = sx + t0 * (ex - sx)
            x1 = sx + t1 * (ex - sx)
            xl = np.where(meets, np.minimum(xl, np.minimum(x0, x1)), xl)
            xr = np.where(meets, np.maximum(xr, np.maximum(x0, x1)), xr)
        return xl, xr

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
        return merge_hits(ray, z, self.face_index[f], self.facing_down[f])

    def cast_grid(self, grid: GridSpec) -> Hits:
        """Every hit of every grid ray; ``Hits.ray`` is the flat index i * ny + j.

        Each triangle is scanned row by row over the grid points its edges
        enclose (see the module docstring), within its bounding box.
        """
        if self.n_faces == 0:
            return self._finish([])
        eps = 1e-7
        i0 = np.maximum(np.ceil((self._xlo - grid.x0) / grid.step - eps), 0).astype(np.int64)
        i1 = np.minimum(np.floor((self._xhi - grid.x0) / grid.step + eps), grid.nx - 1).astype(np.int64)
        j0 = np.maximum(np.ceil((self._ylo - grid.y0) / grid.step - eps), 0).astype(np.int64)
        j1 = np.minimum(np.floor((self._yhi - grid.y0) / grid.step + eps), grid.ny - 1).astype(np.int64)
        n_rows = np.maximum(j1 - j0 + 1, 0)
        reach = max(abs(grid.x0), abs(grid.y0), abs(grid.x0 + grid.nx * grid.step), abs(grid.y0 + grid.ny * grid.step))
        m = self._margin(reach)
        parts = []
        for faces in chunks_by_count(n_rows, SLICE_CHUNK):
            owner, local = expand_runs(n_rows[faces])
            f = faces[owner]  # (R,) face of each face-row
            gj = j0[f] + local
            y = grid_coord(grid.y0, gj, grid.step)
            xl, xr = self._slice_x(f, y - m, y + m)
            c0 = np.ceil(np.clip((xl - m - grid.x0) / grid.step, -1.0, grid.nx)).astype(np.int64)
            c1 = np.floor(np.clip((xr + m - grid.x0) / grid.step, -1.0, grid.nx)).astype(np.int64)
            needle = self._needle[f]
            c0 = np.where(needle, i0[f], np.maximum(c0, i0[f]))
            c1 = np.where(needle, i1[f], np.minimum(c1, i1[f]))
            count = np.maximum(c1 - c0 + 1, 0)
            for rows in chunks_by_count(count, PAIR_CHUNK):
                k, di = expand_runs(count[rows])
                row = rows[k]
                gi = c0[row] + di
                pj = gj[row]
                px, py = grid_coord(grid.x0, gi, grid.step), grid_coord(grid.y0, pj, grid.step)
                parts.append(self._collect(f[row], gi * grid.ny + pj, px, py))
        return self._finish(parts)

    def _point_pairs(
        self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None, lowest_first: bool = False
    ) -> Iterator[tuple[NDArray[np.int64], NDArray[np.int64]]]:
        """Batches of candidate pairs (face, ray) for rays at xy, a superset of the hits.

        The rays are sorted into horizontal strips of height ``c`` (about one
        ray spacing), and within a strip into bins along x, with a table of
        where each bin starts; a triangle meets, in each strip it spans, the
        rays of the bins its slice's x-range covers: one contiguous run. With ``lowest_first`` the faces come in order of their
        lowest corner, so a caller after the first hit can skip the rest.
        """
        q_lo, q_hi = xy.min(axis=0), xy.max(axis=0)
        m = self._margin(float(np.abs(xy).max()))
        near = (self._xhi >= q_lo[0] - m) & (self._xlo <= q_hi[0] + m) & (self._yhi >= q_lo[1] - m) & (self._ylo <= q_hi[1] + m)
        if z_max is not None:
            # Faces wholly above every ray's z_max cannot matter.
            near &= self._zmin <= np.max(z_max)
        faces = np.flatnonzero(near)
        if faces.size == 0:
            return
        if lowest_first:
            faces = faces[np.argsort(self._zmin[faces], kind="stable")]
        c, w, n_strips, n_bins, order, start = strip_table(xy, q_lo, q_hi, 1e-6 * self._scale)
        r0 = np.floor(np.clip((self._ylo[faces] - m - q_lo[1]) / c, 0.0, n_strips - 1)).astype(np.int64)
        r1 = np.floor(np.clip((self._yhi[faces] + m - q_lo[1]) / c, 0.0, n_strips - 1)).astype(np.int64)
        spans = r1 - r0 + 1
        for chunk in chunks_by_count(spans, SLICE_CHUNK):
            owner, local = expand_runs(spans[chunk])
            f = faces[chunk[owner]]  # (S,) face of each face-strip
            s = r0[chunk[owner]] + local
            xl, xr = self._slice_x(f, q_lo[1] + s * c - m, q_lo[1] + (s + 1) * c + m)
            needle = self._needle[f]
            xl = np.where(needle, self._xlo[f], xl)
            xr = np.where(needle, self._xhi[f], xr)
            b0 = np.floor(np.clip((xl - m - q_lo[0]) / w, 0.0, n_bins - 1)).astype(np.int64)
            b1 = np.floor(np.clip((xr + m - q_lo[0]) / w, -1.0, n_bins - 1)).astype(np.int64)
            begin = start[s * n_bins + b0]
            count = np.maximum(start[s * n_bins + b1 + 1] - begin, 0)
            for rows in chunks_by_count(count, PAIR_CHUNK):
                k, offset = expand_runs(count[rows])
                pair_face = f[rows[k]]
                pair_ray = order[begin[rows[k]] + offset]
                if z_max is not None:
                    low = self._zmin[pair_face] <= z_max[pair_ray]
                    pair_face, pair_ray = pair_face[low], pair_ray[low]
                yield pair_face, pair_ray

    def cast_points(self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None = None) -> Hits:
        """Every hit of a +Z ray at each (x, y); ``Hits.ray`` indexes ``xy``.

        With ``z_max`` (one per ray), faces lying wholly above it are skipped:
        every hit at or below z_max is still found. Rays at non-finite (x, y)
        miss.
        """
        xy, z_max, index = finite_rays(xy, z_max)
        if self.n_faces == 0 or xy.shape[0] == 0:
            return self._finish([])
        parts = [
            self._collect(pair_face, index[pair_ray], xy[pair_ray, 0], xy[pair_ray, 1])
            for pair_face, pair_ray in self._point_pairs(xy, z_max)
        ]
        return self._finish(parts)

    def first_hit_z(self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """(M,) height of the lowest hit of a +Z ray at each (x, y); +inf for a miss.

        With ``z_max``, a ray whose lowest hit is above its z_max may report
        +inf or any hit above z_max (callers only ask whether it is below).
        The same as the lowest of ``cast_points``'s hits, without sorting them.
        """
        n_all = np.asarray(xy).reshape(-1, 2).shape[0]
        out = np.full(n_all, np.inf)
        xy, z_max, index = finite_rays(xy, z_max)
        if self.n_faces == 0 or xy.shape[0] == 0:
            return out
        lowest = np.full(xy.shape[0], np.inf)
        # Faces come lowest first; one whose lowest corner lies above a ray's lowest
        # hit so far cannot lower it. The slack covers the rounding of a plane's
        # height (a convex combination of the corners: a few ulp of |z| below them).
        slack = 1e-9 * (1.0 + self._zscale)
        for pair_face, pair_ray in self._point_pairs(xy, z_max, lowest_first=True):
            useful = self._zmin[pair_face] - slack <= lowest[pair_ray]
            pair_face, pair_ray = pair_face[useful], pair_ray[useful]
            k, z = self._test(pair_face, xy[pair_ray, 0], xy[pair_ray, 1])
            np.minimum.at(lowest, pair_ray[k], z)
        out[index] = lowest
        return out
