"""Step 1.1: the all-hits vertical ray grid (P0)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.raycast import GridSpec, VerticalRayCaster
from vacfix.errors import ConfigError


@dataclass(frozen=True)
class GridSample:
    """Every intersection of the +Z ray grid with the mesh, ordered by i, j, z."""

    grid: GridSpec
    """The ray grid (anchored at the bounding-box minimum)."""
    points: NDArray[np.float64]
    """(N, 3) mm, hit positions, posed frame."""
    ray: NDArray[np.int64]
    """(N,) flat grid index i * ny + j of the ray that produced each point."""
    hit_order: NDArray[np.int64]
    """(N,) rank of the hit along its ray, 0 = lowest."""
    face: NDArray[np.int64]
    """(N,) mesh face hit."""
    facing_down: NDArray[np.bool_]
    """(N,) the face's outward normal points down (an underside, as the ray enters)."""

    @property
    def ij(self) -> NDArray[np.int64]:
        """(N, 2) grid column i and row j of each point."""
        return np.column_stack(np.divmod(self.ray, self.grid.ny))


def cast_grid_rays(
    caster: VerticalRayCaster, lo: NDArray[np.float64], hi: NDArray[np.float64], grid_mm: float, max_rays: int
) -> GridSample:
    """Cast the step-1 grid over the XY box [lo, hi] and keep every hit.

    Raises:
        ConfigError: when the grid would exceed ``max_rays``.
    """
    grid = GridSpec.over_bounds(lo, hi, grid_mm)
    if grid.n_rays > max_rays:
        raise ConfigError(
            f"a {grid_mm} mm grid over this part needs {grid.n_rays:,} rays, more than the cap of "
            f"{max_rays:,}: use a coarser --grid, check --units, or raise the cap with --max-rays"
        )
    hits = caster.cast_grid(grid)
    ray_xy = grid.ray_xy(hits.ray)
    points = np.column_stack([ray_xy, hits.z])
    return GridSample(
        grid=grid,
        points=points,
        ray=hits.ray,
        hit_order=hits.hit_order(),
        face=hits.face,
        facing_down=hits.facing_down,
    )
