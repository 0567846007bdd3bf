"""Bounds over a node tuple of the exact search: what any configuration in it can reach.

For a tuple of tree nodes (see :mod:`vacfix.search.kernels`),

* :func:`tuple_feasible` rules it out when no configuration in it can be
  admissible (cells, distances, magnetic bases, the stroke's z-spread);
* :func:`margin_bound` bounds the COM margin by support functions of the
  nodes' boxes in 16 directions;
* :func:`bound` bounds the worst press: the tipping certificate
  (:func:`tipping`, with the cups' bending moments capped by
  :func:`vacfix.models.compliance.moment_caps` where it can), the judge run
  on the nodes' representative matrices with every coefficient widened by
  the nodes' deviation bounds (the judge's own code), and for two-module
  fixtures the tilt and energy bounds of :mod:`vacfix.search.two_module`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline, jit_internal
from vacfix.models.compliance import judge_cases, moment_caps
from vacfix.models.linalg import inverse_spd
from vacfix.models.point_core import point_cases
from vacfix.search.heap import DECISIVE, State
from vacfix.search.problem import CELLS, COMPLIANCE, DISTANCE, Problem
from vacfix.search.two_module import energy_bound, tilt_bound


@jit_inline
def tuple_feasible(p: Problem, nodes: NDArray[np.int64]) -> bool:
    """False when no configuration in the tuple can be admissible (repeated nodes, spacing, bases, stroke)."""
    n = p.n
    zmax_lo, zmin_hi = -math.inf, math.inf
    for a in range(n):
        na = nodes[a]
        zmax_lo = max(zmax_lo, p.box[na, 2])
        zmin_hi = min(zmin_hi, p.box[na, 5])
        if a > 0 and nodes[a] == nodes[a - 1]:
            mult = 2
            while a - mult >= 0 and nodes[a - mult] == na:
                mult += 1
            if p.hi[na] - p.lo[na] < mult:
                return False  # a node repeated m times needs m distinct members
        for b in range(a + 1, n):
            nb = nodes[b]
            if p.spacing == CELLS:
                if p.cell[na] >= 0 and p.cell[na] == p.cell[nb]:
                    return False
            elif p.spacing == DISTANCE:
                # the farthest two points of the boxes must be far enough apart
                dx = max(p.box[na, 3] - p.box[nb, 0], p.box[nb, 3] - p.box[na, 0])
                dy = max(p.box[na, 4] - p.box[nb, 1], p.box[nb, 4] - p.box[na, 1])
                if dx * dx + dy * dy < p.footprint * p.footprint - 1e-9:
                    return False
            if p.base_side > 0.0:
                # every pair of members has overlapping bases when even the farthest ones do
                fx = max(p.box[na, 3] - p.box[nb, 0], p.box[nb, 3] - p.box[na, 0])
                fy = max(p.box[na, 4] - p.box[nb, 1], p.box[nb, 4] - p.box[na, 1])
                if fx < p.base_side - 1e-9 and fy < p.base_side - 1e-9:
                    return False
    return zmax_lo - zmin_hi <= p.stroke


@jit_inline
def margin_bound(p: Problem, nodes: NDArray[np.int64]) -> float:
    """An upper bound on the margin of every configuration in the tuple (support functions)."""
    best = math.inf
    cx, cy = p.com[0], p.com[1]
    for k in range(p.dirs.shape[0]):
        dx, dy = p.dirs[k, 0], p.dirs[k, 1]
        h = -math.inf
        for a in range(p.n):
            b = p.box[nodes[a]]
            hx = dx * (b[3] if dx > 0.0 else b[0])
            hy = dy * (b[4] if dy > 0.0 else b[1])
            h = max(h, hx + hy)
        best = min(best, h - (dx * cx + dy * cy))
    return p.radius + best


@jit_inline
def node_boxes(p: Problem, s: State, nodes: NDArray[np.int64]) -> None:
    """The nodes' boxes into s.xy[:n] and their smallest normal z into s.vec[32:32 + n] (for tipping)."""
    for a in range(p.n):
        for i in range(6):
            s.xy[a, i] = p.box[nodes[a], i]
        s.vec[32 + a] = p.node_nz_min[nodes[a]]


