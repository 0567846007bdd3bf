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
limit's widened form can only allow more press). One implementation serves
the search, the report and the robustness check.

Units inside the core are scaled for conditioning: rotations by a length
``ell`` (u~ = (delta, ell theta)), moments by 1 / ell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit
from vacfix.models.frames import cup_frames
from vacfix.models.limits import INF, cone_exit, linear_exit
from vacfix.models.linalg import inverse_spd, norm

LIMITS: tuple[str, ...] = ("", "pull-off", "peel", "slide", "twist", "moves", "tilts")
"""Names of the limit codes the core returns (0: none within reach)."""

PULL, PEEL, SLIDE, TWIST, MOVES, TILTS = 1, 2, 3, 4, 5, 6

GEO = 5
"""Columns of a group row: (dr, alpha, dq, lever_lo, lever_hi), see judge_cases."""
SCRATCH = 128
"""Length of the judge's work space."""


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


@jit
def _cup_exit(
    w0: NDArray[np.float64], w1: NDArray[np.float64], e0: NDArray[np.float64], e1: NDArray[np.float64], prm: NDArray[np.float64]
) -> tuple[float, int]:
    """Exit press of the three cup limits and which one, for one cup and one load case.

    Args:
        w0, w1: (6,) scaled local wrench at zero press and per newton.
        e0, e1: (4,) error bounds on the groups (T, N, M, tau) of w0 and w1.
        prm: the core's parameter vector (see ComplianceParams.vector).
    """
    v, mu, r, rho, ell = prm[0], prm[1], prm[2], prm[3], prm[4]
    n0 = w0[2] + e0[1] + v  # most favourable ring load N + f_max at zero press
    n1 = w1[2] + e1[1]
    best = linear_exit(-n0, -n1)
    code = 1
    s = rho / ell
    t = cone_exit(w0[3], w0[4], w1[3], w1[4], s * n0 + e0[2], s * n1 + e1[2])
    if t < best - 1e-9 * (1.0 + abs(t)):  # a peel that coincides with the pull-off is the pull-off
        best, code = t, 2
    q = ell / r
    for sign in (1.0, -1.0):
        c0 = mu * n0 + e0[0] + q * e0[3] - sign * q * w0[5]
        c1 = mu * n1 + e1[0] + q * e1[3] - sign * q * w1[5]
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
def _block_eig_bound(a: NDArray[np.float64], lo: int) -> float:
    """An upper bound on the largest eigenvalue of the symmetric PSD 3x3 block a[lo:lo+3, lo:lo+3]."""
    tr = a[lo, lo] + a[lo + 1, lo + 1] + a[lo + 2, lo + 2]
    rows = 0.0
    for i in range(lo, lo + 3):
        s = 0.0
        for j in range(lo, lo + 3):
            s += abs(a[i, j])
        rows = max(rows, s)
    return min(tr, rows)


@jit
def cups_eta(kinv: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64], prm: NDArray[np.float64]) -> float:
    """The relative (Loewner) deviation of the members' elastic stiffness from the representative's (see judge_cases)."""
    ell = prm[4]
    k_max = max(prm[7], prm[8])
    c_rot = _block_eig_bound(kinv, 3) / (ell * ell)
    eta = 0.0
    for j in range(sel.shape[0]):
        dr, dq = geo[sel[j], 0], geo[sel[j], 2]
        a = dr * math.sqrt(k_max * c_rot)
        eta += dq + 2.0 * a * math.sqrt(1.0 + dq) + a * a
    return eta


@jit
def lever_range(sel: NDArray[np.int64], geo: NDArray[np.float64]) -> tuple[float, float]:
    """(centre, half-width) of the mean lever (COM height above the contacts, mm) over a group's members."""
    lo = 0.0
    hi = 0.0
    for j in range(sel.shape[0]):
        lo += geo[sel[j], 3]
        hi += geo[sel[j], 4]
    n = max(sel.shape[0], 1)
    return 0.5 * (lo + hi) / n, 0.5 * (hi - lo) / n


