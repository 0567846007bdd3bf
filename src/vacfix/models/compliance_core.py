"""The compiled core of the compliance judge: each load case's first-limit press.

One implementation serves the exact judge (:func:`judge_cases` on one configuration,
:func:`vacfix.models.compliance.evaluate`), the search's upper bound
over a group of configurations and the robustness check; the model and its
limits are described in :mod:`vacfix.models.compliance`.

**Groups.** The judge is exact when every cup's ``geo`` row has zero sizes
and equal levers. Otherwise each cup j stands for any candidate within
``geo[sel[j]] = (dr, alpha, dq, lever_lo, lever_hi)`` of the representative
whose matrices are h[sel[j]] and whose stiffness is summed in kinv: dr the
largest distance of a member from it (mm), alpha = |Q - I| for the rotation
Q between their normals, dq the relative change of the cup's stiffness that
rotation makes, lever_lo..lever_hi the members' levers. The true elastic
stiffness then lies within (1 +- eta_c) of the representative's in the
Loewner order, eta_c = sum_j (dq_j + 2 a_j sqrt(1 + dq_j) + a_j^2) with
a_j = dr_j sqrt(k_max c_rot) (moving a cup by dr is a congruence of its
stiffness by a near-identity transport; c_rot bounds the fixture's
rotational compliance), or the same summed with Cauchy-Schwarz over the
cups, whichever is smaller; the softened one within (1 +- eta) of the
representative's softened at the levers' centre (see
:func:`vacfix.models.softening.case_eta`). Each twist u is then within
min(eta |u|, |D u|_*) / (1 - eta) of the representative's in the energy
norm, |D u|_* bounded from this twist's own rotation and the cups' own
forces (:func:`_twist_error`), and each cup's wrench within the bounds of
:func:`_cup_errors` (its bending and torsion through the part's rotation,
its peel and slide slack each through one dual norm). The limits are then
evaluated with every coefficient moved to its most favourable value: an
upper bound. Where those energy-norm bounds are loose (members that differ
mostly by where they sit), :func:`vacfix.models.offsets.first_order` bounds the same errors from
the change linear in the cups' offsets, solved exactly, plus a second-order
remainder; each error is the smaller of the two. ``tests/test_search_bounds.py``
checks the bound against the exact judge of every member configuration.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline
from vacfix.models.limits import INF, cone_exit, linear_exit
from vacfix.models.linalg import norm
from vacfix.models.offsets import first_order
from vacfix.models.softening import case_eta, cups_eta, lever_range, soft_solve, softening

LIMITS: tuple[str, ...] = ("", "pull-off", "peel", "slide", "twist", "moves", "tilts")
"""Names of the limit codes the core returns (0: none within reach)."""

PULL, PEEL, SLIDE, TWIST, MOVES, TILTS = 1, 2, 3, 4, 5, 6

SCRATCH = 512
"""Length of the judge's work space."""

TIGHTEN = 1.5
"""A group's load case gets the first-order bounds unless its energy-norm bound is already this many times
the smallest exit of the cases before it (they then rarely lower the group's bound, at twice the cost)."""


@jit
def _cup_exit(
    w0: NDArray[np.float64], w1: NDArray[np.float64], e0: NDArray[np.float64], e1: NDArray[np.float64], prm: NDArray[np.float64]
) -> tuple[float, int]:
    """Exit press of the three cup limits and which one, for one cup and one load case.

    Args:
        w0, w1: (6,) scaled local wrench at zero press and per newton.
        e0, e1: (6,) error bounds on the groups (T, N, M, tau) of w0 and w1, then on the peel's and the
            slide's slack (see _cup_errors).
        prm: the core's parameter vector (see ComplianceParams.vector).
    """
    v, mu, r, rho, ell = prm[0], prm[1], prm[2], prm[3], prm[4]
    n0 = w0[2] + e0[1] + v  # most favourable ring load N + f_max at zero press
    n1 = w1[2] + e1[1]
    best = linear_exit(-n0, -n1)
    code = 1
    s = rho / ell
    t = cone_exit(w0[3], w0[4], w1[3], w1[4], s * (w0[2] + v) + e0[4], s * w1[2] + e1[4])
    if t < best - 1e-9 * (1.0 + abs(t)):  # a peel that coincides with the pull-off is the pull-off
        best, code = t, 2
    q = ell / r
    for sign in (1.0, -1.0):
        c0 = mu * (w0[2] + v) + e0[5] - sign * q * w0[5]
        c1 = mu * w1[2] + e1[5] - sign * q * w1[5]
        t = cone_exit(w0[0], w0[1], w1[0], w1[1], c0, c1)
        if t < best:
            best = t
            if math.isfinite(t):
                tx, ty = w0[0] + t * w1[0], w0[1] + t * w1[1]
                code = 3 if math.sqrt(tx * tx + ty * ty) >= q * abs(w0[5] + t * w1[5]) else 4
            else:
                code = 3
    return best, code


