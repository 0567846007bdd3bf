"""The compliance model: what passive balloons actually do — vacfix's judge.

Each cup j sits at its contact p_j with the cup-seat normal n_j (into the
part) and a local frame (t1, t2, n_j). Its balloon is a linear 6-DOF spring
at p_j, from the cup file:

* translation: k_t along t1 and t2, k_n along n_j;
* rotation: k_b = k_n r^2 / 2 about t1 and t2 (the normal stiffness spread
  evenly on the cup's ring of radius r), k_tau = k_t r^2 about n_j (the
  tangential stiffness on the ring).

The part is rigid. Its small twist u = (delta, theta) about the COM c moves
cup j's centre by delta + theta x (p_j - c); in the cup frame that is
q_j = G_j u, G_j = [[R_j^T, -R_j^T [p_j - c]x], [0, R_j^T]], and the cup
pushes back with the local wrench w_j = -D G_j u, D = diag(k_t, k_t, k_n,
k_b, k_b, k_tau). Equilibrium with the external wrench W (gravity, press,
torque; see :mod:`vacfix.models.loads`) is the stiffness method,

    K u = W,   K = sum_j G_j^T D G_j,

valid for any number of cups (K is positive definite even for one cup). The
vacuum pulls each sealed cup with f_max, balanced at rest by the balloon's
pre-compression, so it changes no spring force but adds f_max to the ring's
contact load. W is affine in the press f, hence so are u and every w_j.

**Limits** ("holds" means none is reached for any press from 0 to the
required one). Per cup, with N the net normal force (push > 0), T the
tangential force, M the bending moment and tau the torsion it carries:

* pull-off: N < -f_max (Dex-Net 3.0's suction limit);
* peel: |M| > (r / 2)(N + f_max). The ring's contact load is N + f_max;
  a bending moment M tilts its distribution linearly, and the ring starts
  to lift (the seal leaks) when |M| exceeds (r / 2)(N + f_max). Chosen over
  the later tipping limit r (N + f_max) because a lifted lip loses vacuum;
* slide / twist: |T| + |tau| / r > mu (N + f_max). The friction budget of the
  ring is mu (N + f_max); pure sliding uses it as the exact circle |T|, pure
  torsion as |tau| / r, and the straight line between them is a conservative
  (inner) bound of the ring's combined limit surface.

Per part: moves (the COM moves more than ``move_tol_mm`` under the press,
from the pose settled under gravity) and tilts (it turns more than
``tilt_tol_deg``) — MuJoCo's pass criterion, so that a plan the judge holds
is one the simulation holds.

Each limit is affine or a second-order cone in f, so its exit press is
exact (:mod:`vacfix.models.limits`). The compiled core takes optional error
bounds on every coefficient: with zeros it is the exact judge; with the
bounds of a group of configurations it is the search's upper bound (a
limit's widened form can only allow more press). One implementation
(:mod:`vacfix.models.compliance_core`, with the group bounds and gravity's
softening in :mod:`vacfix.models.softening`) serves the search, the report
and the robustness check; this module is its Python-level API.

Units inside the core are scaled for conditioning: rotations by a length
``ell`` (u~ = (delta, ell theta)), moments by 1 / ell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix.models.compliance_core import (
    LIMITS,
    MOVES,
    PEEL,
    PULL,
    SCRATCH,
    SLIDE,
    TILTS,
    TWIST,
    judge_cases,
)
from vacfix.models.frames import cup_frames
from vacfix.models.limits import INF
from vacfix.models.linalg import inverse_spd
from vacfix.models.softening import case_eta, cups_eta, lever_range, moment_caps, soft_inverse, soft_solve, softening

__all__ = [
    "GEO", "LIMITS", "MOVES", "PEEL", "PULL", "SCRATCH", "SLIDE", "TILTS", "TWIST", "ComplianceParams", "ComplianceResult",
    "candidate_matrices", "case_eta", "cups_eta", "evaluate", "exact_geo",
    "judge_cases", "lever_range", "moment_caps", "scale_loads", "soft_inverse", "soft_solve", "softening",
]

GEO = 5
"""Columns of a group row: (dr, alpha, dq, lever_lo, lever_hi), see judge_cases."""


@dataclass(frozen=True)
class ComplianceParams:
    """What the judge needs besides the contacts and the loads."""

    radius: float
    """Cup radius r (mm)."""
    f_max: float
    """Vacuum preload and suction limit per cup (N)."""
    mu: float
    """Coulomb friction of the balloon on the part."""
    k_normal: float
    """Normal stiffness k_n of one balloon (N/mm)."""
    k_tangential: float
    """Tangential stiffness k_t of one balloon (N/mm)."""
    move_tol_mm: float = 1.0
    """Largest COM displacement under the press (mm)."""
    tilt_tol_deg: float = 1.0
    """Largest rotation under the press (degrees)."""
    ell: float = 50.0
    """Length scaling rotations and moments in the core (mm); any positive
    value gives the same answers up to rounding."""

    @property
    def k_bending(self) -> float:
        """k_b = k_n r^2 / 2 (N·mm/rad)."""
        return self.k_normal * self.radius**2 / 2.0

    @property
    def k_torsion(self) -> float:
        """k_tau = k_t r^2 (N·mm/rad)."""
        return self.k_tangential * self.radius**2

    def vector(self) -> NDArray[np.float64]:
        """(11,) [f_max, mu, r, peel arm r/2, ell, move tol mm, tilt tol rad, k_t, k_n, k_b, k_tau] for the core."""
        return np.array([self.f_max, self.mu, self.radius, self.radius / 2.0, self.ell,
                         self.move_tol_mm, math.radians(self.tilt_tol_deg),
                         self.k_tangential, self.k_normal, self.k_bending, self.k_torsion])


def candidate_matrices(
    points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], p: ComplianceParams
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-candidate scaled stiffness and wrench maps.

    Args:
        points: (C, 3) contact points (mm).
        normals: (C, 3) unit cup normals into the part.
        com: (3,) centre of mass, the reference point of twists and wrenches.

    Returns:
        k: (C, 6, 6) the cup's contribution G^T D G to K, scaled;
        h: (C, 6, 6) the map from the scaled twist to the cup's scaled local
        wrench (T1, T2, N, M1 / ell, M2 / ell, tau / ell), with the sign of the
        force on the part: w = -h u.
    """
    c = points.shape[0]
    rot = cup_frames(normals)  # (C, 3, 3) columns t1, t2, n
    rt = rot.transpose(0, 2, 1)  # R^T
    r = points - com
    skew = np.zeros((c, 3, 3))
    skew[:, 0, 1], skew[:, 0, 2] = -r[:, 2], r[:, 1]
    skew[:, 1, 0], skew[:, 1, 2] = r[:, 2], -r[:, 0]
    skew[:, 2, 0], skew[:, 2, 1] = -r[:, 1], r[:, 0]
    g = np.zeros((c, 6, 6))  # G S^-1: columns of theta scaled by 1 / ell
    g[:, :3, :3] = rt
    g[:, :3, 3:] = -(rt @ skew) / p.ell
    g[:, 3:, 3:] = rt / p.ell
    d = np.array([p.k_tangential, p.k_tangential, p.k_normal, p.k_bending, p.k_bending, p.k_torsion])
    dg = d[None, :, None] * g  # (C, 6, 6)
    k = np.einsum("cji,cjk->cik", g, dg)
    h = dg.copy()
    h[:, 3:, :] /= p.ell  # moments scaled by 1 / ell
    return k, h


