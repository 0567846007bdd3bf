"""What vertical ray casting answers: the grid of rays, the hits, and the tie rule's merge.

The hits of one ray that coincide in z (within ``MERGE_TOL`` mm) are one hit:
a ray through a shared edge or vertex of a continuous surface counts one
crossing (see :mod:`vacfix.candidates.raycast` for the whole tie rule).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

MERGE_TOL = 1e-7
"""Hits of one ray closer than this in z (mm) are one hit (a shared edge or vertex)."""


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



def merge_hits(
    ray: NDArray[np.int64], z: NDArray[np.float64], face: NDArray[np.int64], facing_down: NDArray[np.bool_]
) -> Hits:
    """Sort (H,) hits by ray then z (then face) and merge the coincident ones of each ray.

    A merged hit keeps the z and face of its lowest member (the lowest face
    index among exact ties) and faces down if any of its members does.
    """
    down = facing_down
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