@jit
def softening(kinv: NDArray[np.float64], sigma: float, minv: NDArray[np.float64]) -> bool:
    """Gravity's geometric stiffness, K_g = -sigma E (E = U U^T on the rotations about x and y).

    (K - sigma E)^-1 = kinv + sigma kinv U M^-1 U^T kinv with the 2x2 M = I - sigma
    U^T kinv U; writes M^-1 as (m00, m01, m11) into minv. False when K - sigma E is
    not positive definite: the part tips over under its own weight.
    """
    m00 = 1.0 - sigma * kinv[3, 3]
    m01 = -sigma * kinv[3, 4]
    m11 = 1.0 - sigma * kinv[4, 4]
    det = m00 * m11 - m01 * m01
    if m00 <= 0.0 or det <= 0.0:
        return False
    minv[0] = m11 / det
    minv[1] = -m01 / det
    minv[2] = m00 / det
    return True


@jit
def soft_solve(kinv: NDArray[np.float64], sigma: float, minv: NDArray[np.float64], w: NDArray[np.float64],
               u: NDArray[np.float64]) -> float:
    """u = (K - sigma E)^-1 w (see softening); returns the energy u . w."""
    for i in range(6):
        t = 0.0
        for k in range(6):
            t += kinv[i, k] * w[k]
        u[i] = t
    z0 = sigma * (minv[0] * u[3] + minv[1] * u[4])
    z1 = sigma * (minv[1] * u[3] + minv[2] * u[4])
    en = 0.0
    for i in range(6):
        u[i] += kinv[i, 3] * z0 + kinv[i, 4] * z1
        en += u[i] * w[i]
    return en


@jit
def soft_inverse(kinv: NDArray[np.float64], sigma: float, minv: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """out = (K - sigma E)^-1 (see softening)."""
    for i in range(6):
        a0 = sigma * (minv[0] * kinv[i, 3] + minv[1] * kinv[i, 4])
        a1 = sigma * (minv[1] * kinv[i, 3] + minv[2] * kinv[i, 4])
        for j in range(6):
            out[i, j] = kinv[i, j] + a0 * kinv[3, j] + a1 * kinv[4, j]


@jit
def case_eta(kinv: NDArray[np.float64], eta_c: float, sig_c: float, sig_d: float, minv: NDArray[np.float64],
             keff: NDArray[np.float64], prm: NDArray[np.float64]) -> tuple[float, float, float]:
    """(eta, c_rot, c_trans) of one load case of a group: the members' softened stiffness lies within
    (1 +- eta) of the representative's K - sig_c E (keff receives its inverse).

    The elastic part deviates by eta_c of K = (K - sig_c E) + sig_c E, at most
    eta_c (1 + sig_c c) of the softened one; the members' sigma by sig_d, at
    most sig_d c of it, c the largest rotational compliance of keff.
    """
    soft_inverse(kinv, sig_c, minv, keff)
    c = _block_eig_bound(keff, 3)  # scaled: sigma is scaled alike
    eta = eta_c * (1.0 + max(sig_c, 0.0) * c) + sig_d * c
    ell = prm[4]
    return eta, c / (ell * ell), _block_eig_bound(keff, 0)


@jit
def moment_caps(kinv: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64], w0: NDArray[np.float64],
                prm: NDArray[np.float64], caps: NDArray[np.float64], scratch: NDArray[np.float64]) -> bool:
    """The largest bending moment any cup can carry while the part holds, per load case.

    A cup's bending moment is k_b times the part's rotation in its tangent
    plane. While the part holds, its rotation is within the tilt tolerance of
    the pose settled under gravity, whose rotation is bounded from the
    group's representative (exactly, for one configuration). Gravity's
    geometric moment on that rotation, at most sigma_max (theta0 + tol), is
    shared out over the cups as extra bending capacity. Returns False when
    the group is too wide for a bound, or the part may tip under its weight
    (caps untouched).
    """
    ell, tol_rad, k_b = prm[4], prm[6], prm[9]
    eta_c = cups_eta(kinv, sel, geo, prm)
    lev_c, lev_d = lever_range(sel, geo)
    minv = scratch[100:103]
    keff = scratch[64:100].reshape((6, 6))
    u = scratch[103:109]
    n = max(sel.shape[0], 1)
    for case in range(w0.shape[0]):
        weight = -w0[case, 2]
        sig_c, sig_d = weight * lev_c / (ell * ell), abs(weight) * lev_d / (ell * ell)
        if not softening(kinv, sig_c, minv):
            return False
        eta, c_rot = 0.0, 0.0
        if eta_c > 0.0 or sig_d > 0.0:
            eta, c_rot, _ = case_eta(kinv, eta_c, sig_c, sig_d, minv, keff, prm)
        if eta >= 0.5:
            return False
        amp = eta / (1.0 - eta)
        en = soft_solve(kinv, sig_c, minv, w0[case], u)
        theta0 = norm(u, 3, 6) / ell + math.sqrt(c_rot) * amp * math.sqrt(max(en, 0.0))
        sig_max = (abs(sig_c) + sig_d) * ell * ell  # N·mm/rad
        caps[case] = (k_b + sig_max / n) * (theta0 + tol_rad)
    return True