def exact_geo(points: NDArray[np.float64], com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(C, 5) each candidate as a group of one (see judge_cases): zero sizes, its lever com_z - z twice."""
    geo = np.zeros((points.shape[0], GEO))
    geo[:, 3] = geo[:, 4] = com[2] - points[:, 2]
    return geo


def scale_loads(w: NDArray[np.float64], ell: float) -> NDArray[np.float64]:
    """(L, 6) wrenches with moments divided by ell (the core's units)."""
    out = np.array(w, dtype=np.float64, copy=True)
    out[:, 3:] /= ell
    return out



@dataclass(frozen=True)
class ComplianceResult:
    """The judge's answer for one configuration under each load case."""

    threshold: NDArray[np.float64]
    """(L,) first-limit press of each load case (N); 0 if it fails under gravity alone."""
    limit: NDArray[np.int64]
    """(L,) limit code (index into LIMITS)."""
    cup: NDArray[np.int64]
    """(L,) 0-based cup that reaches it (-1 for a part-level limit)."""
    twist0: NDArray[np.float64]
    """(L, 6) part twist at zero press [mm; rad] about the COM."""
    twist1: NDArray[np.float64]
    """(L, 6) twist per newton of press."""
    wrench0: NDArray[np.float64]
    """(L, n, 6) each cup's local wrench on the part at zero press [T1, T2, N (N); M1, M2, tau (N·mm)]."""
    wrench1: NDArray[np.float64]
    """(L, n, 6) per newton of press."""

    def limit_text(self, case: int) -> str:
        """E.g. 'slide at cup 2', 'tilts', or '' if no limit is ever reached."""
        code = int(self.limit[case])
        if code == 0 or not math.isfinite(float(self.threshold[case])):
            return ""
        name = LIMITS[code]
        return f"{name} at cup {int(self.cup[case]) + 1}" if self.cup[case] >= 0 else name

    def cup_forces(self, case: int, press: float) -> NDArray[np.float64]:
        """(n,) net normal force of each cup at a press (N; push > 0, suction < 0)."""
        return self.wrench0[case, :, 2] + press * self.wrench1[case, :, 2]

    def motion(self, case: int, press: float) -> tuple[float, float]:
        """COM displacement (mm) and rotation (deg) from the settled pose at a press."""
        u = press * self.twist1[case]
        return float(np.linalg.norm(u[:3])), float(np.degrees(np.linalg.norm(u[3:])))


def evaluate(
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    com: NDArray[np.float64],
    w0: NDArray[np.float64],
    w1: NDArray[np.float64],
    p: ComplianceParams,
) -> ComplianceResult:
    """The judge for one configuration (n, 3) under load cases (L, 6), with its forces."""
    k, h = candidate_matrices(points, normals, com, p)
    n = points.shape[0]
    sel = np.arange(n, dtype=np.int64)
    s0, s1 = scale_loads(w0, p.ell), scale_loads(w1, p.ell)
    cases = w0.shape[0]
    out = np.zeros((cases, 3))
    u = np.zeros((cases, 2, 6))
    w = np.zeros((cases, n, 2, 6))
    ksum, kinv = np.zeros((6, 6)), np.empty((6, 6))
    for j in range(n):  # summed in the order the search's kernels sum them
        ksum += k[j]
    if inverse_spd(ksum, kinv, np.zeros((6, 6))) > 0.0:
        judge_cases(kinv, h, sel, exact_geo(points, com), s0, s1, np.arange(cases, dtype=np.int64), p.vector(), bar=-INF, out=out,
                    record=True, u_out=u, w_out=w, scratch=np.empty(SCRATCH))
    else:  # not positive definite: it tips over under its own weight (press 0)
        out[:, 2] = -1
    unscale = np.array([1, 1, 1, 1 / p.ell, 1 / p.ell, 1 / p.ell])  # twist: theta = u~ / ell
    moments = np.array([1, 1, 1, p.ell, p.ell, p.ell])  # wrench: M = ell M~
    return ComplianceResult(
        threshold=out[:, 0].copy(),
        limit=out[:, 1].astype(np.int64),
        cup=out[:, 2].astype(np.int64),
        twist0=u[:, 0] * unscale,
        twist1=u[:, 1] * unscale,
        wrench0=w[:, :, 0] * moments,
        wrench1=w[:, :, 1] * moments,
    )