@jit
def _cup_errors(wv: NDArray[np.float64], d: float, th: float, geo_row: NDArray[np.float64], grow: float, c_rot: float,
                prm: NDArray[np.float64], e: NDArray[np.float64]) -> None:
    """Error bounds e = (T, N, M, tau, peel slack, slide slack) on a group member's cup wrench around the
    representative's wv.

    d is the energy-norm error of the twist, th the representative's rotation (rad), c_rot the
    representative's rotational compliance (rad^2 per unit energy).
    """
    ell, k_t, k_n, k_b, k_tau = prm[4], prm[7], prm[8], prm[9], prm[10]
    dr, alpha = geo_row[0], geo_row[1]
    # the representative cup's local displacement, from its wrench: G u = -D^-1 w
    disp = math.sqrt((wv[0] / k_t) ** 2 + (wv[1] / k_t) ** 2 + (wv[2] / k_n) ** 2)
    bt = alpha * (disp + dr * th) + dr * th  # change of the cup's displacement (mm)
    br = alpha * th  # change of its rotation (rad)
    e[0] = math.sqrt(k_t) * grow * d + k_t * bt
    e[1] = math.sqrt(k_n) * grow * d + k_n * bt
    # A cup's bending and torsion follow the part's rotation, which every cup's springs resist: its
    # error is at most sqrt(c_rot) d, often far less than the cup's own share of the energy allows.
    turn = math.sqrt(c_rot) * d
    e[2] = (min(math.sqrt(k_b) * grow * d, k_b * turn) + k_b * br) / ell
    e[3] = (min(math.sqrt(k_tau) * grow * d, k_tau * turn) + k_tau * br) / ell
    # The peel's slack s |dN| + |dM| and the slide's mu |dN| + |dT| + q |dtau| are each one linear
    # functional of the same change of the cup's deformation: its twist part is bounded by the
    # functional's dual norm in the cup's energy, less than the sum of the parts' own bounds.
    mu, r = prm[1], prm[2]
    s, q = prm[3] / ell, ell / r
    peel = math.sqrt(s * s * k_n + k_b / (ell * ell)) * grow * d + s * k_n * bt + k_b * br / ell
    slide = math.sqrt(mu * mu * k_n + k_t + k_tau / (r * r)) * grow * d + (mu * k_n + k_t) * bt + k_tau * br / r
    e[4] = min(s * e[1] + e[2], peel)
    e[5] = min(mu * e[1] + e[0] + q * e[3], slide)


