"""The paper's point-contact statics: A F = b by least squares, batched.

Contact j at p_j with unit normal n_j (into the object) carries f_j n_j;
f_j > 0 pushes, f_j < 0 is suction. About the COM c::

    A = [ n_j ; (p_j - c) x n_j ]   (6 x n)
    b = -[ F_ext ; M_ext ]

with gravity (0, 0, -m g) at c, the press f·a at the screw s (moment
(s - c) x f·a) and the tool torque tau·a. The minimum-norm least-squares
solution in mm, N, N·mm is what reproduces the paper's Table I. Because b is
affine in the press force f, so is F: F(f) = alpha + f·beta. The press at
which contact j first needs more than f_max of suction is therefore exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit
from vacfix.config import G
from vacfix.inputs.screws import Screw
from vacfix.models.limits import INF, linear_exit
from vacfix.models.linalg import frobenius, inverse_spd, matvec, norm


@dataclass(frozen=True)
class Loads:
    """External loads about the COM, split into the part affine in the press force."""

    b_gravity: NDArray[np.float64]
    """(6,) right-hand side of gravity alone."""
    b_press: NDArray[np.float64]
    """(S, 6) right-hand side per newton of press force, per screw."""
    b_torque: NDArray[np.float64]
    """(S, 6) right-hand side of each screw's tool torque (constant during the press)."""


def build_loads(mass_kg: float, com: NDArray[np.float64], screws: tuple[Screw, ...] | list[Screw]) -> Loads:
    """The load vectors b for gravity and for each screw's press and torque."""
    b_g = np.array([0.0, 0.0, mass_kg * G, 0.0, 0.0, 0.0])  # -(0, 0, -mg; 0)
    s = len(screws)
    b_p = np.zeros((s, 6))
    b_t = np.zeros((s, 6))
    for k, screw in enumerate(screws):
        a = screw.axis
        b_p[k, :3] = -a
        b_p[k, 3:] = -np.cross(screw.position - com, a)
        b_t[k, 3:] = -screw.torque * a
    return Loads(b_g, b_p, b_t)


def build_equilibrium(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, 6, n) equilibrium matrices A for M configurations of n contacts.

    Args:
        points: (M, n, 3) contact positions (mm).
        normals: (M, n, 3) unit normals into the object.
        com: (3,) centre of mass (mm).
    """
    r = points - com  # (M, n, 3)
    moment = np.cross(r, normals)  # (M, n, 3)
    return np.concatenate([normals, moment], axis=2).transpose(0, 2, 1)  # (M, 6, n)


def invert_gram(g: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Batched inverses of small symmetric Gram matrices (M, n, n), n <= 4.

    Closed-form adjugates for n = 2 and 3 (numpy's batched inverse for 4).

    Returns:
        inv: (M, n, n) the inverses (garbage where not good);
        good: (M,) well-conditioned rows (determinant above 1e-9 of scale^n).
    """
    m, n, _ = g.shape
    scale = np.einsum("mii->m", g) / n
    inv = np.empty_like(g)
    if n == 2:
        det = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] ** 2
        inv[:, 0, 0], inv[:, 1, 1] = g[:, 1, 1], g[:, 0, 0]
        inv[:, 0, 1] = inv[:, 1, 0] = -g[:, 0, 1]
    elif n == 3:
        inv[:, 0, 0] = g[:, 1, 1] * g[:, 2, 2] - g[:, 1, 2] ** 2
        inv[:, 0, 1] = inv[:, 1, 0] = g[:, 0, 2] * g[:, 1, 2] - g[:, 0, 1] * g[:, 2, 2]
        inv[:, 0, 2] = inv[:, 2, 0] = g[:, 0, 1] * g[:, 1, 2] - g[:, 0, 2] * g[:, 1, 1]
        inv[:, 1, 1] = g[:, 0, 0] * g[:, 2, 2] - g[:, 0, 2] ** 2
        inv[:, 1, 2] = inv[:, 2, 1] = g[:, 0, 1] * g[:, 0, 2] - g[:, 0, 0] * g[:, 1, 2]
        inv[:, 2, 2] = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] ** 2
        det = g[:, 0, 0] * inv[:, 0, 0] + g[:, 0, 1] * inv[:, 1, 0] + g[:, 0, 2] * inv[:, 2, 0]
    else:
        det = np.linalg.det(g)
        inv[:] = 0.0
    good = det > 1e-9 * scale**n
    if n in (2, 3):
        inv[good] /= det[good, None, None]
    elif np.any(good):
        inv[good] = np.linalg.inv(g[good])
    return inv, good