@jit
def _cup_errors(wv: NDArray[np.float64], d: float, th: float, geo_row: NDArray[np.float64], grow: float,
                prm: NDArray[np.float64], e: NDArray[np.float64]) -> None:
    """Error bounds e = (T, N, M, tau) on a group member's cup wrench around the representative's wv.

    d is the energy-norm error of the twist, th the representative's rotation (rad).
    """
    ell, k_t, k_n, k_b, k_tau = prm[4], prm[7], prm[8], prm[9], prm[10]
    dr, alpha = geo_row[0], geo_row[1]
    # the representative cup's local displacement, from its wrench: G u = -D^-1 w
    disp = math.sqrt((wv[0] / k_t) ** 2 + (wv[1] / k_t) ** 2 + (wv[2] / k_n) ** 2)
    bt = alpha * (disp + dr * th) + dr * th  # change of the cup's displacement (mm)
    br = alpha * th  # change of its rotation (rad)
    e[0] = math.sqrt(k_t) * grow * d + k_t * bt
    e[1] = math.sqrt(k_n) * grow * d + k_n * bt
    e[2] = (math.sqrt(k_b) * grow * d + k_b * br) / ell
    e[3] = (math.sqrt(k_tau) * grow * d + k_tau * br) / ell


@jit
def _cup_wrench(h: NDArray[np.float64], m: int, u: NDArray[np.float64], a: NDArray[np.float64]) -> None:
    """a = -h[m] u: the cup's scaled local wrench on the part."""
    for i in range(6):
        t = 0.0
        for k in range(6):
            t -= h[m, i, k] * u[k]
        a[i] = t


