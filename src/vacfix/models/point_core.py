"""The compiled point model: each load case's overload press by least squares, for one configuration or a group.

One implementation (:func:`point_cases`) serves the search (exact, and as
an upper bound over a group of configurations), the report and the paper
profile; the statics it solves are described in :mod:`vacfix.models.point`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline
from vacfix.models.limits import INF, linear_exit
from vacfix.models.linalg import frobenius, inverse_spd, matvec, norm


@jit_inline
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
def _unbounded(order: NDArray[np.int64], out: NDArray[np.float64]) -> float:
    """Every load case's row as 'no overload' (a group the bound cannot cover): +inf."""
    for c in range(order.shape[0]):
        out[order[c], 0] = INF
        out[order[c], 1] = 0
        out[order[c], 2] = -1
    return INF


@jit_inline
def _gram(cols: NDArray[np.float64], sel: NDArray[np.int64], gram: NDArray[np.float64]) -> float:
    """gram = A^T A for A = [cols[sel[j]]]; returns its trace."""
    n = sel.shape[0]
    for j in range(n):
        for k in range(n):
            s = 0.0
            for i in range(6):
                s += cols[sel[j], i] * cols[sel[k], i]
            gram[j, k] = s
    trace = 0.0
    for j in range(n):
        trace += gram[j, j]
    return trace


@jit_inline
def _group_errors(cols: NDArray[np.float64], sel: NDArray[np.int64], eta: NDArray[np.float64]) -> tuple[float, float]:
    """(eps_g, eta_y): Frobenius bounds on the members' change of A^T A and of A (column deviations eta)."""
    n = sel.shape[0]
    eps_g = 0.0
    eta_y = 0.0
    for j in range(n):
        aj = norm(cols[sel[j]], 0, 6)
        ej = eta[sel[j]]
        eta_y += ej * ej
        for k in range(n):
            ak = norm(cols[sel[k]], 0, 6)
            ek = eta[sel[k]]
            x = aj * ek + ej * ak + ej * ek
            eps_g += x * x
    return math.sqrt(eps_g), math.sqrt(eta_y)


@jit
def _solve_case(cols: NDArray[np.float64], sel: NDArray[np.int64], ginv: NDArray[np.float64], pinv: NDArray[np.float64], good: bool,
                b: NDArray[np.float64], y: NDArray[np.float64], f: NDArray[np.float64]) -> None:
    """f = the least-squares forces for the right-hand side b: (A^T A)^-1 A^T b when good, else pinv b (y: scratch)."""
    if good:
        for j in range(sel.shape[0]):
            s = 0.0
            for i in range(6):
                s += cols[sel[j], i] * b[i]
            y[j] = s
        matvec(ginv, y, f)
    else:
        matvec(pinv, b, f)


@jit_inline
def _first_overload(f0: NDArray[np.float64], f1: NDArray[np.float64], e0: float, e1: float, f_max: float) -> tuple[float, int]:
    """(press, contact) at which the first contact's force F0 + f F1, less its error bound, drops below -f_max."""
    best = INF
    cup = -1
    for j in range(f0.shape[0]):
        t = linear_exit(-f_max - f0[j] - e0, -(f1[j] + e1))
        if t < best:
            best, cup = t, j
    return best, cup


@jit
def point_cases(cols: NDArray[np.float64], sel: NDArray[np.int64], eta: NDArray[np.float64], b0: NDArray[np.float64],
                b1: NDArray[np.float64], order: NDArray[np.int64], f_max: float, bar: float, out: NDArray[np.float64],
                record: bool, f_out: NDArray[np.float64]) -> float:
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
    trace = _gram(cols, sel, gram)
    det = inverse_spd(gram, ginv, work)
    good = det > 1e-9 * (trace / n) ** n
    pinv = np.zeros((n, 6))
    amp = 0.0
    eps_g = 0.0
    eta_y = 0.0
    if not good:
        if bounding:
            return _unbounded(order, out)
        _pseudo_inverse(gram, cols, sel, pinv)
    elif bounding:
        eps_g, eta_y = _group_errors(cols, sel, eta)
        kappa = frobenius(ginv)
        if kappa * eps_g >= 0.9:
            return _unbounded(order, out)
        amp = kappa / (1.0 - kappa * eps_g)
    y = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    worst = INF
    for oc in range(order.shape[0]):
        case = order[oc]
        _solve_case(cols, sel, ginv, pinv, good, b0[case], y, f0)
        _solve_case(cols, sel, ginv, pinv, good, b1[case], y, f1)
        e0 = 0.0
        e1 = 0.0
        if bounding:
            e0 = amp * (norm(b0[case], 0, 6) * eta_y + eps_g * norm(f0, 0, n))
            e1 = amp * (norm(b1[case], 0, 6) * eta_y + eps_g * norm(f1, 0, n))
        if record:  # element by element: a slice assignment from an array compiles numba's shape-error message (2.4 s)
            for j in range(n):
                f_out[case, 0, j] = f0[j]
                f_out[case, 1, j] = f1[j]
        best, cup = _first_overload(f0, f1, e0, e1, f_max)
        out[case, 0] = best
        out[case, 1] = 1 if cup >= 0 else 0
        out[case, 2] = cup
        if best < worst:
            worst = best
            if worst < bar:
                return worst
    return worst