def pseudo_inverse(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, n, 6) minimum-norm least-squares inverses of A (M, 6, n).

    Full-rank systems use the normal equations with an explicit inverse
    (fast, batched); rank-deficient or ill-conditioned ones fall back to
    numpy's SVD-based pinv, which is what ``numpy.linalg.lstsq`` returns.
    """
    m, _, n = a.shape
    at = a.transpose(0, 2, 1)  # (M, n, 6)
    inv, good = invert_gram(at @ a)
    out = np.empty((m, n, 6))
    out[good] = inv[good] @ at[good]
    bad = ~good
    if np.any(bad):
        out[bad] = np.linalg.pinv(a[bad], rcond=1e-12)
    return out


@dataclass(frozen=True)
class PointStatics:
    """Point-model forces of M configurations under S screws' loads."""

    alpha: NDArray[np.float64]
    """(M, S, n) forces at zero press force (gravity and tool torque), N."""
    beta: NDArray[np.float64]
    """(M, S, n) force per newton of press force, N/N."""
    threshold: NDArray[np.float64]
    """(M, S) press force at which some contact first needs more than f_max of
    suction (N); +inf if never; 0 if already at zero press."""
    residual_force: NDArray[np.float64]
    """(M, S) |force residual| of the least-squares solution at the required press (N)."""
    residual_moment: NDArray[np.float64]
    """(M, S) |moment residual| at the required press (N·mm)."""

    def forces_at(self, press: float | NDArray[np.float64]) -> NDArray[np.float64]:
        """Forces at a press force: (M, S, n), or (P, M, S, n) for an array of P."""
        p = np.asarray(press, dtype=np.float64)
        if p.ndim == 0:
            return self.alpha + float(p) * self.beta
        return self.alpha[None] + p[:, None, None, None] * self.beta[None]


def overload_threshold(alpha: NDArray[np.float64], beta: NDArray[np.float64], f_max: float) -> NDArray[np.float64]:
    """(…) press force at which min_j (alpha_j + beta_j f) first drops below -f_max.

    Args:
        alpha, beta: (..., n) affine force coefficients.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(beta < 0, (-f_max - alpha) / beta, np.inf)
    t = np.where(alpha < -f_max, 0.0, t)
    return np.maximum(t.min(axis=-1), 0.0)


def affine_forces(a: NDArray[np.float64], loads: Loads) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares force coefficients: F(f) = alpha + f·beta, each (M, S, n)."""
    pinv = pseudo_inverse(a)  # (M, n, 6)
    m, n, _ = pinv.shape
    b0 = loads.b_gravity[None, :] + loads.b_torque  # (S, 6)
    flat = pinv.reshape(m * n, 6)
    # One GEMM each: (M*n, 6) @ (6, S).
    alpha = (flat @ b0.T).reshape(m, n, -1).transpose(0, 2, 1)
    beta = (flat @ loads.b_press.T).reshape(m, n, -1).transpose(0, 2, 1)
    return alpha, beta