@jit
def _case_exit(kinv: NDArray[np.float64], h: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64],
               w0: NDArray[np.float64], w1: NDArray[np.float64], prm: NDArray[np.float64], bnd: NDArray[np.float64],
               scratch: NDArray[np.float64]) -> tuple[float, int, int]:
    """(exit press, limit code, cup) of one load case, its twists in scratch[0:12] and the cups' wrenches
    in scratch[12:24] (the last cup's). bnd = (eta, c_rot, c_trans, sigma, energy growth) from judge_cases."""
    tol_mm, tol_rad, ell = prm[5], prm[6], prm[4]
    eta, c_rot, c_trans, sig = bnd[0], bnd[1], bnd[2], bnd[3]
    bounding = bnd[4] > 1.0
    u0, u1, a0, a1 = scratch[0:6], scratch[6:12], scratch[12:18], scratch[18:24]
    e0, e1 = scratch[24:28], scratch[28:32]
    minv = scratch[100:103]
    amp = eta / (1.0 - eta)
    grow = math.sqrt(bnd[4])
    d0 = amp * math.sqrt(max(soft_solve(kinv, sig, minv, w0, u0), 0.0))  # energy-norm errors of the twists
    d1 = amp * math.sqrt(max(soft_solve(kinv, sig, minv, w1, u1), 0.0))
    best, code, cup = INF, 0, -1
    dl = norm(u1, 0, 3) - math.sqrt(c_trans) * d1
    if dl > 0.0:
        best, code = tol_mm / dl, MOVES
    rl = norm(u1, 3, 6) / ell - math.sqrt(c_rot) * d1
    if rl > 0.0 and tol_rad / rl < best:
        best, code = tol_rad / rl, TILTS
    th0 = norm(u0, 3, 6) / ell
    th1 = norm(u1, 3, 6) / ell
    for j in range(sel.shape[0]):
        m = sel[j]
        _cup_wrench(h, m, u0, a0)
        _cup_wrench(h, m, u1, a1)
        if bounding:
            _cup_errors(a0, d0, th0, geo[m], grow, prm, e0)
            _cup_errors(a1, d1, th1, geo[m], grow, prm, e1)
        t, c = _cup_exit(a0, a1, e0, e1, prm)
        if t < best:
            best, code, cup = t, c, j
    return best, code, cup


@jit
def judge_cases(
    kinv: NDArray[np.float64],
    h: NDArray[np.float64],
    sel: NDArray[np.int64],
    geo: NDArray[np.float64],
    w0: NDArray[np.float64],
    w1: NDArray[np.float64],
    order: NDArray[np.int64],
    prm: NDArray[np.float64],
    bar: float,
    out: NDArray[np.float64],
    record: bool,
    u_out: NDArray[np.float64],
    w_out: NDArray[np.float64],
    scratch: NDArray[np.float64],
) -> float:
    """First-limit press of each load case; the worst of them.

    The stiffness is the cups' elastic K (its inverse is ``kinv``) softened by
    gravity's geometric stiffness: the weight W = -w0_z, acting at the COM a
    height h above the contacts, turns the part further as it tilts, a moment
    W h theta about the horizontal axes (h: the mean of the cups' levers, COM
    z minus contact z). The part's twist is (K - W h E)^-1 w, E = 1 on the
    rotations about x and y: still affine in the press. A part whose K - W h E
    is not positive definite tips over under its own weight (press 0, 'tilts').

    Exact when every cup's ``geo`` row has zero sizes and equal levers.
    Otherwise each cup j stands for any candidate within ``geo[sel[j]] = (dr,
    alpha, dq, lever_lo, lever_hi)`` of the representative whose matrices are
    h[sel[j]] and whose stiffness is summed in kinv: dr the largest distance of
    a member from it (mm), alpha = |Q - I| for the rotation Q between their
    normals, dq the relative change of the cup's stiffness that rotation makes,
    lever_lo..lever_hi the members' levers. The true elastic stiffness then lies
    within (1 +- eta_c) of the representative's in the Loewner order, eta_c =
    sum_j (dq_j + 2 a_j sqrt(1 + dq_j) + a_j^2) with a_j = dr_j sqrt(k_max
    c_rot) (moving a cup by dr is a congruence of its stiffness by a
    near-identity transport; c_rot bounds the fixture's rotational compliance),
    and the softened one within (1 +- eta) of the representative's softened at
    the levers' centre (see case_eta), so the twist is within eta / (1 - eta)
    of the representative's in the energy norm, and each cup's wrench within
    the bounds of _cup_errors. The limits are then evaluated with every
    coefficient moved to its most favourable value: an upper bound.

    Args:
        kinv: (6, 6) inverse of the (scaled) elastic stiffness of the representative configuration.
        h: (M, 6, 6) wrench maps; cup j uses h[sel[j]].
        sel: (n,) rows of h and geo that are the cups.
        geo: (M, 5) the group sizes and levers (see above).
        w0, w1: (L, 6) scaled load wrenches.
        order: load cases in the order to try (the most constraining first).
        prm: the core's parameter vector (ComplianceParams.vector()).
        bar: stop early once the worst is below this (-inf: never).
        out: (L, 3) receives per load case [exit press, limit code, cup index]
            (rows after an early stop are not written).
        record: also write the twists and cup wrenches (for the report).
        u_out: (L, 2, 6) receives the scaled twist at zero press and per newton.
        w_out: (L, n, 2, 6) receives each cup's scaled local wrench likewise.
        scratch: (128,) work space (no allocation in the inner loop).

    Returns:
        The smallest exit press over the load cases evaluated.
    """
    ell = prm[4]
    eta_c = cups_eta(kinv, sel, geo, prm)
    lev_c, lev_d = lever_range(sel, geo)
    bounding = eta_c > 0.0 or lev_d > 0.0
    keff = scratch[64:100].reshape((6, 6))
    minv = scratch[100:103]
    bnd = scratch[110:115]
    for i in range(24, 32):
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
            bnd[0], bnd[1], bnd[2], bnd[3], bnd[4] = 0.0, 0.0, 0.0, sig_c, 1.0
            if bounding:
                bnd[0], bnd[1], bnd[2] = case_eta(kinv, eta_c, sig_c, sig_d, minv, keff, prm)
                # a member's elastic energy: at most (1 + eta + sigma_max c) times the softened one
                bnd[4] = 1.0 + bnd[0] + max(sig_c + sig_d, 0.0) * bnd[1] * ell * ell
            if bnd[0] < 0.5:
                best, code, cup = _case_exit(kinv, h, sel, geo, w0[case], w1[case], prm, bnd, scratch)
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