@jit
def _clearance(prm: NDArray[np.float64], w0_raw: NDArray[np.float64], com: NDArray[np.float64], boxes: NDArray[np.float64],
               nz: NDArray[np.float64], compliant: bool) -> tuple[bool, float, float, float, float]:
    """(ok, q, oz, xz, smax) of :func:`tipping`: how far every cup must be from the line (q, mm), the boxes'
    mid-height and half z-extent, and the sine of the largest tilt; not ok when the normals are too steep
    for the certificate."""
    n = boxes.shape[0]
    mu, r, rho = prm[1], prm[2], prm[3]
    zlo, zhi, cmin = math.inf, -math.inf, 1.0
    for a in range(n):
        zlo = min(zlo, boxes[a, 2])
        zhi = max(zhi, boxes[a, 5])
        cmin = min(cmin, nz[a])
    oz = 0.5 * (zlo + zhi)
    xz = 0.5 * (zhi - zlo)
    smax = math.sqrt(max(0.0, 1.0 - cmin * cmin))
    den = cmin - mu * smax
    if den <= 0.0:
        return False, 0.0, oz, xz, smax
    if not compliant:
        # gravity's geometric moment on the part's rotation theta, at most W h |theta|, and while it holds
        # |theta| <= kappa (N_j + f_max) at every cup (its bending and torsion within their limits):
        # a share W h kappa / n of it is one more bending arm per cup
        k_b, k_tau = prm[9], prm[10]
        kappa = math.sqrt((r / (2.0 * k_b)) ** 2 + (r * mu / k_tau) ** 2)
        weight = 0.0
        for case in range(w0_raw.shape[0]):
            weight = max(weight, -w0_raw[case, 2])
        rho = rho + weight * max(com[2] - zlo, 0.0) * kappa / n
    q = ((0.0 if compliant else rho) + xz * smax + mu * (xz + r * smax)) / den
    return True, q, oz, xz, smax


@jit
def _beyond(boxes: NDArray[np.float64], a: int, b: int, line: tuple[float, float, float, float], side: float) -> bool:
    """Whether every node's centre but a's and b's lies strictly on the given side of the line (ax, ay, ex, ey)."""
    ax, ay, ex, ey = line
    for c in range(boxes.shape[0]):
        if c != a and c != b:
            cx = 0.5 * (boxes[c, 0] + boxes[c, 3])
            cy = 0.5 * (boxes[c, 1] + boxes[c, 4])
            if side * (ex * (cy - ay) - ey * (cx - ax)) <= 0.0:
                return False
    return True


@jit
def _extent(boxes: NDArray[np.float64], line: tuple[float, float, float, float], side: float) -> tuple[float, float]:
    """(lowest, highest): the smallest signed distance g of a box from the line, and the sum of each box's largest."""
    ax, ay, ex, ey = line
    lowest = math.inf
    highest = 0.0
    for c in range(boxes.shape[0]):
        bx = boxes[c]
        # g is linear, so its extremes over the box are at the corners
        gx0 = side * (-ey) * (bx[0] - ax)
        gx1 = side * (-ey) * (bx[3] - ax)
        gy0 = side * ex * (bx[1] - ay)
        gy1 = side * ex * (bx[4] - ay)
        lowest = min(lowest, min(gx0, gx1) + min(gy0, gy1))
        highest += max(gx0, gx1) + max(gy0, gy1)
    return lowest, highest


@jit_internal
def tipping(p: Problem, boxes: NDArray[np.float64], nz: NDArray[np.float64], caps: NDArray[np.float64], compliant: bool,
            bar: float) -> float:
    """The press at which the part must tip off an edge of the support, for any force distribution.

    A virtual-work certificate (a feasible point of the LP's dual): take the
    test twist v = a rotation about a horizontal line l just outside two of
    the nodes, with every cup on its rising side at least q away. For any
    cup wrenches within the cup-level limits (N >= -f_max,
    |T| + |tau| / r <= mu (N + f_max), |M| <= (r / 2)(N + f_max)), each cup's
    virtual work is at least -f_max times its normal rise once q covers the
    cup's own bending and friction; equilibrium then needs
    W(f) . v <= f_max sum_j rise_j. With W(f) . v = W0 . v + f W1 . v, a press
    whose moment about l lifts the cups bounds f. It holds for the judge (its
    holding state is such a distribution) and for the LP bound alike.

    With ``compliant``, the cups' bending moments are instead capped by what
    compliant balloons can carry while the part holds (``caps`` per load
    case, see models.compliance.moment_caps): q then covers only friction,
    and the moments add their capped work. That is the judge's own physics,
    and much tighter: with near-vertical normals it is the compliance
    model's pull-off press up to the caps.
    """
    n = p.n
    v = p.prm[0]
    ok, q, oz, xz, smax = _clearance(p.prm, p.w0_raw, p.com, boxes, nz, compliant)
    if not ok:
        return math.inf
    best = math.inf
    for a in range(n):
        for b in range(a + 1, n):
            ax = 0.5 * (boxes[a, 0] + boxes[a, 3])
            ay = 0.5 * (boxes[a, 1] + boxes[a, 4])
            ex = 0.5 * (boxes[b, 0] + boxes[b, 3]) - ax
            ey = 0.5 * (boxes[b, 1] + boxes[b, 4]) - ay
            ln = math.hypot(ex, ey)
            if ln < 1e-9:
                continue
            ex /= ln
            ey /= ln
            line = (ax, ay, ex, ey)
            for side in (1.0, -1.0):
                # g(x) = side (e_x (x_y - a_y) - e_y (x_x - a_x)): signed distance from the line through a, b
                if n >= 3 and not _beyond(boxes, a, b, line, side):
                    continue
                lowest, highest = _extent(boxes, line, side)
                shift = q - lowest  # the line moves out until every cup is q away
                rise = highest + n * (shift + xz * smax)
                ux, uy = side * ex, side * ey  # rotation axis, oriented so the cups' side rises
                gc = side * (ex * (p.com[1] - ay) - ey * (p.com[0] - ax)) + shift
                hz = p.com[2] - oz
                for case in range(p.w1_raw.shape[0]):
                    w0 = p.w0_raw[case]
                    w1 = p.w1_raw[case]
                    work0 = w0[0] * hz * uy - w0[1] * hz * ux + w0[2] * gc + w0[3] * ux + w0[4] * uy
                    work1 = w1[0] * hz * uy - w1[1] * hz * ux + w1[2] * gc + w1[3] * ux + w1[4] * uy
                    num = v * rise - work0 + (n * caps[case] if compliant else 0.0)
                    if num < 0.0:
                        return 0.0
                    if work1 > 0.0:
                        best = min(best, num / work1)
                        if best < bar:
                            return best
    return best


