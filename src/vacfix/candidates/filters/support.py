"""Steps 1.4 and 1.5: visibility from below (P2) and below the COM (P_support)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def filter_visibility(hit_order: NDArray[np.int64]) -> NDArray[np.bool_]:
    """Keep points with nothing of the mesh below them: the lowest hit of each ray."""
    return hit_order == 0


def filter_below_com(points: NDArray[np.float64], z_com: float) -> NDArray[np.bool_]:
    """Keep points strictly below the centre of mass (z_p < z_COM)."""
    return points[:, 2] < z_com
