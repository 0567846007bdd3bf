"""Brute force on a separate code path: the oracle the tests hold the search against.

Nothing here is shared with the compiled judges or the search: each
configuration is solved on its own, in plain numpy, in unscaled units
(mm, N, N·mm, rad); each limit's exit press is found by bracketing and
bisection on the limit function itself, not by its closed-form root; the
hull margin comes from scipy's ConvexHull; configurations come from
itertools. It is slow and meant for small scenes only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq
from scipy.spatial import ConvexHull, QhullError

from vacfix.config import G


def _affine(slope: float, offset: float) -> Callable[[float], float]:
    return lambda f: slope * f + offset


def _cup_limits(w0: NDArray[np.float64], w1: NDArray[np.float64], radius: float, mu: float,
                f_max: float) -> list[Callable[[float], float]]:
    """One cup's pull-off, peel and slide/twist margins as functions of the press (positive: past it)."""

    def pull(f: float) -> float:
        w = w0 + f * w1
        return float(-(w[2] + f_max))

    def peel(f: float) -> float:
        w = w0 + f * w1
        return float(np.hypot(w[3], w[4]) - radius / 2 * (w[2] + f_max))

    def slide(f: float) -> float:
        w = w0 + f * w1
        return float(np.hypot(w[0], w[1]) + abs(w[5]) / radius - mu * (w[2] + f_max))

    return [pull, peel, slide]


def _skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _frame(n: NDArray[np.float64]) -> NDArray[np.float64]:
    """Columns t1, t2, n; the same convention as the judge (any frame gives the same limits)."""
    n = n / np.linalg.norm(n)
    ref = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    t2 = np.cross(n, ref)
    t2 /= np.linalg.norm(t2)
    t1 = np.cross(t2, n)
    return np.column_stack([t1, t2, n])


def first_exit(g: Callable[[float], float], f_hi: float = 1e7) -> float:
    """The first press where a limit function g (convex, g(0) <= 0 expected) becomes positive."""
    if g(0.0) > 1e-9:
        return 0.0
    lo, hi = 0.0, 1e-3
    while hi <= f_hi:
        if g(hi) > 0.0:
            return float(brentq(g, lo, hi, xtol=1e-12, rtol=1e-13, maxiter=500))
        lo, hi = hi, hi * 1.5
    return math.inf


@dataclass(frozen=True)
class Scene:
    """A small planning problem for the oracle."""

    points: NDArray[np.float64]
    """(C, 3) candidates (mm)."""
    normals: NDArray[np.float64]
    """(C, 3) unit normals into the part."""
    com: NDArray[np.float64]
    """(3,) COM (mm)."""
    mass_kg: float
    screws: NDArray[np.float64]
    """(S, 3) screw points."""
    axes: NDArray[np.float64]
    """(S, 3) unit press directions."""
    torques: NDArray[np.float64]
    """(S,) tool torques (N·mm)."""


