"""Step 4: cells, configuration enumeration, and the geometric (hull) test.

A configuration is an ``(n,)`` row of indices into the candidate arrays;
a batch of them is an ``(M, n)`` int64 array.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit


def cell_of(xy: NDArray[np.float64], origin: NDArray[np.float64], side: float) -> NDArray[np.int64]:
    """(C, 2) integer cell (ix, iy) of each point; cells of the given side anchored at origin."""
    return np.floor((xy - origin) / side + 1e-12).astype(np.int64)


def compatible_pairs(
    xy: NDArray[np.float64], cells: NDArray[np.int64], spacing: str, footprint: float
) -> NDArray[np.bool_]:
    """(C, C) which candidate pairs may carry two modules together.

    ``spacing="cells"``: different cells (the paper's rule).
    ``spacing="distance"``: XY distance >= footprint (a true collision rule).
    """
    if spacing == "cells":
        same = (cells[:, None, 0] == cells[None, :, 0]) & (cells[:, None, 1] == cells[None, :, 1])
        ok = ~same
    else:
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        ok = d >= footprint - 1e-9
    np.fill_diagonal(ok, False)
    return ok


def count_configurations(ok: NDArray[np.bool_], n: int) -> int:
    """Number of n-subsets whose members are pairwise compatible."""
    c = ok.shape[0]
    if n == 1:
        return c
    if n == 2:
        return int(np.triu(ok, 1).sum())
    if n == 3:
        # Triangles in the compatibility graph; float64 matmul (BLAS) is exact below 2**53.
        upper = np.triu(ok, 1).astype(np.float64)
        paths = upper @ upper  # (C, C): number of j with i<j<k, ok[i,j], ok[j,k]
        return int(round(float((paths * upper).sum())))
    return sum(int(block.shape[0]) for block in iter_configurations(ok, n, 1 << 20))


def iter_configurations(ok: NDArray[np.bool_], n: int, chunk: int = 200_000) -> Iterator[NDArray[np.int64]]:
    """Yield (m, n) blocks of every pairwise-compatible n-subset, rows sorted ascending,
    blocks in lexicographic order."""
    c = ok.shape[0]
    upper = np.triu(ok, 1)
    if n == 1:
        for s in range(0, c, chunk):
            yield np.arange(s, min(c, s + chunk), dtype=np.int64)[:, None]
        return
    if n == 2:
        i, j = np.nonzero(upper)
        for s in range(0, i.size, chunk):
            yield np.column_stack([i[s : s + chunk], j[s : s + chunk]]).astype(np.int64)
        return
    # n >= 3: grow from compatible pairs, keeping rows sorted (i < j < k ...).
    buf: list[NDArray[np.int64]] = []
    size = 0
    i_all, j_all = np.nonzero(upper)
    for i, j in zip(i_all.tolist(), j_all.tolist()):
        common = upper[i] & upper[j]
        if n == 3:
            ks = np.flatnonzero(common)
            if ks.size:
                block = np.empty((ks.size, 3), dtype=np.int64)
                block[:, 0], block[:, 1], block[:, 2] = i, j, ks
                buf.append(block)
                size += ks.size
        else:
            ks = np.flatnonzero(common)
            for k in ks.tolist():
                ls = np.flatnonzero(common & upper[k])
                if ls.size:
                    block = np.empty((ls.size, 4), dtype=np.int64)
                    block[:, 0], block[:, 1], block[:, 2], block[:, 3] = i, j, k, ls
                    buf.append(block)
                    size += ls.size
        if size >= chunk:
            yield np.concatenate(buf)
            buf, size = [], 0
    if buf:
        yield np.concatenate(buf)


# --- compiled: the exact margin of one configuration (the search's leaves and the report) ---

DISKS, OFFSETS = 0, 1
"""Hull rules: the convex hull of the contact disks, or of the paper's ±r·n offset points."""


@jit
def _hull(points: NDArray[np.float64], out: NDArray[np.float64]) -> int:
    """Counter-clockwise convex hull (monotone chain) of points (m, 2) into out; returns its size."""
    m = points.shape[0]
    idx = np.arange(m)
    for i in range(1, m):  # insertion sort by (x, y); m is tiny
        j = i
        while j > 0 and (points[idx[j - 1], 0] > points[idx[j], 0] or (points[idx[j - 1], 0] == points[idx[j], 0] and points[idx[j - 1], 1] > points[idx[j], 1])):
            idx[j - 1], idx[j] = idx[j], idx[j - 1]
            j -= 1
    if m == 1:
        out[0, 0], out[0, 1] = points[0, 0], points[0, 1]
        return 1
    k = 0
    for ii in range(2 * m - 1):  # the lower chain left to right, then the upper one back
        i = ii if ii < m else 2 * m - 2 - ii
        if ii == m:
            floor = k + 1
        elif ii < m:
            floor = 2
        p = points[idx[i]]
        while k >= floor and ((out[k - 1, 0] - out[k - 2, 0]) * (p[1] - out[k - 2, 1]) - (out[k - 1, 1] - out[k - 2, 1]) * (p[0] - out[k - 2, 0])) <= 0.0:
            k -= 1
        out[k, 0], out[k, 1] = p[0], p[1]
        k += 1
    return max(k - 1, 1)


@jit
def _seg_dist(cx: float, cy: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else ((cx - ax) * dx + (cy - ay) * dy) / den
    t = min(1.0, max(0.0, t))
    ex, ey = cx - (ax + t * dx), cy - (ay + t * dy)
    return math.sqrt(ex * ex + ey * ey)


@jit
def signed_distance(c: NDArray[np.float64], points: NDArray[np.float64]) -> float:
    """Signed XY distance from c (2,) to the convex hull of points (m, 2); positive inside."""
    m = points.shape[0]
    hull = np.empty((2 * m + 2, 2))
    h = _hull(points, hull)
    if h <= 2:
        if h == 1:
            return -math.hypot(c[0] - hull[0, 0], c[1] - hull[0, 1])
        return -_seg_dist(c[0], c[1], hull[0, 0], hull[0, 1], hull[1, 0], hull[1, 1])
    inside = True
    d_in = math.inf
    d_out = math.inf
    for e in range(h):
        ax, ay = hull[e, 0], hull[e, 1]
        bx, by = hull[(e + 1) % h, 0], hull[(e + 1) % h, 1]
        ln = math.hypot(bx - ax, by - ay)
        cross = (bx - ax) * (c[1] - ay) - (by - ay) * (c[0] - ax)
        if cross < 0.0:
            inside = False
        d_in = min(d_in, cross / ln)
        d_out = min(d_out, _seg_dist(c[0], c[1], ax, ay, bx, by))
    return d_in if inside else -d_out


@jit
def margin_of(c: NDArray[np.float64], xy: NDArray[np.float64], radius: float, rule: int) -> float:
    """The COM margin (mm, positive inside) of one configuration's contacts xy (n, 2).

    DISKS: the hull of the contact disks of radius r, i.e. r + the signed
    distance to the contacts' hull. OFFSETS: the paper's construction, the
    hull of p ± r·n for the XY unit normal n of every segment between two
    contacts (for two contacts: the band without its round ends).
    """
    n = xy.shape[0]
    if rule == DISKS:
        return radius + signed_distance(c, xy)
    pts = np.empty((2 * n * (n - 1), 2))
    k = 0
    for a in range(n):
        for b in range(a + 1, n):
            dx, dy = xy[b, 0] - xy[a, 0], xy[b, 1] - xy[a, 1]
            ln = max(math.hypot(dx, dy), 1e-300)
            nx, ny = -dy / ln, dx / ln
            for p in (a, b):
                for s in (1.0, -1.0):
                    pts[k, 0] = xy[p, 0] + s * radius * nx
                    pts[k, 1] = xy[p, 1] + s * radius * ny
                    k += 1
    # pts[:, :2] has the type of the search's xy (a strided view): one compiled signed_distance serves both rules
    return signed_distance(c, pts[:, :2])
