"""Memory the candidate pipeline will need, estimated from the mesh before the work starts.

The ray grid's points are known in expectation before a single ray is cast:
a vertical line at a uniformly random (x, y) crosses the surface, on average,
(sum of the faces' XY-projected areas) / (the box's XY area) times, so a grid
of spacing g finds about ``projected area / g²`` points (P0). Measured on the
example casing (peak resident memory at grids of 2, 1 and 0.5 mm, k of 50,
200 and 800, 600 and 2,400 seal rays), the normals hold about
:data:`BYTES_PER_NEIGHBOUR` bytes per point and neighbour, and the seal test
about :data:`BYTES_PER_SEAL_RAY` bytes per ring ray, at most half of P0 being
below the COM. A run whose estimate exceeds :data:`MEMORY_SHARE` of the memory
available is refused with the flag to change, instead of running out of
memory after minutes of work.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from vacfix.cli.console import Console
from vacfix.cli.flags import UsageError
from vacfix.inputs.files import size_text

BASE_BYTES = 400 << 20
"""The interpreter with numpy, scipy, trimesh and numba loaded."""
BYTES_PER_NEIGHBOUR = 140
BYTES_PER_SEAL_RAY = 200
SUPPORT_SHARE = 0.5
MEMORY_SHARE = 0.8
MANY_POINTS = 1_000_000
"""Above this many expected points, a warning says Steps 1-3 take minutes."""


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux: MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def expected_points(part: Any, grid_mm: float) -> float:
    """Expected number of ray-grid hits (P0) on the posed mesh at this grid spacing."""
    import numpy as np

    tri = np.asarray(part.mesh.triangles, dtype=np.float64)
    if tri.size == 0:
        return 0.0
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    projected = 0.5 * float(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum())
    return projected / (grid_mm * grid_mm)


UNIT_SCALE = {"mm": 1.0, "m": 1000.0, "in": 25.4, "cm": 10.0}
UP_ROWS = {"+Z": ((1, 0, 0), (0, 1, 0), (0, 0, 1)), "-Z": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
           "+Y": ((1, 0, 0), (0, 0, -1), (0, 1, 0)), "-Y": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
           "+X": ((0, 0, -1), (0, 1, 0), (1, 0, 0)), "-X": ((0, 0, 1), (0, 1, 0), (-1, 0, 0))}
"""The posing of :mod:`vacfix.inputs.mesh` (posed = R @ file, scaled), repeated here so that a binary STL's
size is judged before trimesh is imported (tests/test_cli_sizes.py checks the two agree)."""


def stl_expected_points(path: str | Path, units: str, up: str, transform: Any, grid_mm: float) -> float | None:
    """Expected P0 of a binary STL read straight from its bytes (about 0.1 s), or None for other files."""
    import numpy as np

    p = Path(path)
    if p.suffix.lower() != ".stl":
        return None
    try:
        with open(p, "rb") as fh:
            head = fh.read(84)
            if len(head) < 84 or head[:5].lower() == b"solid":
                return None
            n = int.from_bytes(head[80:84], "little")
            if n <= 0 or p.stat().st_size != 84 + 50 * n:
                return None
            rec = np.frombuffer(fh.read(50 * n), dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    except (OSError, ValueError):
        return None
    m = np.array(UP_ROWS.get(up, UP_ROWS["+Z"]), dtype=np.float64) * UNIT_SCALE.get(units, 1.0)
    if transform is not None:
        m = np.asarray(transform, dtype=np.float64).reshape(4, 4)[:3, :3] @ m
    tri = rec["v"].astype(np.float64) @ m.T
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    projected = 0.5 * float(np.nansum(np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])))
    return projected / (grid_mm * grid_mm)


def check_sizes_early(path: str | Path, args: Any, cfg: Any, available: int | None = None) -> None:
    """The memory check of :func:`check_sizes` on a binary STL before the mesh is loaded (no-op for other files)."""
    p0 = stl_expected_points(path, args.units, args.up, args.transform, cfg.grid_mm)
    if p0 is not None:
        _check_memory(p0, cfg, available)


def estimate(part: Any, cfg: Any) -> tuple[float, int, int]:
    """(expected P0, bytes for the normals, bytes for the seal test)."""
    return _estimate(expected_points(part, cfg.grid_mm), cfg)


def _estimate(p0: float, cfg: Any) -> tuple[float, int, int]:
    k = cfg.k_neighbors * (1.3 if cfg.knn_ties == "include" else 1.0)
    rays = cfg.seal_rays + (cfg.seal_disk_rays if cfg.seal_disk else 0)
    return p0, int(p0 * k * BYTES_PER_NEIGHBOUR), int(p0 * SUPPORT_SHARE * rays * BYTES_PER_SEAL_RAY)


def check_sizes(part: Any, cfg: Any, cup: Any, con: Console, available: int | None = None) -> None:
    """Refuse (UsageError naming the flag) a run that would not fit in memory; warn about a long one."""
    p0 = expected_points(part, cfg.grid_mm)
    _check_memory(p0, cfg, available)
    if p0 > MANY_POINTS:
        con.warn(f"--grid {cfg.grid_mm:g} mm gives about {p0:,.0f} surface points: Steps 1-3 will take minutes")


def _check_memory(p0: float, cfg: Any, available: int | None) -> None:
    p0, normals, seal = _estimate(p0, cfg)
    avail = available if available is not None else available_memory()
    need = BASE_BYTES + max(normals, seal)
    if avail is not None and need > MEMORY_SHARE * avail:
        room = max(MEMORY_SHARE * avail - BASE_BYTES, 1.0)
        if normals >= seal:
            grid_ok = cfg.grid_mm * (normals / room) ** 0.5
            raise UsageError(
                f"--grid {cfg.grid_mm:g} mm over this part gives about {p0:,.0f} surface points, whose normals "
                f"(--k {cfg.k_neighbors}) need about {size_text(need)} of memory, more than the {size_text(int(avail))} "
                f"available: use --grid {grid_ok:.2g} or coarser (or a smaller --k)"
            )
        rays_ok = max(3, int(cfg.seal_rays * room / seal))
        raise UsageError(
            f"--seal-rays {cfg.seal_rays} on about {p0 * SUPPORT_SHARE:,.0f} points needs about {size_text(need)} of "
            f"memory, more than the {size_text(int(avail))} available: use --seal-rays {rays_ok} or fewer (or a coarser --grid)"
        )