def loads(scene: Scene) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Per screw: the external wrench about the COM at zero press and per newton."""
    out = []
    for s, a, tau in zip(scene.screws, scene.axes, scene.torques):
        w0 = np.concatenate([[0.0, 0.0, -scene.mass_kg * G], tau * a])
        w1 = np.concatenate([a, np.cross(s - scene.com, a)])
        out.append((w0, w1))
    return out


def compliance_thresholds(
    scene: Scene, sel: Sequence[int], radius: float, f_max: float, mu: float, k_n: float, k_t: float,
    move_tol: float, tilt_tol_deg: float,
) -> list[float]:
    """Per screw, the compliance judge's first-limit press, by bisection on each limit."""
    k_b, k_tau = k_n * radius**2 / 2, k_t * radius**2
    d = np.diag([k_t, k_t, k_n, k_b, k_b, k_tau])
    gs = []
    for i in sel:
        rt = _frame(scene.normals[i]).T
        r = scene.points[i] - scene.com
        g = np.zeros((6, 6))
        g[:3, :3] = rt
        g[:3, 3:] = -rt @ _skew(r)
        g[3:, 3:] = rt
        gs.append(g)
    k = sum(g.T @ d @ g for g in gs)
    lever = float(np.mean([scene.com[2] - scene.points[i][2] for i in sel]))
    out = []
    for w0, w1 in loads(scene):
        # gravity's geometric stiffness: the weight at the COM, lever above the contacts, on tilts about x and y
        k_eff = k - float(-w0[2]) * lever * np.diag([0.0, 0, 0, 1, 1, 0])
        if np.linalg.eigvalsh(0.5 * (k_eff + k_eff.T)).min() <= 0:
            out.append(0.0)  # it tips over under its own weight
            continue
        u0, u1 = np.linalg.solve(k_eff, w0), np.linalg.solve(k_eff, w1)
        fns: list[Callable[[float], float]] = [_affine(float(np.linalg.norm(u1[:3])), -move_tol),
                                               _affine(math.degrees(float(np.linalg.norm(u1[3:]))), -tilt_tol_deg)]
        for g in gs:
            fns += _cup_limits(-d @ g @ u0, -d @ g @ u1, radius, mu, f_max)
        out.append(min(first_exit(fn) for fn in fns))
    return out


def point_thresholds(scene: Scene, sel: Sequence[int], f_max: float) -> list[float]:
    """Per screw, the point model's overload press, from numpy.linalg.lstsq at two presses."""
    a = np.column_stack([np.concatenate([scene.normals[i], np.cross(scene.points[i] - scene.com, scene.normals[i])]) for i in sel])
    out = []
    for w0, w1 in loads(scene):
        f0 = np.linalg.lstsq(a, -w0, rcond=None)[0]
        f1 = np.linalg.lstsq(a, -(w0 + w1), rcond=None)[0] - f0
        t = math.inf
        for x0, x1 in zip(f0, f1):
            if x0 < -f_max:
                t = 0.0
            elif x1 < 0:
                t = min(t, (-f_max - x0) / x1)
        out.append(t)
    return out


def hull_margin(com_xy: NDArray[np.float64], xy: NDArray[np.float64], radius: float) -> float:
    """Signed distance (mm, positive inside) from the COM to the hull of the contact disks."""
    # The disks' hull is the points' hull grown by r.
    if xy.shape[0] >= 3:
        try:
            hull = ConvexHull(xy)
            eq = hull.equations
            s = eq[:, :2] @ com_xy + eq[:, 2]
            if np.all(s <= 0):
                return radius + float(-s.max())
            verts = xy[hull.vertices]
        except QhullError:
            verts = xy
    else:
        verts = xy
    best = math.inf
    m = verts.shape[0]
    for a in range(m):
        for b in range(m):
            p, q = verts[a], verts[b]
            pq = q - p
            t = 0.0 if not pq.any() else float(np.clip(np.dot(com_xy - p, pq) / np.dot(pq, pq), 0.0, 1.0))
            best = min(best, float(np.linalg.norm(com_xy - (p + t * pq))))
    return radius - best


def brute_force(
    scene: Scene,
    n: int,
    score: Callable[[Sequence[int]], float],
    radius: float,
    admissible: Callable[[Sequence[int]], bool],
) -> tuple[tuple[int, ...] | None, float, float]:
    """The best configuration by (worst threshold, margin, smallest indices) over itertools.combinations."""
    best: tuple[int, ...] | None = None
    key = (-math.inf, -math.inf)
    for combo in combinations(range(scene.points.shape[0]), n):
        if not admissible(combo):
            continue
        margin = hull_margin(scene.com[:2], scene.points[list(combo), :2], radius)
        if margin < 0:
            continue
        k = (round6(score(combo)), round6(margin))
        if k > key:
            best, key = combo, k
    return best, key[0], key[1]


def round6(x: float) -> float:
    """Thresholds and margins compare after rounding to 1e-6 (N, mm), as in the search."""
    return x if not math.isfinite(x) else math.floor(x * 1e6 + 0.5) / 1e6
