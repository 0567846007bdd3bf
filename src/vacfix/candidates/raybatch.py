"""Batching for scan conversion: runs, chunks of a bounded size, and the strip table of rays.

The ray caster never builds an array sized by the area of the faces: the
(triangle, row) slices and the (triangle, ray) pairs are expanded from counts
in chunks of about ``SLICE_CHUNK`` and ``PAIR_CHUNK`` entries, and arbitrary
rays are found through a table that sorts them into horizontal strips and, in
a strip, into bins along x.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

PAIR_CHUNK = 1 << 16
"""Point-triangle pairs tested per batch: temporaries that stay in cache and that
the allocator reuses, and batches small enough for ``first_hit_z`` to skip the
faces above each ray's lowest hit found so far."""

SLICE_CHUNK = 1 << 16
"""Triangle rows (or strips) sliced per batch."""

BINS_PER_STRIP = 4
"""Bins along x per strip height in the table of rays (``cast_points``): finer bins
cost table entries, coarser ones extra pairs at the ends of each slice."""


class RayStrips(NamedTuple):
    """Rays sorted into horizontal strips of height ``c`` from y = lo[1], and by bins of width ``w`` from x = lo[0]."""

    c: float
    """Strip height (mm), about the ray spacing."""
    w: float
    """Bin width along x (mm), ``c / BINS_PER_STRIP``."""
    n_strips: int
    """Number of strips."""
    n_bins: int
    """Bins per strip."""
    order: NDArray[np.int64]
    """(N,) the rays by strip, then by bin (stable)."""
    start: NDArray[np.int64]
    """(n_strips * n_bins + 1,) where each bin's rays begin in ``order``."""


def strip_table(xy: NDArray[np.float64], q_lo: NDArray[np.float64], q_hi: NDArray[np.float64], min_height: float) -> RayStrips:
    """The strip table of (N, 2) rays within the box [q_lo, q_hi]; strips at least ``min_height`` high.

    The strip height is about the ray spacing, and each strip is cut into
    ``BINS_PER_STRIP`` bins per strip height along x, so the table has O(rays) entries.
    """
    n = xy.shape[0]
    width, height = float(q_hi[0] - q_lo[0]), float(q_hi[1] - q_lo[1])
    c = max(float(np.sqrt(width * height / n)), max(width, height) / n, min_height)
    w = c / BINS_PER_STRIP
    n_strips, n_bins = int(height // c) + 1, int(width // w) + 1
    strip = np.minimum(np.floor((xy[:, 1] - q_lo[1]) / c).astype(np.int64), n_strips - 1)
    cell = strip * n_bins + np.minimum(np.floor((xy[:, 0] - q_lo[0]) / w).astype(np.int64), n_bins - 1)
    order = np.argsort(cell, kind="stable")  # rays by strip, then by bin
    start = np.zeros(n_strips * n_bins + 1, dtype=np.int64)
    np.cumsum(np.bincount(cell, minlength=n_strips * n_bins), out=start[1:])
    return RayStrips(c=c, w=w, n_strips=n_strips, n_bins=n_bins, order=order, start=start)


def finite_rays(
    xy: NDArray[np.float64], z_max: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.int64]]:
    """The rays at finite (x, y), their z_max, and their index among all rays."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    zm = None if z_max is None else np.broadcast_to(np.asarray(z_max, dtype=np.float64), (xy.shape[0],))
    ok = np.all(np.isfinite(xy), axis=1)
    if ok.all():
        return xy, zm, np.arange(xy.shape[0])
    index = np.flatnonzero(ok)
    return xy[index], None if zm is None else zm[index], index


def grid_coord(origin: float, index: NDArray[np.int64], step: float) -> NDArray[np.float64]:
    """Grid coordinates origin + index * step, computed as :meth:`GridSpec.ray_xy` does."""
    return np.asarray(origin + index * step, dtype=np.float64)


def blocks(n: int, size: int = 1 << 16) -> list[slice]:
    """Consecutive slices of at most ``size`` covering 0..n-1 (cache-sized set-up work)."""
    return [slice(start, min(n, start + size)) for start in range(0, n, size)]


def expand_runs(count: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Runs of the given lengths: the run of each element and its place in the run.

    Returns:
        owner: (sum(count),) k repeated count[k] times; local: (sum(count),) 0..count[k]-1.
    """
    owner = np.repeat(np.arange(count.shape[0]), count)
    local = np.arange(owner.shape[0]) - np.repeat(np.cumsum(count) - count, count)
    return owner, local


def chunks_by_count(count: NDArray[np.int64], budget: int) -> list[NDArray[np.int64]]:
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