@jit
def _twist_error(sel: NDArray[np.int64], geo: NDArray[np.float64], u: NDArray[np.float64], cw: NDArray[np.float64], at: int,
                 prm: NDArray[np.float64], bnd: NDArray[np.float64]) -> float:
    """A bound on |u' - u| in the representative's softened energy norm, for the twist u it solves and any
    member's u' (see the module's **Groups**): the first-order error of this twist itself.

    u' - u = -K_s'^-1 D u with D = K_s' - K_s, so |u' - u| <= |D u|_* / (1 - eta), and D u is
    each cup's change applied to u alone: its transport by the member's offset delta (a twist x
    moves the cup by delta x theta_x more), the turn of its normal (within dq of its stiffness) and
    the spread of the levers (sigma_d on E). With x^T D_j u bounded by the cup's own energy |u|_j,
    force |F_j| and the twist's rotation |theta_u|, and sum_j |x|_j^2 = x^T K x, Cauchy-Schwarz
    gives the bound; a wide group with small forces gets a small error, unlike eta |u|. cw holds the
    cups' wrenches under u, cup j's at cw[12 j + at : 12 j + at + 6].
    """
    ell, k_t, k_n, k_b, k_tau = prm[4], prm[7], prm[8], prm[9], prm[10]
    eta, c_rot, sig_c, sig_d = bnd[0], bnd[1], bnd[3], bnd[5]
    c = c_rot * ell * ell  # the scaled rotational compliance
    k_max = max(k_t, k_n)
    th = norm(u, 3, 6) / ell
    sq = 0.0
    lin = 0.0
    for j in range(sel.shape[0]):
        m = sel[j]
        dr, dq = geo[m, 0], geo[m, 2]
        a = cw[12 * j + at : 12 * j + at + 6]
        force = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        energy = (a[0] * a[0] + a[1] * a[1]) / k_t + a[2] * a[2] / k_n + ((a[3] * a[3] + a[4] * a[4]) / k_b
                                                                        + a[5] * a[5] / k_tau) * ell * ell
        ups = math.sqrt(k_max) * dr * th  # |delta x theta_u| in the cup's norm
        aj = math.sqrt(k_max * c_rot) * dr  # the same for a unit twist x
        uj = math.sqrt(max(energy, 0.0)) + ups
        b = dq * uj + ups
        sq += b * b
        lin += aj * dq * uj + dr * math.sqrt(c_rot) * force + aj * ups
    g = math.sqrt(1.0 + max(sig_c, 0.0) * c)
    lin += sig_d * math.sqrt(c) * math.sqrt(u[3] * u[3] + u[4] * u[4])
    return (g * math.sqrt(sq) + lin) / (1.0 - eta)


@jit
def _cup_wrench(h: NDArray[np.float64], m: int, u: NDArray[np.float64], a: NDArray[np.float64]) -> None:
    """a = -h[m] u: the cup's scaled local wrench on the part."""
    for i in range(6):
        t = 0.0
        for k in range(6):
            t -= h[m, i, k] * u[k]
        a[i] = t


@jit
def _motion_exit(u1: NDArray[np.float64], dt1: float, dr1: float, prm: NDArray[np.float64]) -> tuple[float, int]:
    """(exit press, MOVES or TILTS) of the part-level limits, the twist per newton's translation and rotation
    lowered by dt1 (mm) and dr1 (rad); (inf, 0) if neither is reached."""
    tol_mm, tol_rad, ell = prm[5], prm[6], prm[4]
    best, code = INF, 0
    dl = norm(u1, 0, 3) - dt1
    if dl > 0.0:
        best, code = tol_mm / dl, MOVES
    rl = norm(u1, 3, 6) / ell - dr1
    if rl > 0.0 and tol_rad / rl < best:
        best, code = tol_rad / rl, TILTS
    return best, code


@jit
def _group_exits(u1: NDArray[np.float64], cw: NDArray[np.float64], err: NDArray[np.float64], dt1: float, dr1: float, n: int,
                 prm: NDArray[np.float64]) -> tuple[float, int, int]:
    """(exit press, limit code, cup) of a group from its representative's twist per newton u1, cup wrenches
    cw (see _twist_error) and error bounds: err[12 j : 12 j + 6] on cup j's at zero press, [12 j + 6 : 12 j + 12]
    per newton; dt1 and dr1 bound the change of u1's translation (mm) and rotation (rad)."""
    best, code = _motion_exit(u1, dt1, dr1, prm)
    cup = -1
    for j in range(n):
        t, c = _cup_exit(cw[12 * j : 12 * j + 6], cw[12 * j + 6 : 12 * j + 12], err[12 * j : 12 * j + 6], err[12 * j + 6 : 12 * j + 12],
                         prm)
        if t < best:
            best, code, cup = t, c, j
    return best, code, cup


