"""The compliance judge's group bounds to first order in the cups' offsets.

A node tuple of the search stands for every configuration that takes one
member from each node; a member cup sits up to dr from its node's
representative, its normal turned by up to alpha (see
:mod:`vacfix.models.compliance_core`, **Groups**). The energy-norm bounds
there turn the whole change of the stiffness into one norm, which is loose
when the members differ mostly by where they sit: moving cups then moves
forces between them in a definite way. Here that change is taken apart.

Moving cup k by delta is the transport T^T K_k T of its stiffness (T u =
u + (theta x delta, 0)); to first order the stiffness changes by
B_k(u) delta applied to the twist u: E^T K_k + K_k E, and gravity's
softening through the lever (delta_z). So the twist changes by
v = -K_s^-1 sum_k B_k delta_k, computed exactly (:func:`sensitivity`), and
any output linear in it changes by at most sum_k dr_k |gradient_k| over the
offsets. What is left, r = u' - u + v, is second order in the offsets or
first order in the normals' turn, and is bounded in the energy norm:

    |r|_K <= (|D v|_* + |D_rest u|_*) / (1 - eta),   r = -K'^-1 (D v + D_rest u),

eta the Loewner bound of the group, D the members' stiffness less the
representative's (|D v|_* <= eta |v|_K, or :func:`_stiffness_change_on`'s
bound from v's own rotation, whichever is smaller) and D_rest = sum_j
T_j^T Q_j T_j + E_j^T K_j E_j (Q_j the turn of cup j's normal, within dq_j
of its stiffness). The representative's lever must be the centre of its members'
(the box centre of :func:`vacfix.search.groups.centres`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline
from vacfix.models.linalg import norm
from vacfix.models.softening import soft_solve


@jit
def _lambda(prm: NDArray[np.float64], i: int) -> float:
    """Entry i of the diagonal L with K_j = h_j^T L h_j (the cup's compliance in the core's units)."""
    ell, k_t, k_n, k_b, k_tau = prm[4], prm[7], prm[8], prm[9], prm[10]
    if i < 2:
        return 1.0 / k_t
    if i == 2:
        return 1.0 / k_n
    return ell * ell / (k_b if i < 5 else k_tau)


@jit
def _turn(u: NDArray[np.float64], ell: float, c: int) -> tuple[float, float, float]:
    """theta x e_c: the move of a cup shifted along axis c under the twist u's rotation theta."""
    th0, th1, th2 = u[3] / ell, u[4] / ell, u[5] / ell
    if c == 0:
        return 0.0, th2, -th1
    if c == 1:
        return -th2, 0.0, th0
    return th1, -th0, 0.0


@jit_inline
def sensitivity(kinv: NDArray[np.float64], sig: float, minv: NDArray[np.float64], h: NDArray[np.float64], sel: NDArray[np.int64],
                u: NDArray[np.float64], cw: NDArray[np.float64], at: int, prm: NDArray[np.float64], weight: float,
                v: NDArray[np.float64], tmp: NDArray[np.float64]) -> None:
    """v[18 k + 3 i + c] = (K_s^-1 B_k)[i, c]: the twist's change per mm of cup k's offset along axis c.

    cw holds the cups' wrenches under u, cup j's at cw[12 j + at : 12 j + at + 6]; tmp[18 + 3 k + c]
    receives B_k's column's energy (B^T K_s^-1 B's diagonal), for |v|_K.
    """
    ell = prm[4]
    n = sel.shape[0]
    col, z, out = tmp[0:6], tmp[6:12], tmp[12:18]
    for k in range(n):
        m = sel[k]
        a = cw[12 * k + at : 12 * k + at + 6]
        f0, f1, f2 = 0.0, 0.0, 0.0  # the cup's force f_k = (K_k u)[0:3] = -(h^T L a)[0:3]
        for i in range(6):
            la = _lambda(prm, i) * a[i]
            f0 -= h[m, i, 0] * la
            f1 -= h[m, i, 1] * la
            f2 -= h[m, i, 2] * la
        for c in range(3):
            t0, t1, t2 = _turn(u, ell, c)
            for i in range(6):  # K_k E u = h^T L h (theta x e_c, 0)
                z[i] = _lambda(prm, i) * (h[m, i, 0] * t0 + h[m, i, 1] * t1 + h[m, i, 2] * t2)
            for i in range(6):
                t = 0.0
                for q in range(6):
                    t += h[m, q, i] * z[q]
                col[i] = t
            if c == 0:  # E^T K_k u: the moment of f_k about the offset, e_c x f_k / ell
                col[4] -= f2 / ell
                col[5] += f1 / ell
            elif c == 1:
                col[3] += f2 / ell
                col[5] -= f0 / ell
            else:
                col[3] -= f1 / ell
                col[4] += f0 / ell
                # gravity's softening: sigma' - sigma = -weight delta_z / (n ell^2), times -E u
                col[3] += weight * u[3] / (n * ell * ell)
                col[4] += weight * u[4] / (n * ell * ell)
            soft_solve(kinv, sig, minv, col, out)
            en = 0.0
            for i in range(6):
                v[18 * k + 3 * i + c] = out[i]
                en += out[i] * col[i]
            tmp[18 + 3 * k + c] = en


