"""The posed frame: a file's unit and up axis, and an extra transform, as one 4x4 matrix.

The posed frame is the world frame: millimetres, +Z up, gravity along -Z.
Posing applies, in order: the unit scale (``units``), the fixed rotation that
turns the file's ``up`` axis into +Z (the convention of
``shared/meshes/cases.yaml``), then an optional 4x4 ``transform`` given in the
posed millimetre frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError

UNIT_SCALE = {"mm": 1.0, "m": 1000.0, "in": 25.4, "cm": 10.0}
"""Scale from a file's unit to millimetres."""

# Rows map file coordinates to posed ones: posed = R @ file.
UP_ROTATIONS: dict[str, NDArray[np.float64]] = {
    "+Z": np.eye(3),
    "-Z": np.diag([1.0, -1.0, -1.0]),
    "+Y": np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),
    "-Y": np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]),
    "+X": np.array([[0, 0, -1.0], [0, 1.0, 0], [1.0, 0, 0]]),
    "-X": np.array([[0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]]),
}


def pose_matrix(units: str = "mm", up: str = "+Z", transform: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """The 4x4 matrix from file coordinates to the posed millimetre frame."""
    if units not in UNIT_SCALE:
        raise ConfigError(f"unknown units {units!r}: use one of {', '.join(UNIT_SCALE)}")
    key = up.upper()
    if not key.startswith(("+", "-")):
        key = "+" + key
    if key not in UP_ROTATIONS:
        raise ConfigError(f"unknown up axis {up!r}: use one of {', '.join(UP_ROTATIONS)}")
    m = np.eye(4)
    m[:3, :3] = UP_ROTATIONS[key] * UNIT_SCALE[units]
    if transform is not None:
        t = np.asarray(transform, dtype=np.float64)
        if t.shape != (4, 4) or not np.all(np.isfinite(t)):
            raise ConfigError("--transform must be 16 finite numbers (a 4x4 matrix, row-major)")
        if abs(np.linalg.det(t[:3, :3])) < 1e-12:
            raise ConfigError("--transform is singular: its 3x3 part must be invertible")
        m = t @ m
    return m