@jit_inline
def _case_exit(kinv: NDArray[np.float64], h: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64],
               w0: NDArray[np.float64], w1: NDArray[np.float64], prm: NDArray[np.float64], bnd: NDArray[np.float64],
               scratch: NDArray[np.float64], bar: float, worst: float) -> tuple[float, int, int]:
    """(exit press, limit code, cup) of one load case, its twists in scratch[0:12]. bnd = (eta, c_rot, c_trans, sigma, energy
    growth, sigma's half-spread) from judge_cases.

    For a group, the energy-norm bounds come first; the first-order ones (:func:`vacfix.models.offsets.first_order`, about as costly again) only
    where they may change the answer: when the case is not already below ``bar`` and is below TIGHTEN times ``worst``, the
    smallest exit of the cases before it. Either bound is valid, so the result is an upper bound whichever is used."""
    ell = prm[4]
    eta, c_rot, c_trans, sig = bnd[0], bnd[1], bnd[2], bnd[3]
    bounding = bnd[4] > 1.0
    u0, u1, a0, a1 = scratch[0:6], scratch[6:12], scratch[12:18], scratch[18:24]
    e0, e1 = scratch[64:70], scratch[70:76]
    minv = scratch[100:103]
    amp = eta / (1.0 - eta)
    d0 = amp * math.sqrt(max(soft_solve(kinv, sig, minv, w0, u0), 0.0))  # energy-norm errors of the twists
    d1 = amp * math.sqrt(max(soft_solve(kinv, sig, minv, w1, u1), 0.0))
    n = sel.shape[0]
    if not bounding:
        best, code = _motion_exit(u1, 0.0, 0.0, prm)
        cup = -1
        for j in range(n):
            _cup_wrench(h, sel[j], u0, a0)
            _cup_wrench(h, sel[j], u1, a1)
            t, c = _cup_exit(a0, a1, e0, e1, prm)
            if t < best:
                best, code, cup = t, c, j
        return best, code, cup
    cw = scratch[128:176]  # a group's cup wrenches, cup j's at zero press at 12 j and per newton at 12 j + 6
    err = scratch[352:400]  # their error bounds, laid out alike
    for j in range(n):
        _cup_wrench(h, sel[j], u0, cw[12 * j : 12 * j + 6])
        _cup_wrench(h, sel[j], u1, cw[12 * j + 6 : 12 * j + 12])
    d0 = min(d0, _twist_error(sel, geo, u0, cw, 0, prm, bnd))
    d1 = min(d1, _twist_error(sel, geo, u1, cw, 6, prm, bnd))
    grow = math.sqrt(bnd[4])
    th0 = norm(u0, 3, 6) / ell
    th1 = norm(u1, 3, 6) / ell
    for j in range(n):
        _cup_errors(cw[12 * j : 12 * j + 6], d0, th0, geo[sel[j]], grow, c_rot, prm, err[12 * j : 12 * j + 6])
        _cup_errors(cw[12 * j + 6 : 12 * j + 12], d1, th1, geo[sel[j]], grow, c_rot, prm, err[12 * j + 6 : 12 * j + 12])
    dt1, dr1 = math.sqrt(c_trans) * d1, math.sqrt(c_rot) * d1
    best, code, cup = _group_exits(u1, cw, err, dt1, dr1, n, prm)
    if best < bar or (best >= TIGHTEN * worst and worst < INF):
        return best, code, cup
    # the first-order bounds, per cup, at scratch[300:324] (zero press) and [324:348] (per newton)
    weight = -w0[2]
    v, tmp = scratch[192:264], scratch[264:300]
    first_order(kinv, sig, minv, h, sel, geo, u0, cw, at=0, prm=prm, bnd=bnd, weight=weight, v=v, tmp=tmp, err=scratch[300:324])
    ft1, fr1 = first_order(kinv, sig, minv, h, sel, geo, u1, cw, at=6, prm=prm, bnd=bnd, weight=weight, v=v, tmp=tmp,
                           err=scratch[324:348])
    for j in range(n):
        for i in range(6):
            err[12 * j + i] = min(err[12 * j + i], scratch[300 + 6 * j + i])
            err[12 * j + 6 + i] = min(err[12 * j + 6 + i], scratch[324 + 6 * j + i])
    return _group_exits(u1, cw, err, min(dt1, ft1), min(dr1, fr1), n, prm)


