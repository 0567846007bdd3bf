"""The area model: each balloon as a ring of frictional contacts with a vacuum preload.

Cup j is a disk of radius r in the tangent plane at p_j (normal n_j, into
the part), discretised as m ring points q_jk. The limits, and where they
come from:

* **Vacuum preload.** A sealed cup pulls the part towards it with its
  suction limit V = f_max (SPEC; the paper's 5.7 N for SGB-10), spread
  evenly over the ring: -V/m along n_j at each ring point. This is Dex-Net
  3.0's suction constraint f_z >= -V (Mahler et al. 2018, as reimplemented in
  GraspGen's ``grasp_gen/dataset/suction.py``): a cup's net normal force
  can go down to -f_max and no further.
* **Unilateral ring contact.** Each ring point pushes with w_jk >= 0. Its
  net normal force is w_jk - V/m, so a cup can resist a tilting moment until
  one side of the ring lifts off (w = 0 there).
* **Friction with the preload.** Coulomb friction on the contact force w,
  which includes the vacuum's share: |t_jk| <= mu w_jk — Dex-Net 3.0's
  friction budget mu (f_z + V), since sum_k w_jk = F_j + V. The cone is
  linearised by an inscribed pyramid of L facets (conservative).
* **Torsion** is not a separate limit: it emerges from the ring points'
  friction at radius r, giving a torsional capacity of r mu (F_j + V) per
  cup — Dex-Net 3.0's torsion limit r mu f_N (without its sqrt(3) factor,
  which comes from their different discretisation).

(a) **Feasibility LP** (scipy HiGHS): is there any admissible set of ring
forces in exact equilibrium with gravity, the press f·a at the screw and
the tool torque, and what is the largest f for which there is (f is an LP
variable)? (b) **Compliance**: each balloon a linear spring (normal k_n,
tangential k_t, shared evenly over its ring), the part rigid; the stiffness
method gives the distribution the fixture actually produces (also for
statically indeterminate n >= 4). It is admissible while no ring point
lifts off and none slips; since both are affine in f, the press at which
the first limit is reached is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from vacfix.models.point import Loads

MOMENT_SCALE = 100.0
"""Moment rows are divided by this (mm) in the LP, for conditioning only."""
PRESS_CAP = 10_000.0
"""LP capacities at or above this (N) are reported as unbounded."""


@dataclass(frozen=True)
class AreaParams:
    """Parameters of the area model (defaults: SPEC and the sgb10 catalogue entry)."""

    radius: float = 8.7
    """Cup radius r (mm)."""
    f_max: float = 5.7
    """Vacuum preload / suction limit V per cup (N)."""
    mu: float = 0.5
    """Coulomb friction coefficient."""
    ring_points: int = 12
    """Contact points m on each cup's ring."""
    facets: int = 8
    """Facets L of the linearised friction cone."""
    k_normal: float = 2.0
    """Normal stiffness of one balloon (N/mm)."""
    k_tangential: float = 1.0
    """Tangential stiffness of one balloon (N/mm)."""


@dataclass(frozen=True)
class Ring:
    """The ring points of n cups."""

    q: NDArray[np.float64]
    """(n, m, 3) ring point positions (mm)."""
    n: NDArray[np.float64]
    """(n, 3) cup normals."""
    u: NDArray[np.float64]
    """(n, 3) first tangent of each cup."""
    v: NDArray[np.float64]
    """(n, 3) second tangent."""