def solve_point_statics(
    a: NDArray[np.float64], loads: Loads, f_max: float, press: float
) -> PointStatics:
    """Least-squares forces, thresholds and residuals for A (M, 6, n)."""
    alpha, beta = affine_forces(a, loads)
    threshold = overload_threshold(alpha, beta, f_max)
    f = alpha + press * beta  # (M, S, n)
    b0 = loads.b_gravity[None, :] + loads.b_torque
    res = np.einsum("mkn,msn->msk", a, f) - (b0 + press * loads.b_press)[None]  # (M, S, 6)
    return PointStatics(
        alpha=alpha,
        beta=beta,
        threshold=threshold,
        residual_force=np.linalg.norm(res[..., :3], axis=-1),
        residual_moment=np.linalg.norm(res[..., 3:], axis=-1),
    )


def solve_lstsq_reference(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """numpy.linalg.lstsq, one system at a time (the test oracle)."""
    out: NDArray[np.float64] = np.asarray(np.linalg.lstsq(a, b, rcond=None)[0], dtype=np.float64)
    return out


# --- the compiled point model: one implementation for the search, the report and the paper profile ---


def candidate_columns(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(C, 6) each candidate's equilibrium column a = [n; (p - c) x n] (mm, unscaled: the paper's units)."""
    return np.concatenate([normals, np.cross(points - com, normals)], axis=1)


@jit
def _pseudo_inverse(gram: NDArray[np.float64], cols: NDArray[np.float64], sel: NDArray[np.int64], out: NDArray[np.float64]) -> None:
    """out (n, 6) = the minimum-norm least-squares inverse of A = [cols[sel[j]]] for a rank-deficient A.

    From the eigen-decomposition of the Gram matrix A^T A (cyclic Jacobi, n <= 4):
    A+ = V diag(1 / lambda) V^T A^T over the eigenvalues above 1e-12 of the largest
    (singular values above 1e-6 of the largest; numerically zero ones dropped).
    """
    n = gram.shape[0]
    a = gram.copy()
    v = np.eye(n)
    for _ in range(60):
        off = 0.0
        for i in range(n):
            for j in range(i + 1, n):
                off += a[i, j] * a[i, j]
        if off < 1e-300:
            break
        for p_ in range(n):
            for q in range(p_ + 1, n):
                if abs(a[p_, q]) < 1e-300:
                    continue
                theta = (a[q, q] - a[p_, p_]) / (2.0 * a[p_, q])
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s_ = t * c
                for k in range(n):
                    akp, akq = a[k, p_], a[k, q]
                    a[k, p_] = c * akp - s_ * akq
                    a[k, q] = s_ * akp + c * akq
                for k in range(n):
                    apk, aqk = a[p_, k], a[q, k]
                    a[p_, k] = c * apk - s_ * aqk
                    a[q, k] = s_ * apk + c * aqk
                for k in range(n):
                    vkp, vkq = v[k, p_], v[k, q]
                    v[k, p_] = c * vkp - s_ * vkq
                    v[k, q] = s_ * vkp + c * vkq
    top = 0.0
    for i in range(n):
        top = max(top, a[i, i])
    for r in range(n):
        for c6 in range(6):
            acc = 0.0
            for e in range(n):
                lam = a[e, e]
                if lam > 1e-12 * top:
                    # (V diag(1/lam) V^T)[r, j] summed with A^T[j, c6]
                    w = 0.0
                    for j in range(n):
                        w += v[j, e] * cols[sel[j], c6]
                    acc += v[r, e] * w / lam
            out[r, c6] = acc


@jit
def point_cases(
    cols: NDArray[np.float64],
    sel: NDArray[np.int64],
    eta: NDArray[np.float64],
    b0: NDArray[np.float64],
    b1: NDArray[np.float64],
    order: NDArray[np.int64],
    f_max: float,
    bar: float,
    out: NDArray[np.float64],
    record: bool,
    f_out: NDArray[np.float64],
) -> float:
    """The point model's overload press per load case (least squares, SPEC's units); the worst.

    Contact j carries f_j n_j; A F = b, A = [a_sel[0] ... a_sel[n-1]], b = -W,
    solved by least squares through the normal equations when A^T A is well
    conditioned (determinant above 1e-9 (trace / n)^n), else by the SVD
    pseudo-inverse (numpy.linalg.lstsq's minimum-norm answer). F is affine
    in the press, F = F0 + f F1; contact j overloads when F_j < -f_max.

    Args:
        cols: (M, 6) equilibrium columns; contact j uses cols[sel[j]].
        sel: (n,) rows of the contacts.
        eta: (M,) bounds on |a_i - cols[m]| over a group (zeros: exact). When
            bounding, an ill-conditioned representative gives +inf.
        b0, b1: (L, 6) right-hand sides -W0, -W1.
        order: load cases in the order to try.
        f_max: suction limit per contact (N).
        bar: stop once the worst is below this.
        out: (L, 3) receives [overload press, code 1, contact] per load case.
        record: also write the forces.
        f_out: (L, 2, n) receives F0 and F1.

    Returns:
        The smallest overload press over the load cases evaluated.
    """
    n = sel.shape[0]
    gram = np.empty((n, n))
    ginv = np.empty((n, n))
    work = np.zeros((n, n))
    bounding = False
    for j in range(n):
        if eta[sel[j]] > 0.0:
            bounding = True
    for j in range(n):
        for k in range(n):
            s = 0.0
            for i in range(6):
                s += cols[sel[j], i] * cols[sel[k], i]
            gram[j, k] = s
    trace = 0.0
    for j in range(n):
        trace += gram[j, j]
    det = inverse_spd(gram, ginv, work)
    good = det > 1e-9 * (trace / n) ** n
    pinv = np.zeros((n, 6))
    amp = 0.0
    eps_g = 0.0
    eta_y = 0.0
    if not good:
        if bounding:
            for c in range(order.shape[0]):
                out[order[c], 0] = INF
                out[order[c], 1] = 0
                out[order[c], 2] = -1
            return INF
        _pseudo_inverse(gram, cols, sel, pinv)
    elif bounding:
        for j in range(n):
            aj = norm(cols[sel[j]], 0, 6)
            ej = eta[sel[j]]
            eta_y += ej * ej
            for k in range(n):
                ak = norm(cols[sel[k]], 0, 6)
                ek = eta[sel[k]]
                x = aj * ek + ej * ak + ej * ek
                eps_g += x * x
        eps_g = math.sqrt(eps_g)
        eta_y = math.sqrt(eta_y)
        kappa = frobenius(ginv)
        if kappa * eps_g >= 0.9:
            for c in range(order.shape[0]):
                out[order[c], 0] = INF
                out[order[c], 1] = 0
                out[order[c], 2] = -1
            return INF
        amp = kappa / (1.0 - kappa * eps_g)
    y0 = np.empty(n)
    y1 = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    worst = INF
    for oc in range(order.shape[0]):
        case = order[oc]
        if good:
            for j in range(n):
                s0 = 0.0
                s1 = 0.0
                for i in range(6):
                    s0 += cols[sel[j], i] * b0[case, i]
                    s1 += cols[sel[j], i] * b1[case, i]
                y0[j] = s0
                y1[j] = s1
            matvec(ginv, y0, f0)
            matvec(ginv, y1, f1)
        else:
            matvec(pinv, b0[case], f0)
            matvec(pinv, b1[case], f1)
        e0 = 0.0
        e1 = 0.0
        if bounding:
            e0 = amp * (norm(b0[case], 0, 6) * eta_y + eps_g * norm(f0, 0, n))
            e1 = amp * (norm(b1[case], 0, 6) * eta_y + eps_g * norm(f1, 0, n))
        best = INF
        cup = -1
        for j in range(n):
            if record:
                f_out[case, 0, j] = f0[j]
                f_out[case, 1, j] = f1[j]
            t = linear_exit(-f_max - f0[j] - e0, -(f1[j] + e1))
            if t < best:
                best, cup = t, j
        out[case, 0] = best
        out[case, 1] = 1 if cup >= 0 else 0
        out[case, 2] = cup
        if best < worst:
            worst = best
            if worst < bar:
                return worst
    return worst
