"""Step 1.3: the inclination filter (P1)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.normals import inclination_deg


def filter_inclination(normals: NDArray[np.float64], theta_deg: float) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Keep points whose normal is within theta of +Z.

    Returns:
        keep: (N,) bool; angle: (N,) degrees.
    """
    angle = inclination_deg(normals)
    return angle <= theta_deg, angle
