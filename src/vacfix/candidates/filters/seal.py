"""Step 2: contact completeness, the seal ring (P3), and the optional disk test."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.raycast import VerticalRayCaster

_GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def seal_ring_offsets(radius: float, n_rays: int) -> NDArray[np.float64]:
    """(m, 2) XY offsets of m rays evenly on a circle of the given radius."""
    t = 2.0 * np.pi * np.arange(n_rays) / n_rays
    return radius * np.column_stack([np.cos(t), np.sin(t)])


def seal_disk_offsets(radius: float, n_rays: int) -> NDArray[np.float64]:
    """(m, 2) XY offsets spread evenly over a disk (a sunflower / Vogel spiral)."""
    k = np.arange(n_rays)
    rho = radius * np.sqrt((k + 0.5) / n_rays)
    t = k * _GOLDEN_ANGLE
    return np.column_stack([rho * np.cos(t), rho * np.sin(t)])


def _first_hit_dz(caster: VerticalRayCaster, points: NDArray[np.float64], offsets: NDArray[np.float64], height: float) -> NDArray[np.float64]:
    """(N, m) |z_first - z_p| for rays at points + offsets; > height (or inf) wherever the
    first surface is not within height of z_p."""
    n, m = points.shape[0], offsets.shape[0]
    xy = (points[:, None, :2] + offsets[None, :, :]).reshape(-1, 2)  # (N*m, 2)
    # Only surfaces up to z_p + h can decide the test: skip faces wholly above.
    z_max = np.repeat(points[:, 2] + height, m)
    z = caster.first_hit_z(xy, z_max).reshape(n, m)
    return np.abs(z - points[:, 2:3])


def filter_seal(
    caster: VerticalRayCaster,
    points: NDArray[np.float64],
    radius: float,
    n_rays: int,
    height: float,
    ratio: float,
    disk_rays: int = 0,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.bool_]]:
    """Seal test around each point.

    A ring ray hits when the first surface a cup rising from below meets is
    within ``height`` of the point. With ``disk_rays`` > 0, every ray of a
    sunflower pattern over the disk must hit too (the stricter test).

    Returns:
        keep: (N,) bool; hit_ratio: (N,) ring hits / m; disk_ok: (N,) bool
        (all True when the disk test is off).
    """
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, bool), np.zeros(0), np.zeros(0, bool)
    dz = _first_hit_dz(caster, points, seal_ring_offsets(radius, n_rays), height)
    hit_ratio = np.count_nonzero(dz <= height, axis=1) / n_rays
    # Compare counts, not floats: 54/60 must pass tau = 0.9.
    keep = np.count_nonzero(dz <= height, axis=1) >= np.ceil(ratio * n_rays - 1e-9)
    disk_ok = np.ones(n, dtype=bool)
    if disk_rays > 0:
        dzd = _first_hit_dz(caster, points, seal_disk_offsets(radius, disk_rays), height)
        disk_ok = np.all(dzd <= height, axis=1)
        keep &= disk_ok
    return keep, hit_ratio, disk_ok
