"""Exact extremes of triangles over vertical prisms and coaxial tubes (compiled).

Every collision vacfix checks is one of two questions about a triangle soup:

- **prism**: over an XY footprint (a disk or an axis-aligned rectangle), what is
  the lowest (and highest) z of the triangles? A solid whose lowest point in a
  vertical prism lies above the prism's top does not enter it: the column, the
  cup and the base are such prisms, from the table up. For a planar triangle the
  extremes of z over its part inside the footprint lie at one of: its vertices
  inside the footprint, crossings of its edges with the footprint's boundary,
  the footprint's corners inside it (rectangle), or the two points of the circle
  along the plane's gradient (disk). Checking all of them is exact (no sampling:
  a 1 mm rib between two rays of the 2 mm grid is seen).
- **tube**: in the tool's frame (the axis along +z from the screw point at the
  origin), the same disk range gives the axial extent of a triangle inside the
  tool's infinite cylinder, and the radial distance of the triangle's part
  inside the slab t0 <= z <= t1 from the axis (the clipped triangle's projection:
  zero if the axis pierces it, else the nearest of the segments between its
  clipped corners) gives the clearance.

Triangles are ``(F, 3, 3)`` float64; footprints are queried through a uniform
XY bin grid built once per soup (:func:`build_bins`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit

DISK, RECT = 0, 1
"""Footprint kinds: a disk of radius a, or a rectangle of half sides a, b."""

_REL_FLAT = 1e-12
"""A triangle whose XY area is below this fraction of its squared longest edge counts as
vertical: its extremes over a prism then lie on its edges."""


@jit
def _update(lo: float, hi: float, z: float) -> tuple[float, float]:
    return min(lo, z), max(hi, z)


@jit
def _plane(t: NDArray[np.float64], f: int) -> tuple[float, float, float, bool]:
    """Signed XY area2 and the gradient (gx, gy) of z over the triangle's plane; flat=vertical."""
    x0, y0, z0 = t[f, 0, 0], t[f, 0, 1], t[f, 0, 2]
    e1x, e1y, e1z = t[f, 1, 0] - x0, t[f, 1, 1] - y0, t[f, 1, 2] - z0
    e2x, e2y, e2z = t[f, 2, 0] - x0, t[f, 2, 1] - y0, t[f, 2, 2] - z0
    area2 = e1x * e2y - e1y * e2x
    longest = max(e1x * e1x + e1y * e1y, e2x * e2x + e2y * e2y, (e2x - e1x) ** 2 + (e2y - e1y) ** 2)
    if abs(area2) <= _REL_FLAT * longest or area2 == 0.0:
        return area2, 0.0, 0.0, True
    gx = (e1z * e2y - e2z * e1y) / area2
    gy = (e1x * e2z - e2x * e1z) / area2
    return area2, gx, gy, False


@jit
def _inside(t: NDArray[np.float64], f: int, px: float, py: float, area2: float) -> bool:
    """(px, py) in the triangle's closed XY projection (non-vertical triangle)."""
    s = 1.0 if area2 > 0 else -1.0
    tol = 1e-12 * abs(area2)
    for k in range(3):
        ax, ay = t[f, k, 0], t[f, k, 1]
        bx, by = t[f, (k + 1) % 3, 0], t[f, (k + 1) % 3, 1]
        if s * ((bx - ax) * (py - ay) - (by - ay) * (px - ax)) < -tol:
            return False
    return True


@jit
def tri_disk_range(t: NDArray[np.float64], f: int, cx: float, cy: float, r: float) -> tuple[float, float]:
    """(lowest, highest) z of triangle f over the disk of radius r at (cx, cy); (inf, -inf) if they miss."""
    lo, hi = math.inf, -math.inf
    r2 = r * r
    for k in range(3):
        dx, dy = t[f, k, 0] - cx, t[f, k, 1] - cy
        if dx * dx + dy * dy <= r2:
            lo, hi = _update(lo, hi, t[f, k, 2])
    for k in range(3):
        ax, ay, az = t[f, k, 0], t[f, k, 1], t[f, k, 2]
        bx, by, bz = t[f, (k + 1) % 3, 0], t[f, (k + 1) % 3, 1], t[f, (k + 1) % 3, 2]
        ex, ey = bx - ax, by - ay
        a = ex * ex + ey * ey
        if a == 0.0:
            continue  # a vertical edge: its endpoints decide
        fx, fy = ax - cx, ay - cy
        b = 2.0 * (fx * ex + fy * ey)
        c = fx * fx + fy * fy - r2
        disc = b * b - 4.0 * a * c
        if disc < 0.0:
            continue
        sq = math.sqrt(disc)
        for s in ((-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)):
            if 0.0 <= s <= 1.0:
                lo, hi = _update(lo, hi, az + s * (bz - az))
    area2, gx, gy, flat = _plane(t, f)
    if not flat:
        g = math.hypot(gx, gy)
        ux, uy = (gx / g, gy / g) if g > 0.0 else (1.0, 0.0)
        x0, y0, z0 = t[f, 0, 0], t[f, 0, 1], t[f, 0, 2]
        for sgn in (1.0, -1.0):
            px, py = cx + sgn * r * ux, cy + sgn * r * uy
            if _inside(t, f, px, py, area2):
                lo, hi = _update(lo, hi, z0 + gx * (px - x0) + gy * (py - y0))
    return lo, hi


