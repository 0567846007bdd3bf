"""The LP bound: the most press any distribution of cup forces could hold.

Passive balloons do not choose their forces (the compliance judge says
which they get), but an upper bound is useful beside it: "with any
admissible distribution, at most X N". The variables are each cup's local
wrench (T1, T2, N, M1, M2, tau) and the press f; the constraints are exact
equilibrium with gravity, the press f·a at the screw and the tool torque,
and the judge's cup-level limits, linearised from *outside* (polygons
circumscribing the circles) so that the LP allows at least everything the
judge allows:

* N >= -f_max;
* T · d_l + s tau / r <= mu (N + f_max) for L directions d_l and s = ±1
  (outside |T| + |tau| / r <= mu (N + f_max));
* M · d_l <= (r / 2)(N + f_max) (outside the peel limit).

HiGHS (scipy) solves it: first at f = 0 (is the part held at all?), then
maximising f. The judge's first-limit press never exceeds this capacity
(property-tested), so the LP is an upper bound on any fixture with these
contacts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from vacfix.models.frames import cup_frames

PRESS_CAP = 10_000.0
"""Capacities at or above this (N) are reported as unbounded."""
FACETS = 16
"""Sides of the polygons around the friction and peel circles."""


@dataclass(frozen=True)
class LPBound:
    """The LP's answer for one configuration and one load case."""

    feasible_at_zero: bool
    """Some admissible distribution holds the part under gravity (and torque) alone."""
    capacity: float
    """Largest press with an admissible distribution (N); inf if unbounded, 0 if none at zero."""


def _system(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], radius: float, f_max: float,
            mu: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Equilibrium matrix (6, 6n) from local cup wrenches to the wrench about the COM, and A_ub x <= b_ub."""
    n = points.shape[0]
    rot = cup_frames(normals)
    a_eq = np.zeros((6, 6 * n))
    for j in range(n):
        r = points[j] - com
        skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        a_eq[:3, 6 * j : 6 * j + 3] = rot[j]
        a_eq[3:, 6 * j : 6 * j + 3] = skew @ rot[j]
        a_eq[3:, 6 * j + 3 : 6 * j + 6] = rot[j]
    phi = 2 * np.pi * np.arange(FACETS) / FACETS
    dirs = np.column_stack([np.cos(phi), np.sin(phi)])
    rows, rhs = [], []
    for j in range(n):
        base = 6 * j
        row = np.zeros(6 * n)
        row[base + 2] = -1.0  # -N <= f_max
        rows.append(row)
        rhs.append(f_max)
        for d in dirs:
            for s in (1.0, -1.0):
                row = np.zeros(6 * n)
                row[base : base + 2] = d
                row[base + 5] = s / radius
                row[base + 2] = -mu
                rows.append(row)
                rhs.append(mu * f_max)
            row = np.zeros(6 * n)
            row[base + 3 : base + 5] = d
            row[base + 2] = -radius / 2
            rows.append(row)
            rhs.append(radius / 2 * f_max)
    return a_eq, np.array(rows), np.array(rhs)


def lp_bounds(
    points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], w0: NDArray[np.float64],
    w1: NDArray[np.float64], radius: float, f_max: float, mu: float,
) -> list[LPBound]:
    """The LP capacity of one configuration (n, 3) for each load case (L, 6)."""
    a_eq, a_ub, b_ub = _system(points, normals, com, radius, f_max, mu)
    m = a_eq.shape[1]
    scale = np.array([1, 1, 1, 0.01, 0.01, 0.01])  # moments in N·m-ish, for conditioning only
    out = []
    free = [(None, None)] * m
    for k in range(w0.shape[0]):
        # sum_j A_j w_j + W0 + f W1 = 0
        zero = linprog(np.zeros(m), A_ub=a_ub, b_ub=b_ub, A_eq=a_eq * scale[:, None], b_eq=-w0[k] * scale, bounds=free, method="highs")
        if zero.status != 0:
            out.append(LPBound(False, 0.0))
            continue
        c = np.zeros(m + 1)
        c[-1] = -1.0
        a_eq_f = np.column_stack([a_eq, w1[k]]) * scale[:, None]
        a_ub_f = np.column_stack([a_ub, np.zeros(a_ub.shape[0])])
        res = linprog(c, A_ub=a_ub_f, b_ub=b_ub, A_eq=a_eq_f, b_eq=-w0[k] * scale, bounds=free + [(0.0, PRESS_CAP)], method="highs")
        if res.status != 0:
            out.append(LPBound(True, 0.0))
            continue
        f = float(res.x[-1])
        out.append(LPBound(True, math.inf if f >= PRESS_CAP * (1 - 1e-9) else f))
    return out