@jit
def judge_cases(kinv: NDArray[np.float64], h: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64],
                w0: NDArray[np.float64], w1: NDArray[np.float64], order: NDArray[np.int64], prm: NDArray[np.float64],
                bar: float, out: NDArray[np.float64], record: bool, u_out: NDArray[np.float64], w_out: NDArray[np.float64],
                scratch: NDArray[np.float64]) -> float:
    """First-limit press of each load case; the worst of them.

    The stiffness is the cups' elastic K (its inverse is ``kinv``) softened by
    gravity's geometric stiffness: the weight W = -w0_z, acting at the COM a
    height h above the contacts, turns the part further as it tilts, a moment
    W h theta about the horizontal axes (h: the mean of the cups' levers, COM
    z minus contact z). The part's twist is (K - W h E)^-1 w, E = 1 on the
    rotations about x and y: still affine in the press. A part whose K - W h E
    is not positive definite tips over under its own weight (press 0, 'tilts').

    Exact when every cup's ``geo`` row has zero sizes and equal levers; otherwise an upper bound over
    the group of configurations it stands for (see the module's **Groups**).

    Args:
        kinv: (6, 6) inverse of the (scaled) elastic stiffness of the representative configuration.
        h: (M, 6, 6) wrench maps; cup j uses h[sel[j]].
        sel: (n,) rows of h and geo that are the cups.
        geo: (M, 5) the group sizes and levers (see the module's **Groups**).
        w0, w1: (L, 6) scaled load wrenches.
        order: load cases in the order to try (the most constraining first).
        prm: the core's parameter vector (ComplianceParams.vector()).
        bar: stop early once the worst is below this (-inf: never).
        out: (L, 3) receives per load case [exit press, limit code, cup index]
            (rows after an early stop are not written).
        record: also write the twists and cup wrenches (for the report).
        u_out: (L, 2, 6) receives the scaled twist at zero press and per newton.
        w_out: (L, n, 2, 6) receives each cup's scaled local wrench likewise.
        scratch: (SCRATCH,) work space (no allocation in the inner loop).

    Returns:
        The smallest exit press over the load cases evaluated.
    """
    ell = prm[4]
    eta_c = cups_eta(kinv, sel, geo, prm)
    lev_c, lev_d = lever_range(sel, geo)
    bounding = eta_c > 0.0 or lev_d > 0.0
    minv = scratch[100:103]
    bnd = scratch[110:116]
    for i in range(64, 76):
        scratch[i] = 0.0  # the cups' error bounds: zero when exact
    worst = INF
    for oi in range(order.shape[0]):
        case = order[oi]
        weight = -w0[case, 2]
        sig_c, sig_d = weight * lev_c / (ell * ell), abs(weight) * lev_d / (ell * ell)
        best, code, cup = INF, 0, -1
        if not softening(kinv, sig_c, minv):
            if not bounding:
                best, code = 0.0, TILTS  # it tips over under its own weight
        else:
            bnd[0], bnd[1], bnd[2], bnd[3], bnd[4], bnd[5] = 0.0, 0.0, 0.0, sig_c, 1.0, sig_d
            if bounding:
                bnd[0], bnd[1], bnd[2] = case_eta(kinv, eta_c, sig_c, sig_d, minv, prm)
                # a member's elastic energy: at most (1 + eta + sigma_max c) times the softened one
                bnd[4] = 1.0 + bnd[0] + max(sig_c + sig_d, 0.0) * bnd[1] * ell * ell
            if bnd[0] < 0.5:
                best, code, cup = _case_exit(kinv, h, sel, geo, w0[case], w1[case], prm, bnd=bnd, scratch=scratch, bar=bar, worst=worst)
                if record:
                    _record(h, sel, scratch, u_out[case], w_out[case])
        out[case, 0] = best
        out[case, 1] = code
        out[case, 2] = cup
        if best < worst:
            worst = best
            if worst < bar:
                return worst
    return worst


@jit_inline
def _record(h: NDArray[np.float64], sel: NDArray[np.int64], scratch: NDArray[np.float64], u_out: NDArray[np.float64],
            w_out: NDArray[np.float64]) -> None:
    """Copy one case's twists (scratch[0:12]) and every cup's wrench into the report's arrays."""
    for i in range(6):
        u_out[0, i] = scratch[i]
        u_out[1, i] = scratch[6 + i]
    for j in range(sel.shape[0]):
        _cup_wrench(h, sel[j], scratch[0:6], w_out[j, 0])
        _cup_wrench(h, sel[j], scratch[6:12], w_out[j, 1])
