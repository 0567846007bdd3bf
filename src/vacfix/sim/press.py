"""What one press is: the tool's load, the press profile, and the trace it leaves (pose, displacement, tilt, seals)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError


class Segment(NamedTuple):
    """One piece of a press profile: the press goes from the previous segment's
    end value (0 at the start) to ``press_n`` over ``duration_s``."""

    duration_s: float
    """Length of the segment (s)."""
    press_n: float
    """Press at the segment's end (N)."""
    torque_sign: float = 1.0
    """Multiplies the load's tool torque during the segment (0 = no torque)."""
    smooth: bool = False
    """Smoothstep (3 s^2 - 2 s^3) instead of a straight line: the press rate is 0
    at both ends, so the balloons' damping carries no load when the press is at
    its top and no mode rings at the corner."""


@dataclass(frozen=True)
class PressLoad:
    """Where and how the tool loads the part."""

    point_mm: NDArray[np.float64]
    """(3,) mm, world frame at the start of the press: the screw point (the tool
    contact), carried with the part from then on."""
    axis: NDArray[np.float64]
    """(3,) direction the tool pushes, world frame at the start (normalised)."""
    torque_nmm: float = 0.0
    """Tool torque about the axis (N·mm)."""

    def __post_init__(self) -> None:
        norm = float(np.linalg.norm(self.axis))
        if not (math.isfinite(norm) and norm > 0):
            raise ConfigError(f"press axis must be a non-zero vector, got {self.axis!r}")
        object.__setattr__(self, "axis", np.asarray(self.axis, float) / norm)
        object.__setattr__(self, "point_mm", np.asarray(self.point_mm, float).reshape(3))


class Pose(NamedTuple):
    """The part's pose."""

    com: NDArray[np.float64]
    """(3,) COM, m, world frame."""
    rot: NDArray[np.float64]
    """(3, 3) body rotation, world frame."""


def rotation_vector(r: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) axis * angle (rad) of a rotation matrix."""
    angle = math.acos(max(-1.0, min(1.0, (float(np.trace(r)) - 1.0) / 2.0)))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    s = math.sin(angle)
    if s < 1e-9:
        return w / 2.0  # small angle: the skew part is the rotation vector
    return w * (angle / (2.0 * s))


@dataclass(frozen=True)
class Trace:
    """One simulated press, sampled every step."""

    press: NDArray[np.float64]
    """(T,) applied press (N)."""
    displacement_mm: NDArray[np.float64]
    """(T,) COM displacement from the reference pose (mm); inf once the simulation blew up."""
    tilt_deg: NDArray[np.float64]
    """(T,) rotation from the reference pose (degrees)."""
    time_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """(T,) time since the press started (s)."""
    offset_mm: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """(3,) COM displacement at the end, world frame (mm)."""
    rotation_rad: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """(3,) rotation vector at the end (rotation · reference^T), world frame (rad)."""
    seal_lost_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """(n,) time into the press each cup lost its seal (s; 0 = before it), nan = still sealed."""

    def exceeds(self, tol_mm: float, tol_deg: float) -> NDArray[np.bool_]:
        """(T,) samples where the part is out of tolerance."""
        return np.asarray(~((self.displacement_mm < tol_mm) & (self.tilt_deg < tol_deg)))

    def first_exceed_press(self, tol_mm: float, tol_deg: float) -> float:
        """The press at the first out-of-tolerance sample (N), inf if none."""
        bad = np.flatnonzero(self.exceeds(tol_mm, tol_deg))
        return float(self.press[bad[0]]) if bad.size else math.inf