@jit
def _record(h: NDArray[np.float64], sel: NDArray[np.int64], scratch: NDArray[np.float64], u_out: NDArray[np.float64],
            w_out: NDArray[np.float64]) -> None:
    """Copy one case's twists (scratch[0:12]) and every cup's wrench into the report's arrays."""
    for i in range(6):
        u_out[0, i] = scratch[i]
        u_out[1, i] = scratch[6 + i]
    for j in range(sel.shape[0]):
        _cup_wrench(h, sel[j], scratch[0:6], w_out[j, 0])
        _cup_wrench(h, sel[j], scratch[6:12], w_out[j, 1])


@jit
def assemble_inverse(
    k: NDArray[np.float64], sel: NDArray[np.int64], kinv: NDArray[np.float64], ksum: NDArray[np.float64], work: NDArray[np.float64]
) -> bool:
    """kinv = (sum_j k[sel[j]])^-1; False if the sum is not positive definite."""
    for i in range(6):
        for j in range(6):
            s = 0.0
            for c in range(sel.shape[0]):
                s += k[sel[c], i, j]
            ksum[i, j] = s
    return inverse_spd(ksum, kinv, work) > 0.0


@jit
def evaluate_configuration(
    k: NDArray[np.float64],
    h: NDArray[np.float64],
    geo: NDArray[np.float64],
    sel: NDArray[np.int64],
    w0: NDArray[np.float64],
    w1: NDArray[np.float64],
    order: NDArray[np.int64],
    prm: NDArray[np.float64],
    bar: float,
    out: NDArray[np.float64],
    record: bool,
    u_out: NDArray[np.float64],
    w_out: NDArray[np.float64],
) -> float:
    """The exact judge of one configuration (candidate rows ``sel``; ``geo`` from exact_geo): worst exit press."""
    kinv = np.empty((6, 6))
    ksum = np.empty((6, 6))
    work = np.zeros((6, 6))
    if not assemble_inverse(k, sel, kinv, ksum, work):
        for i in range(out.shape[0]):
            out[i, 0] = 0.0
            out[i, 1] = 0
            out[i, 2] = -1
        return 0.0
    return judge_cases(kinv, h, sel, geo, w0, w1, order, prm, bar, out, record, u_out, w_out, np.empty(SCRATCH))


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
    evaluate_configuration(k, h, exact_geo(points, com), sel, s0, s1, np.arange(cases, dtype=np.int64), p.vector(), -INF, out, True, u, w)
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