LAZY_CASES = 5
"""Load cases the judge's group bound evaluates for a tuple with an inner node (every case for a tuple of
leaves, which is enumerated next). Keeping a tuple is always safe and the least over some cases is still an
upper bound on its worst screw; a tuple that survives must pass every case it is given, so on the example's
3-module proof the cases beyond the five most recently decisive ones cost about a quarter of the proof's CPU
and pruned 3 % of its tuples (measured: 417k tuples bounded against 403k, CPU 4.9-6.1 s against 6.3-7.6 s)."""


@jit_inline
def _all_leaves(p: Problem, sel: NDArray[np.int64]) -> bool:
    for a in range(sel.shape[0]):
        if p.left[sel[a]] >= 0:
            return False
    return True


@jit_inline
def _decisive(s: State, worst: float, tried: int) -> None:
    """Note in s.ist[DECISIVE] the load case whose bound was the judge's worst, of the first ``tried`` in s.order
    (its children try it first; the tuple's bound itself may have come from the tipping or energy bound)."""
    for c in range(tried):
        if s.out[s.order[c], 0] == worst:
            s.ist[DECISIVE] = s.order[c]
            return


@jit_inline
def bound_compliance(p: Problem, s: State, nodes: NDArray[np.int64], bar: float) -> float:
    """An upper bound on the compliance judge's worst press of every configuration in the tuple; the load
    case that set the judge's part of it in s.ist[DECISIVE] (-1 when the judge did not run)."""
    n = p.n
    sel = nodes[:n]
    s.ist[DECISIVE] = -1
    node_boxes(p, s, nodes)
    ub = tipping(p, s.xy[:n], s.vec[32 : 32 + n], s.caps, False, bar)
    if n == 2:
        ub = min(ub, tilt_bound(p, nodes))
    if ub < bar:
        return ub
    kinv, ksum, work = s.mats[0], s.mats[1], s.mats[2]
    for i in range(6):
        for j in range(i + 1):
            t = 0.0
            for c in range(n):
                t += p.node_mat[sel[c], i, j]
            ksum[i, j] = t
    if inverse_spd(ksum, kinv, work) > 0.0:
        if moment_caps(kinv, sel, p.node_geo, p.w0, p.prm, s.caps, s.vec):
            node_boxes(p, s, nodes)
            ub = min(ub, tipping(p, s.xy[:n], s.vec[32 : 32 + n], s.caps, True, bar))
            if ub < bar:
                return ub
        order = s.order
        if order.shape[0] > LAZY_CASES and not _all_leaves(p, sel):
            order = order[:LAZY_CASES]  # the cases decisive most recently (kernels.expand moves each to the front)
        worst = judge_cases(kinv, p.node_wmap, sel, p.node_geo, p.w0, p.w1, order, p.prm, bar=bar, out=s.out, record=False,
                            u_out=p.dummy3, w_out=p.dummy4, scratch=s.vec)
        _decisive(s, worst, order.shape[0])
        ub = min(ub, worst)
    if n == 2:
        ub = min(ub, energy_bound(p, nodes))
    return ub


@jit_inline
def bound_point(p: Problem, s: State, nodes: NDArray[np.int64], bar: float) -> float:
    """As :func:`bound_compliance`, for the paper's point model."""
    s.ist[DECISIVE] = -1
    worst = point_cases(p.node_cols, nodes[: p.n], p.node_eta, p.w0, p.w1, s.order, p.prm[0], bar, out=s.out, record=False,
                        f_out=p.dummy3)
    _decisive(s, worst, s.order.shape[0])
    return worst


@jit_inline
def bound(p: Problem, s: State, nodes: NDArray[np.int64], bar: float) -> float:
    """The bound of the problem's judge (:func:`bound_compliance` or :func:`bound_point`). The search's
    kernels call the one of their judge (search/kernels.py), so that a default-profile run does not
    compile the point model into them."""
    if p.judge == COMPLIANCE:
        return bound_compliance(p, s, nodes, bar)
    return bound_point(p, s, nodes, bar)