@jit_inline
def _stiffness_change_on(sel: NDArray[np.int64], geo: NDArray[np.float64], prm: NDArray[np.float64], bnd: NDArray[np.float64], g: float,
                         vk: float, th_v: float) -> float:
    """A bound on |D v|_* for the first-order change v (|v|_K <= vk, its rotation <= th_v rad), D the members'
    stiffness less the representative's: per cup, with K' its turned stiffness (|y|_K' <= sqrt(1 + dq) |y|_j),
    D_j = Q + E^T K' + K' E + E^T K' E, and |E y|_K' <= sqrt(k_max) dr |theta_y| (a turned cup is as stiff), so
    x^T D_j v <= dq |x|_j |v|_j + sqrt(1 + dq) (|E x|_K' |v|_j + |x|_j |E v|_K') + |E x|_K' |E v|_K'; gravity's
    softening adds sigma_d |x_rot| |v_rot|. Summed over the cups by Cauchy-Schwarz (sum_j |x|_j^2 <= g^2 |x|_K^2).
    Where v turns the part less than a general twist of its energy could, this is well below eta |v|_K."""
    ell, k_max = prm[4], max(prm[7], prm[8])
    c_rot, sig_d = bnd[1], bnd[5]
    dq_max, a2, b2, ab = 0.0, 0.0, 0.0, 0.0
    for j in range(sel.shape[0]):
        dr, dq = geo[sel[j], 0], geo[sel[j], 2]
        a = dr * math.sqrt(k_max * c_rot)  # |E x|_K' per unit |x|_K
        b = dr * math.sqrt(k_max) * th_v  # |E v|_K'
        dq_max = max(dq_max, dq)
        a2 += (1.0 + dq) * a * a
        b2 += (1.0 + dq) * b * b
        ab += a * b
    return dq_max * g * g * vk + g * (math.sqrt(a2) * vk + math.sqrt(b2)) + ab + sig_d * ell * ell * math.sqrt(c_rot) * th_v


@jit_inline
def _remainder(sel: NDArray[np.int64], geo: NDArray[np.float64], u: NDArray[np.float64], cw: NDArray[np.float64], at: int,
               prm: NDArray[np.float64], bnd: NDArray[np.float64], vk: float, th_v: float) -> tuple[float, float]:
    """(rho, g): the bound on |r|_K (see the module), and g with sum_j |x|_j^2 <= g^2 |x|_K^2."""
    ell, k_t, k_n = prm[4], prm[7], prm[8]
    eta, c_rot, sig_c = bnd[0], bnd[1], bnd[3]
    k_max = max(k_t, k_n)
    th = norm(u, 3, 6) / ell
    g = math.sqrt(1.0 + max(sig_c, 0.0) * c_rot * ell * ell)
    dv = min(eta * vk, _stiffness_change_on(sel, geo, prm, bnd, g, vk, th_v))
    # |D_rest u|_* <= sum_j dq_j |T x|_j |T u|_j + |E x|_j |E u|_j, Cauchy-Schwarz over the cups
    sq, lin = 0.0, 0.0
    for j in range(sel.shape[0]):
        dr, dq = geo[sel[j], 0], geo[sel[j], 2]
        a = cw[12 * j + at : 12 * j + at + 6]
        energy = 0.0
        for i in range(6):
            energy += _lambda(prm, i) * a[i] * a[i]
        ups = math.sqrt(k_max) * dr * th  # |E u|_j
        aj = math.sqrt(k_max * c_rot) * dr  # |E x|_j per unit |x|_K
        uj = math.sqrt(max(energy, 0.0)) + ups
        sq += (dq * uj) ** 2
        lin += dq * uj * aj + aj * ups
    return (dv + g * math.sqrt(sq) + lin) / (1.0 - eta), g