def tangent_basis(normals: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(n, 3), (n, 3): an orthonormal tangent pair for each unit normal (deterministic)."""
    ref = np.where(np.abs(normals[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(normals, ref)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(normals, u)
    return u, v


def make_ring(points: NDArray[np.float64], normals: NDArray[np.float64], radius: float, m: int) -> Ring:
    """Ring points of each cup: p + r (cos t u + sin t v), t = 2 pi k / m."""
    nrm = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    u, v = tangent_basis(nrm)
    t = 2 * np.pi * np.arange(m) / m
    q = points[:, None, :] + radius * (np.cos(t)[None, :, None] * u[:, None, :] + np.sin(t)[None, :, None] * v[:, None, :])
    return Ring(q=q, n=nrm, u=u, v=v)


def _wrench(force: NDArray[np.float64], at: NDArray[np.float64], com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 6) wrench about com of forces (..., 3) applied at points (..., 3)."""
    return np.concatenate([force, np.cross(at - com, force)], axis=-1)


def contact_generators(ring: Ring, com: NDArray[np.float64], p: AreaParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Generator wrenches (6, n*m*L) of the linearised cones, and the vacuum wrench (6,).

    A ring point's contact force is sum_l lambda_l (n + mu d_l) with lambda >= 0
    (so w = sum lambda, tangential part in mu·w·conv{d_l}), plus the vacuum
    share -V/m n.
    """
    n_cups, m = ring.q.shape[:2]
    phi = 2 * np.pi * np.arange(p.facets) / p.facets
    d = np.cos(phi)[None, :, None] * ring.u[:, None, :] + np.sin(phi)[None, :, None] * ring.v[:, None, :]  # (n, L, 3)
    gen = ring.n[:, None, :] + p.mu * d  # (n, L, 3)
    forces = np.broadcast_to(gen[:, None, :, :], (n_cups, m, p.facets, 3))
    at = np.broadcast_to(ring.q[:, :, None, :], (n_cups, m, p.facets, 3))
    g = _wrench(forces, at, com).reshape(-1, 6).T  # (6, n*m*L)
    vac = _wrench(-p.f_max / m * np.broadcast_to(ring.n[:, None, :], ring.q.shape), ring.q, com).sum(axis=(0, 1))
    return g, vac


@dataclass(frozen=True)
class LPResult:
    """Feasibility LP of one configuration under one screw's loads."""

    feasible_at_zero: bool
    """An admissible distribution holds the part under gravity (and torque) alone."""
    capacity: float
    """Largest press force (N) for which one exists; inf if unbounded, 0 if none at zero."""


def lp_capacity(g: NDArray[np.float64], w_fixed: NDArray[np.float64], w_press: NDArray[np.float64]) -> LPResult:
    """max f s.t. G lambda + f w_press = -w_fixed, lambda >= 0, 0 <= f <= PRESS_CAP (HiGHS).

    The part must be held all along the ramp from 0 to f. The feasible presses
    form an interval (the LP's feasible set is convex), so it is checked at 0
    first; a press that only helps from some f > 0 on does not count.
    """
    if not lp_feasible(g, w_fixed):
        return LPResult(False, 0.0)
    scale = np.array([1, 1, 1, 1 / MOMENT_SCALE, 1 / MOMENT_SCALE, 1 / MOMENT_SCALE])
    a_eq = np.column_stack([g * scale[:, None], w_press * scale])
    b_eq = -w_fixed * scale
    c = np.zeros(a_eq.shape[1])
    c[-1] = -1.0
    bounds = [(0, None)] * g.shape[1] + [(0, PRESS_CAP)]
    res = linprog(c, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if res.status != 0:
        return LPResult(False, 0.0)
    f = float(res.x[-1])
    return LPResult(True, np.inf if f >= PRESS_CAP * (1 - 1e-9) else f)


def lp_feasible(g: NDArray[np.float64], w_total: NDArray[np.float64]) -> bool:
    """Whether G lambda = -w_total has a solution with lambda >= 0."""
    scale = np.array([1, 1, 1, 1 / MOMENT_SCALE, 1 / MOMENT_SCALE, 1 / MOMENT_SCALE])
    res = linprog(np.zeros(g.shape[1]), A_eq=g * scale[:, None], b_eq=-w_total * scale, bounds=[(0, None)] * g.shape[1], method="highs")
    return bool(res.status == 0)


@dataclass(frozen=True)
class Compliance:
    """What compliant balloons do, as affine functions of the press force f."""

    u0: NDArray[np.float64]
    """(6,) part displacement [translation mm; rotation rad] at f = 0."""
    u1: NDArray[np.float64]
    """(6,) displacement per newton of press."""
    push0: NDArray[np.float64]
    """(n, m) ring contact forces w (including the vacuum's share) at f = 0 (N)."""
    push1: NDArray[np.float64]
    """(n, m) per newton of press."""
    tang0: NDArray[np.float64]
    """(n, m, 3) tangential ring forces at f = 0 (N)."""
    tang1: NDArray[np.float64]
    """(n, m, 3) per newton of press."""
    threshold: float
    """Press at which the first limit is reached (N); inf if never; 0 if already at f = 0."""
    first_limit: str
    """Which limit: 'lift-off at cup j', 'slip at cup j', or '' if none."""
    vacuum: float
    """Vacuum preload per cup (N)."""
    holds_at_zero: bool = True
    """No limit exceeded under gravity (and torque) alone."""

    def cup_normal(self, f: float) -> NDArray[np.float64]:
        """(n,) net normal force of each cup at press f (N; negative = suction)."""
        return (self.push0 + f * self.push1).sum(axis=1) - self.vacuum


def compliance(
    ring: Ring, com: NDArray[np.float64], p: AreaParams, w_fixed: NDArray[np.float64], w_press: NDArray[np.float64]
) -> Compliance:
    """The stiffness method: K u = w_ext, ring forces from the springs, and the first limit.

    The vacuum pull and the balloons' matching pre-compression cancel on the
    part, so only the external wrench moves it; each ring point then pushes
    with V/m plus its spring force.
    """
    n_cups, m = ring.q.shape[:2]
    nn = np.einsum("ci,cj->cij", ring.n, ring.n)  # (n, 3, 3)
    kq = (p.k_normal / m) * nn + (p.k_tangential / m) * (np.eye(3)[None] - nn)  # per ring point (n, 3, 3)
    r = ring.q - com  # (n, m, 3)
    # J_q = [I, -[r]x]: displacement of q for twist (delta, theta).
    skew = np.zeros((n_cups, m, 3, 3))
    skew[..., 0, 1], skew[..., 0, 2] = -r[..., 2], r[..., 1]
    skew[..., 1, 0], skew[..., 1, 2] = r[..., 2], -r[..., 0]
    skew[..., 2, 0], skew[..., 2, 1] = -r[..., 1], r[..., 0]
    jac = np.concatenate([np.broadcast_to(np.eye(3), (n_cups, m, 3, 3)), -skew], axis=3)  # (n, m, 3, 6)
    kj = np.einsum("cij,cmjk->cmik", kq, jac)  # (n, m, 3, 6)
    stiff = np.einsum("cmji,cmjk->ik", jac, kj)  # (6, 6)
    u = np.linalg.solve(stiff, np.column_stack([w_fixed, w_press]))  # (6, 2)
    f_springs = -np.einsum("cmik,kp->cmip", kj, u)  # (n, m, 3, 2) force on the part
    normal = np.einsum("cmip,ci->cmp", f_springs, ring.n)  # (n, m, 2)
    tang = f_springs - normal[:, :, None, :] * ring.n[:, None, :, None]
    push0 = p.f_max / m + normal[..., 0]
    push1 = normal[..., 1]
    t0, t1 = tang[..., 0], tang[..., 1]
    # Limits as g(f) = a + b f <= 0: lift-off -w <= 0; slip e_l·t - mu cos(pi/L) w <= 0.
    phi = (2 * np.arange(p.facets) + 1) * np.pi / p.facets
    e = np.cos(phi)[None, :, None] * ring.u[:, None, :] + np.sin(phi)[None, :, None] * ring.v[:, None, :]  # facet normals (n, L, 3)
    k = p.mu * np.cos(np.pi / p.facets)
    a_slip = np.einsum("cmi,cli->cml", t0, e) - k * push0[..., None]
    b_slip = np.einsum("cmi,cli->cml", t1, e) - k * push1[..., None]
    best, which = np.inf, ""
    a_all = np.concatenate([-push0[..., None], a_slip], axis=2)  # (n, m, 1+L)
    b_all = np.concatenate([-push1[..., None], b_slip], axis=2)
    tol = 1e-9
    at_zero = not np.any(a_all > tol)
    if not at_zero:
        cup = int(np.argwhere(a_all > tol)[0][0])
        kind = "lift-off" if np.any(a_all[cup, :, 0] > tol) else "slip"
        best, which = 0.0, f"{kind} at cup {cup + 1}"
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(b_all > 0, -a_all / b_all, np.inf)
        if np.isfinite(t).any():
            idx = np.unravel_index(int(np.argmin(t)), t.shape)
            best = float(max(t[idx], 0.0))
            which = f"{'lift-off' if idx[2] == 0 else 'slip'} at cup {idx[0] + 1}"
    return Compliance(
        u0=u[:, 0], u1=u[:, 1], push0=push0, push1=push1, tang0=t0, tang1=t1, threshold=best, first_limit=which, vacuum=p.f_max,
        holds_at_zero=at_zero,
    )


@dataclass(frozen=True)
class AreaVerdict:
    """Both area-model answers for one configuration and one screw."""

    lp: LPResult
    """(a) Does an admissible distribution exist, and up to which press."""
    lp_holds: bool
    """An admissible distribution exists at the required press."""
    compliance: Compliance
    """(b) The compliant support's distribution."""
    compliance_holds: bool
    """The compliant distribution is admissible at the required press."""
    cup_forces: NDArray[np.float64]
    """(n,) net normal force per cup at the required press, compliance (N)."""
    displacement_mm: float
    """|translation| of the part at the required press, compliance (mm)."""
    tilt_deg: float
    """|rotation| of the part at the required press, compliance (degrees)."""


def screw_wrenches(loads: Loads, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """External wrenches (6,) of screw k: fixed part (gravity + torque) and per newton of press.

    ``Loads`` stores b = -w_ext, so the signs flip here.
    """
    return -(loads.b_gravity + loads.b_torque[k]), -loads.b_press[k]


def evaluate_area(
    points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], loads: Loads, params: AreaParams, press: float
) -> list[AreaVerdict]:
    """LP and compliance verdicts of one configuration (n, 3) for every screw in loads."""
    ring = make_ring(points, normals, params.radius, params.ring_points)
    g, vac = contact_generators(ring, com, params)
    out = []
    for k in range(loads.b_press.shape[0]):
        w0, w1 = screw_wrenches(loads, k)
        lp = lp_capacity(g, w0 + vac, w1)
        comp = compliance(ring, com, params, w0, w1)
        cup = comp.cup_normal(press)
        u = comp.u0 + press * comp.u1
        out.append(
            AreaVerdict(
                lp=lp,
                lp_holds=bool(lp.feasible_at_zero and lp.capacity >= press - 1e-9),
                compliance=comp,
                compliance_holds=bool(comp.holds_at_zero and comp.threshold >= press),
                cup_forces=cup,
                displacement_mm=float(np.linalg.norm(u[:3])),
                tilt_deg=float(np.degrees(np.linalg.norm(u[3:]))),
            )
        )
    return out