@jit
def tri_rect_range(t: NDArray[np.float64], f: int, x0: float, y0: float, x1: float, y1: float) -> tuple[float, float]:
    """(lowest, highest) z of triangle f over the rectangle [x0, x1] x [y0, y1]; (inf, -inf) if they miss."""
    lo, hi = math.inf, -math.inf
    for k in range(3):
        px, py = t[f, k, 0], t[f, k, 1]
        if x0 <= px <= x1 and y0 <= py <= y1:
            lo, hi = _update(lo, hi, t[f, k, 2])
    for k in range(3):
        ax, ay, az = t[f, k, 0], t[f, k, 1], t[f, k, 2]
        bx, by, bz = t[f, (k + 1) % 3, 0], t[f, (k + 1) % 3, 1], t[f, (k + 1) % 3, 2]
        ex, ey = bx - ax, by - ay
        if ex != 0.0:
            for xs in (x0, x1):
                s = (xs - ax) / ex
                if 0.0 <= s <= 1.0:
                    y = ay + s * ey
                    if y0 <= y <= y1:
                        lo, hi = _update(lo, hi, az + s * (bz - az))
        if ey != 0.0:
            for ys in (y0, y1):
                s = (ys - ay) / ey
                if 0.0 <= s <= 1.0:
                    x = ax + s * ex
                    if x0 <= x <= x1:
                        lo, hi = _update(lo, hi, az + s * (bz - az))
    area2, gx, gy, flat = _plane(t, f)
    if not flat:
        xa, ya, za = t[f, 0, 0], t[f, 0, 1], t[f, 0, 2]
        for px in (x0, x1):
            for py in (y0, y1):
                if _inside(t, f, px, py, area2):
                    lo, hi = _update(lo, hi, za + gx * (px - xa) + gy * (py - ya))
    return lo, hi