@jit_inline
def _cup_gradients(h: NDArray[np.float64], sel: NDArray[np.int64], geo: NDArray[np.float64], u: NDArray[np.float64], v: NDArray[np.float64],
                   j: int, ell: float) -> tuple[float, float, float, float]:
    """The largest first-order change of cup j's (T, N, M, tau) over the offsets: sum_k dr_k |gradient_k|,
    the gradient of its wrench -h_j T_j u' being h_j v_k, less h_j (theta x e_c) for its own offset."""
    m = sel[j]
    lt, ln_, lm, ltau = 0.0, 0.0, 0.0, 0.0
    for k in range(sel.shape[0]):
        drk = geo[sel[k], 0]
        if drk == 0.0:
            continue
        gt, gn, gm, gtau = 0.0, 0.0, 0.0, 0.0
        for c in range(3):
            t0, t1, t2 = _turn(u, ell, c)
            for i in range(6):
                x = 0.0
                for q in range(6):
                    x += h[m, i, q] * v[18 * k + 3 * q + c]
                if j == k:
                    x -= h[m, i, 0] * t0 + h[m, i, 1] * t1 + h[m, i, 2] * t2
                if i < 2:
                    gt += x * x
                elif i == 2:
                    gn += x * x
                elif i < 5:
                    gm += x * x
                else:
                    gtau += x * x
        lt += drk * math.sqrt(gt)
        ln_ += drk * math.sqrt(gn)
        lm += drk * math.sqrt(gm)
        ltau += drk * math.sqrt(gtau)
    return lt, ln_, lm, ltau


@jit
def first_order(kinv: NDArray[np.float64], sig: float, minv: NDArray[np.float64], h: NDArray[np.float64], sel: NDArray[np.int64],
                geo: NDArray[np.float64], u: NDArray[np.float64], cw: NDArray[np.float64], at: int, prm: NDArray[np.float64],
                bnd: NDArray[np.float64], weight: float, v: NDArray[np.float64], tmp: NDArray[np.float64],
                err: NDArray[np.float64]) -> tuple[float, float]:
    """Error bounds on a group member's cup wrenches and twist around the representative's under u.

    Writes err[6 j : 6 j + 6] = (T, N, M, tau, peel slack, slide slack) for cup j, as
    compliance_core._cup_errors does, and returns the bounds (translation mm, rotation rad) on the
    change of the twist u. bnd is judge_cases' (eta, c_rot, c_trans, sigma, ...); v (72,) and tmp (36,)
    are work space.
    """
    ell, k_t, k_n, k_b, k_tau = prm[4], prm[7], prm[8], prm[9], prm[10]
    mu, s_peel, q_tw = prm[1], prm[3] / ell, ell / prm[2]
    c_rot, c_trans = bnd[1], bnd[2]
    n = sel.shape[0]
    sensitivity(kinv, sig, minv, h, sel, u, cw, at, prm=prm, weight=weight, v=v, tmp=tmp)
    vk, lin_t, lin_r = 0.0, 0.0, 0.0
    for k in range(n):
        dr = geo[sel[k], 0]
        vk += dr * math.sqrt(max(tmp[18 + 3 * k] + tmp[19 + 3 * k] + tmp[20 + 3 * k], 0.0))
        lin_t += dr * norm(v, 18 * k, 18 * k + 9)
        lin_r += dr * norm(v, 18 * k + 9, 18 * k + 18) / ell
    rho, g = _remainder(sel, geo, u, cw, at, prm, bnd, vk=vk, th_v=lin_r)
    big_th = lin_r + math.sqrt(c_rot) * rho  # the rotation of u' - u (rad)
    rest = g * rho  # |r|_j of any cup j
    move = g * (vk + rho) / math.sqrt(min(k_t, k_n))  # the translation of u' - u at a cup, before its own offset
    th = norm(u, 3, 6) / ell
    turn = math.sqrt(c_rot) * rho
    for j in range(n):
        dr, alpha = geo[sel[j], 0], geo[sel[j], 1]
        a = cw[12 * j + at : 12 * j + at + 6]
        lt, ln_, lm, ltau = _cup_gradients(h, sel, geo, u, v, j, ell)
        disp = math.sqrt((a[0] / k_t) ** 2 + (a[1] / k_t) ** 2 + (a[2] / k_n) ** 2)  # the cup's displacement under u
        shift = dr * big_th + alpha * (move + dr * big_th + disp)  # its offset's and its normal's turn's share
        e = err[6 * j : 6 * j + 6]
        e[0] = lt + math.sqrt(k_t) * rest + k_t * shift
        e[1] = ln_ + math.sqrt(k_n) * rest + k_n * shift
        e[2] = lm + (min(math.sqrt(k_b) * rest, k_b * turn) + k_b * alpha * (big_th + th)) / ell
        e[3] = ltau + (min(math.sqrt(k_tau) * rest, k_tau * turn) + k_tau * alpha * (big_th + th)) / ell
        e[4] = s_peel * e[1] + e[2]
        e[5] = mu * e[1] + e[0] + q_tw * e[3]
    return lin_t + math.sqrt(c_trans) * rho, big_th
