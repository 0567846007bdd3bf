"""The compliance judge's group bounds and gravity's softening of the cups' stiffness.

Gravity's geometric stiffness softens the cups' elastic K: the weight W,
acting at the COM a height h above the contacts, turns the part further as
it tilts, K - W h E with E = 1 on the rotations about x and y
(:func:`softening`, :func:`soft_solve`, :func:`soft_inverse`). For a group
of configurations (a node tuple of the search), :func:`cups_eta`,
:func:`lever_range` and :func:`case_eta` bound how far the members' softened
stiffness strays from the representative's, and :func:`moment_caps` bounds
the bending moment any cup can carry while the part holds (the search's
tipping bound). See :func:`vacfix.models.compliance_core.judge_cases`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit
from vacfix.models.linalg import norm


@jit
def _soft_entry(kinv: NDArray[np.float64], sigma: float, minv: NDArray[np.float64], i: int, j: int) -> float:
    """Entry (i, j) of (K - sigma E)^-1 (see softening): kinv's own when sigma is 0 (minv unread)."""
    if sigma == 0.0:
        return float(kinv[i, j])
    a0 = sigma * (minv[0] * kinv[i, 3] + minv[1] * kinv[i, 4])
    a1 = sigma * (minv[1] * kinv[i, 3] + minv[2] * kinv[i, 4])
    return float(kinv[i, j] + a0 * kinv[3, j] + a1 * kinv[4, j])


@jit
def _block_eig_bound(kinv: NDArray[np.float64], sigma: float, minv: NDArray[np.float64], lo: int) -> float:
    """An upper bound on the largest eigenvalue of the 3x3 block [lo:lo+3, lo:lo+3] of (K - sigma E)^-1
    (symmetric PSD): the smaller of its trace and its largest absolute row sum."""
    tr = 0.0
    rows = 0.0
    for i in range(lo, lo + 3):
        tr += _soft_entry(kinv, sigma, minv, i, i)
        s = 0.0
        for j in range(lo, lo + 3):
            s += abs(_soft_entry(kinv, sigma, minv, i, j))
        rows = max(rows, s)
    return min(tr, rows)


@jit
def cups_eta(kinv: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64], prm: NDArray[np.float64]) -> float:
    """The relative (Loewner) deviation of the members' elastic stiffness from the representative's (see judge_cases)."""
    ell = prm[4]
    k_max = max(prm[7], prm[8])
    c_rot = _block_eig_bound(kinv, 0.0, kinv[0], 3) / (ell * ell)
    eta = 0.0
    dq_max, cross, quad = 0.0, 0.0, 0.0
    for j in range(sel.shape[0]):
        dr, dq = geo[sel[j], 0], geo[sel[j], 2]
        a = dr * math.sqrt(k_max * c_rot)
        eta += dq + 2.0 * a * math.sqrt(1.0 + dq) + a * a
        # the same with Cauchy-Schwarz over the cups (sum_j |x|_j^2 = |x|^2): each cup's share of the energy
        dq_max = max(dq_max, dq)
        cross += ((1.0 + dq) * a) ** 2
        quad += (1.0 + dq) * a * a
    return min(eta, dq_max + 2.0 * math.sqrt(cross) + quad)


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
        for j in range(6):
            out[i, j] = _soft_entry(kinv, sigma, minv, i, j)


@jit
def case_eta(kinv: NDArray[np.float64], eta_c: float, sig_c: float, sig_d: float, minv: NDArray[np.float64],
             prm: NDArray[np.float64]) -> tuple[float, float, float]:
    """(eta, c_rot, c_trans) of one load case of a group: the members' softened stiffness lies within
    (1 +- eta) of the representative's K - sig_c E.

    The elastic part deviates by eta_c of K = (K - sig_c E) + sig_c E, at most
    eta_c (1 + sig_c c) of the softened one; the members' sigma by sig_d, at
    most sig_d c of it, c the largest rotational compliance of (K - sig_c E)^-1.
    """
    c = _block_eig_bound(kinv, sig_c, minv, 3)  # scaled: sigma is scaled alike
    eta = eta_c * (1.0 + max(sig_c, 0.0) * c) + sig_d * c
    ell = prm[4]
    return eta, c / (ell * ell), _block_eig_bound(kinv, sig_c, minv, 0)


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
    u = scratch[103:109]
    n = max(sel.shape[0], 1)
    for case in range(w0.shape[0]):
        weight = -w0[case, 2]
        sig_c, sig_d = weight * lev_c / (ell * ell), abs(weight) * lev_d / (ell * ell)
        if not softening(kinv, sig_c, minv):
            return False
        eta, c_rot = 0.0, 0.0
        if eta_c > 0.0 or sig_d > 0.0:
            eta, c_rot, _ = case_eta(kinv, eta_c, sig_c, sig_d, minv, prm)
        if eta >= 0.5:
            return False
        amp = eta / (1.0 - eta)
        en = soft_solve(kinv, sig_c, minv, w0[case], u)
        theta0 = norm(u, 3, 6) / ell + math.sqrt(c_rot) * amp * math.sqrt(max(en, 0.0))
        sig_max = (abs(sig_c) + sig_d) * ell * ell  # N·mm/rad
        caps[case] = (k_b + sig_max / n) * (theta0 + tol_rad)
    return True