@jit
def _seg_origin(ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from the origin to the segment a-b in 2D."""
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    s = 0.0 if den == 0.0 else min(1.0, max(0.0, -(ax * dx + ay * dy) / den))
    return math.hypot(ax + s * dx, ay + s * dy)


@jit
def tri_slab_radial(t: NDArray[np.float64], f: int, t0: float, t1: float) -> float:
    """Distance from the z axis of triangle f's part with t0 <= z <= t1; inf if it has none."""
    px = np.empty(9)
    py = np.empty(9)
    m = 0
    for k in range(3):
        z = t[f, k, 2]
        if t0 <= z <= t1:
            px[m], py[m] = t[f, k, 0], t[f, k, 1]
            m += 1
    for k in range(3):
        ax, ay, az = t[f, k, 0], t[f, k, 1], t[f, k, 2]
        bx, by, bz = t[f, (k + 1) % 3, 0], t[f, (k + 1) % 3, 1], t[f, (k + 1) % 3, 2]
        dz = bz - az
        if dz == 0.0:
            continue
        for zs in (t0, t1):
            s = (zs - az) / dz
            if 0.0 < s < 1.0:
                px[m], py[m] = ax + s * (bx - ax), ay + s * (by - ay)
                m += 1
    if m == 0:
        return math.inf
    area2, gx, gy, flat = _plane(t, f)
    if not flat and _inside(t, f, 0.0, 0.0, area2):
        z = t[f, 0, 2] + gx * (0.0 - t[f, 0, 0]) + gy * (0.0 - t[f, 0, 1])
        if t0 <= z <= t1:
            return 0.0  # the axis pierces the triangle inside the slab
    best = math.inf
    for a in range(m):
        best = min(best, math.hypot(px[a], py[a]))
        for b in range(a + 1, m):
            best = min(best, _seg_origin(px[a], py[a], px[b], py[b]))
    return best


def build_bins(tris: NDArray[np.float64], cell: float, max_side: int = 512) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """A uniform XY bin grid of a triangle soup, for footprint queries.

    Returns:
        grid: (5,) x0, y0, cell, nx, ny; start: (nx*ny + 1,) CSR offsets; items: triangle indices per bin.
    """
    if tris.shape[0] == 0:
        return np.array([0.0, 0.0, 1.0, 1.0, 1.0]), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo = tris[:, :, :2].min(axis=1)  # (F, 2)
    hi = tris[:, :, :2].max(axis=1)
    g0 = lo.min(axis=0)
    ext = np.maximum(hi.max(axis=0) - g0, 1e-9)
    cell = max(float(cell), float(ext.max()) / max_side, 1e-6)
    nx, ny = int(ext[0] // cell) + 1, int(ext[1] // cell) + 1
    i0 = np.clip(((lo[:, 0] - g0[0]) // cell).astype(np.int64), 0, nx - 1)
    i1 = np.clip(((hi[:, 0] - g0[0]) // cell).astype(np.int64), 0, nx - 1)
    j0 = np.clip(((lo[:, 1] - g0[1]) // cell).astype(np.int64), 0, ny - 1)
    j1 = np.clip(((hi[:, 1] - g0[1]) // cell).astype(np.int64), 0, ny - 1)
    wi, wj = i1 - i0 + 1, j1 - j0 + 1
    count = wi * wj
    owner = np.repeat(np.arange(tris.shape[0]), count)
    local = np.arange(owner.size) - np.repeat(np.cumsum(count) - count, count)
    ci = i0[owner] + local // wj[owner]
    cj = j0[owner] + local % wj[owner]
    key = ci * ny + cj
    # Within a bin, lowest triangles first: a query for the lowest point stops at the
    # first triangle whose lowest corner lies above what it has found.
    order = np.lexsort((tris[:, :, 2].min(axis=1)[owner], key))
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    np.cumsum(np.bincount(key, minlength=nx * ny), out=start[1:])
    return np.array([g0[0], g0[1], cell, nx, ny], dtype=np.float64), start, owner[order].astype(np.int64)


@jit
def footprint_lowest(tris: NDArray[np.float64], grid: NDArray[np.float64], start: NDArray[np.int64], items: NDArray[np.int64],
                     cx: NDArray[np.float64], cy: NDArray[np.float64], kind: int, a: float, b: float) -> NDArray[np.float64]:
    """(Q,) lowest z of the soup over each footprint centred at (cx, cy); +inf where it has none.

    kind DISK: radius a; kind RECT: half sides a (x) and b (y). The bins hold their
    triangles lowest first (:func:`build_bins`), so each bin is read only up to the
    first triangle that cannot lower the answer.
    """
    q = cx.shape[0]
    lo = np.full(q, math.inf)
    n_f = tris.shape[0]
    if n_f == 0:
        return lo
    zmin = np.empty(n_f)
    for f in range(n_f):
        zmin[f] = min(tris[f, 0, 2], tris[f, 1, 2], tris[f, 2, 2])
    stamp = np.full(n_f, -1, dtype=np.int64)
    gx0, gy0, cell = grid[0], grid[1], grid[2]
    nx, ny = int(grid[3]), int(grid[4])
    hx = a
    hy = a if kind == DISK else b
    for k in range(q):
        x0, x1, y0, y1 = cx[k] - hx, cx[k] + hx, cy[k] - hy, cy[k] + hy
        i0 = max(0, int(math.floor((x0 - gx0) / cell)))
        i1 = min(nx - 1, int(math.floor((x1 - gx0) / cell)))
        j0 = max(0, int(math.floor((y0 - gy0) / cell)))
        j1 = min(ny - 1, int(math.floor((y1 - gy0) / cell)))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                c = i * ny + j
                for p in range(start[c], start[c + 1]):
                    f = items[p]
                    if zmin[f] >= lo[k]:
                        break  # the rest of this bin lies higher still
                    if stamp[f] == k:
                        continue
                    stamp[f] = k
                    if (max(tris[f, 0, 0], tris[f, 1, 0], tris[f, 2, 0]) < x0 or min(tris[f, 0, 0], tris[f, 1, 0], tris[f, 2, 0]) > x1
                            or max(tris[f, 0, 1], tris[f, 1, 1], tris[f, 2, 1]) < y0
                            or min(tris[f, 0, 1], tris[f, 1, 1], tris[f, 2, 1]) > y1):
                        continue
                    if kind == DISK:
                        zl, _ = tri_disk_range(tris, f, cx[k], cy[k], a)
                    else:
                        zl, _ = tri_rect_range(tris, f, x0, y0, x1, y1)
                    lo[k] = min(lo[k], zl)
    return lo


@jit
def tube_query(tris: NDArray[np.float64], t0: float, t1: float, r: float) -> tuple[float, float, int]:
    """The soup against the tube radius r, t0 <= z <= t1 about the z axis (the tool's frame).

    Returns:
        rho: smallest distance from the axis of any part with t0 <= z <= t1 (inf if none);
        first: the largest z inside the tube (where a tool coming down its axis meets the
            soup first), -inf if nothing is inside;
        face: the triangle of that first contact (-1 if none).
    """
    rho = math.inf
    first = -math.inf
    face = -1
    for f in range(tris.shape[0]):
        d = tri_slab_radial(tris, f, t0, t1)
        if d < rho:
            rho = d
        if d < r:
            zl, zh = tri_disk_range(tris, f, 0.0, 0.0, r)
            if zl <= t1 and zh >= t0:
                z = min(zh, t1)
                if z > first:
                    first, face = z, f
    return rho, first, face
