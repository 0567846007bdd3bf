"""Step 3: structural continuity, the Z-continuity filter (P4)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


def filter_continuity(
    points: NDArray[np.float64],
    neighbours: NDArray[np.float64],
    radius: float,
    delta: float,
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Keep points whose XY neighbourhood of ``radius`` is level within ``delta``.

    Args:
        points: (N, 3) candidates (P3).
        neighbours: (M, 3) the points that form the neighbourhoods (P3 itself
            by default, or every point visible from below).
        radius: neighbourhood radius in XY (mm), the cup radius r.
        delta: largest allowed |z_q - z_p| (mm).

    Returns:
        keep: (N,) bool; max_dz: (N,) largest |z_q - z_p| over the neighbourhood (mm).
    """
    n = points.shape[0]
    max_dz = np.zeros(n)
    if n == 0 or neighbours.shape[0] == 0:
        return np.ones(n, dtype=bool), max_dz
    tree_p = cKDTree(points[:, :2])
    tree_q = cKDTree(neighbours[:, :2])
    pairs = tree_p.sparse_distance_matrix(tree_q, radius, output_type="ndarray")
    dz = np.abs(neighbours[pairs["j"], 2] - points[pairs["i"], 2])
    np.maximum.at(max_dz, pairs["i"], dz)
    return max_dz <= delta, max_dz
