"""External loads on the part, as wrenches about the COM, affine in the press.

Every model sees a screw as a *load case*: the wrench W(f) = W0 + f·W1 on
the part about its centre of mass c (force N; moment N·mm), with

* W0: gravity (0, 0, -m g) at c, plus the tool torque tau·a (constant
  during the press);
* W1: the press per newton, a at the screw point s: (a; (s - c) x a).

A robust judge adds load cases (a displaced COM, another mass, a shifted
press point) for the same screw; ``screw`` says which screw each belongs to.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix.config import G
from vacfix.errors import VacfixError
from vacfix.inputs.screws import Screw


@dataclass(frozen=True)
class LoadCases:
    """Load cases about the COM, one or more per screw."""

    w0: NDArray[np.float64]
    """(L, 6) wrench at zero press [force N; moment N·mm about the COM]."""
    w1: NDArray[np.float64]
    """(L, 6) wrench per newton of press."""
    screw: NDArray[np.int64]
    """(L,) index of the screw each load case belongs to."""
    n_screws: int
    """Number of screws (load cases map onto 0 .. n_screws - 1)."""
    arm: NDArray[np.float64]
    """(L,) distance of the press point from the COM (mm)."""

    def __post_init__(self) -> None:
        n = self.w0.shape[0]
        if self.w0.shape != (n, 6) or self.w1.shape != (n, 6) or self.screw.shape != (n,) or self.arm.shape != (n,):
            raise VacfixError("LoadCases: w0 and w1 must be (L, 6), screw and arm (L,)")
        if n and (self.screw.min() < 0 or self.screw.max() >= self.n_screws):
            raise VacfixError("LoadCases: screw indices out of range")

    @property
    def n_cases(self) -> int:
        """Number of load cases L."""
        return int(self.w0.shape[0])


def screw_loads(mass_kg: float, com: NDArray[np.float64], screws: Sequence[Screw]) -> LoadCases:
    """One load case per screw: gravity and torque at zero press, the press per newton."""
    s = len(screws)
    w0 = np.zeros((s, 6))
    w1 = np.zeros((s, 6))
    arm = np.zeros(s)
    w0[:, 2] = -mass_kg * G
    for k, screw in enumerate(screws):
        a = np.asarray(screw.axis, dtype=np.float64)
        w0[k, 3:] = screw.torque * a
        w1[k, :3] = a
        w1[k, 3:] = np.cross(np.asarray(screw.position, dtype=np.float64) - com, a)
        arm[k] = float(np.linalg.norm(np.asarray(screw.position, dtype=np.float64) - com))
    return LoadCases(w0=w0, w1=w1, screw=np.arange(s, dtype=np.int64), n_screws=s, arm=arm)
