"""Bounds over a two-module node tuple: the tilt about the two cups' own line, which no other group bound
comes near on a flat underside (used by :func:`vacfix.search.bounds.bound_compliance`).

Both are kernels of their own rather than inlined into the group bound: :func:`compile_two_module` compiles
them while a first run's main process waits for the warm-up child (see :mod:`vacfix._warmup`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import compile_for, jit_internal
from vacfix.search.problem import Problem


@jit_internal
def energy_bound(p: Problem, nodes: NDArray[np.int64]) -> float:
    """Two modules: the press cannot exceed what keeps the tilt about their line within tolerance.

    For any test twist v, the press compliance at the screw c_s = W1^T K^-1 W1 is
    at least (W1 . v)^2 / v^T K v (Cauchy-Schwarz in K's inner product). With v
    the rotation about the line through the two nodes' centres, v^T K v is at most
    sum_j (k_trans rho_j^2 + k_rot) (rho_j: the node's half diagonal), and
    W1 . v is the press's moment about that line. The judge's move and tilt
    limits keep c_s f <= move_tol + |s - c| tilt_tol, which bounds f.
    """
    a, b = nodes[0], nodes[1]
    oa = np.empty(3)
    ob = np.empty(3)
    ra = 0.0
    rb = 0.0
    for i in range(3):
        oa[i] = 0.5 * (p.box[a, i] + p.box[a, i + 3])
        ob[i] = 0.5 * (p.box[b, i] + p.box[b, i + 3])
        ra += (p.box[a, i + 3] - p.box[a, i]) ** 2
        rb += (p.box[b, i + 3] - p.box[b, i]) ** 2
    e = ob - oa
    ln = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)
    if ln <= 1e-9:
        return math.inf
    e /= ln
    vkv = p.k_trans * 0.25 * (ra + rb) + 2.0 * p.k_rot
    tol_mm, tol_rad = p.prm[5], p.prm[6]
    c = p.com
    best = math.inf
    for case in range(p.w1_raw.shape[0]):
        f = p.w1_raw[case]
        # moment of the press about the line: e . (w1_moment + (c - oa) x a)
        mx = f[3] + (c[1] - oa[1]) * f[2] - (c[2] - oa[2]) * f[1]
        my = f[4] + (c[2] - oa[2]) * f[0] - (c[0] - oa[0]) * f[2]
        mz = f[5] + (c[0] - oa[0]) * f[1] - (c[1] - oa[1]) * f[0]
        m = e[0] * mx + e[1] * my + e[2] * mz
        if m * m > 0.0:
            t = (tol_mm + p.arm[case] * tol_rad) * vkv / (m * m)
            best = min(best, t)
    return best


@jit_internal
def tilt_bound(p: Problem, nodes: NDArray[np.int64]) -> float:
    """Two modules: the press cannot exceed what keeps the part's tilt per newton within the judge's tilt limit.

    Take the test twist v = a unit rotation about the line through the two cups' contact points (each
    member's own line, direction e). It moves neither contact point, so each cup resists it only by its
    own bending and torsion (the cup's stiffness is diagonal at its contact point), and gravity's
    softening W h E adds its own: v^T K_s u1 = e^T (R_a + R_b - W h E) omega1, where omega1 is the part's
    rotation per newton. Equilibrium makes v^T K_s u1 = m, the press's moment about the line. So
    |omega1| >= |m| / ||R_a + R_b - W h E|| and the judge's tilt limit tol_rad / |omega1| is at most
    tol_rad ||...|| / |m|. Over the tuple, |m| is bounded below by the moment about the line through the
    boxes' centres less its change (linear in each contact's offset, plus one bilinear term), divided by
    the longest line; the norm by the cups' extreme bending and torsion stiffness and the levers' range.
    The energy bound (:func:`energy_bound`) bounds the same tilt through the press's displacement; this one
    is its rotation alone, and the only group bound near the best of two modules on a flat underside.
    """
    a, b = nodes[0], nodes[1]
    ba, bb = p.box[a], p.box[b]
    a0x, a0y, a0z = 0.5 * (ba[0] + ba[3]), 0.5 * (ba[1] + ba[4]), 0.5 * (ba[2] + ba[5])
    b0x, b0y, b0z = 0.5 * (bb[0] + bb[3]), 0.5 * (bb[1] + bb[4]), 0.5 * (bb[2] + bb[5])
    hax, hay, haz = 0.5 * (ba[3] - ba[0]), 0.5 * (ba[4] - ba[1]), 0.5 * (ba[5] - ba[2])
    hbx, hby, hbz = 0.5 * (bb[3] - bb[0]), 0.5 * (bb[4] - bb[1]), 0.5 * (bb[5] - bb[2])
    rho_ab = math.sqrt(hax * hax + hay * hay + haz * haz) * math.sqrt(hbx * hbx + hby * hby + hbz * hbz)
    lx = max(abs(bb[3] - ba[0]), abs(ba[3] - bb[0]))
    ly = max(abs(bb[4] - ba[1]), abs(ba[4] - bb[1]))
    lz = max(abs(bb[5] - ba[2]), abs(ba[5] - bb[2]))
    longest = math.sqrt(lx * lx + ly * ly + lz * lz)
    dx, dy, dz = b0x - a0x, b0y - a0y, b0z - a0z
    c = p.com
    k_lo, k_hi = min(p.prm[9], p.prm[10]), max(p.prm[9], p.prm[10])
    tol_rad = p.prm[6]
    lever_lo = c[2] - 0.5 * (ba[5] + bb[5])
    lever_hi = c[2] - 0.5 * (ba[2] + bb[2])
    best = math.inf
    for case in range(p.w1_raw.shape[0]):
        f = p.w1_raw[case]
        fx, fy, fz, mx, my, mz = f[0], f[1], f[2], f[3], f[4], f[5]
        # moment about the centres' line times its length: d . M + F . (d x (c - a0))
        wx, wy, wz = c[0] - a0x, c[1] - a0y, c[2] - a0z
        moment = dx * mx + dy * my + dz * mz + fx * (dy * wz - dz * wy) + fy * (dz * wx - dx * wz) + fz * (dx * wy - dy * wx)
        # its gradients in a's and b's contact point: -M - (c - b0) x F and M + (c - a0) x F
        vx, vy, vz = c[0] - b0x, c[1] - b0y, c[2] - b0z
        ga = (abs(-mx - (vy * fz - vz * fy)) * hax + abs(-my - (vz * fx - vx * fz)) * hay
              + abs(-mz - (vx * fy - vy * fx)) * haz)
        gb = abs(mx + wy * fz - wz * fy) * hbx + abs(my + wz * fx - wx * fz) * hby + abs(mz + wx * fy - wy * fx) * hbz
        least = abs(moment) - ga - gb - math.sqrt(fx * fx + fy * fy + fz * fz) * rho_ab
        if least <= 0.0 or longest <= 0.0:
            continue
        weight = -p.w0_raw[case, 2]
        s_lo, s_hi = min(weight * lever_lo, weight * lever_hi), max(weight * lever_lo, weight * lever_hi)
        stiff = max(2.0 * k_hi + max(-s_lo, 0.0), s_hi - 2.0 * k_lo)
        best = min(best, tol_rad * stiff * longest / least)
    return best


def compile_two_module(p: Problem) -> None:
    """Compile (or load) :func:`tilt_bound` and :func:`energy_bound` for the group bound's call.

    They are kernels of their own rather than inlined into it: compiled apart (1.6 s) while the first
    run's main process waits for the warm-up child, the group bound then took 6.1 s to compile instead
    of 8.8 s (measured on the warm-up's tiny problem)."""
    nodes = np.zeros(4, dtype=np.int64)
    compile_for(tilt_bound, p, nodes)
    compile_for(energy_bound, p, nodes)
