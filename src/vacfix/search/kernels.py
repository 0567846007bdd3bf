"""The compiled inner loops of the exact search: best-first branch and bound over node tuples.

A *node tuple* (N_1 <= ... <= N_n) of tree nodes stands for every
configuration that takes one candidate from each (distinct candidates in
increasing order where a node repeats). Splitting its largest node
partitions that set, so every configuration is reached exactly once. For
each tuple the search computes

* whether any configuration in it can be admissible (cells, distances,
  the stroke's z-spread, and the COM inside the support region, from the
  nodes' boxes), and
* an upper bound on its configurations' key: the judge run on the nodes'
  representative matrices with every coefficient widened by the nodes'
  deviation bounds (the judge's own code, see models/compliance.py and
  models/point.py), and for two-module fixtures also an energy bound on
  tilting about the line through the two nodes; the COM margin's bound comes
  from support functions of the nodes' boxes in 16 directions.

Tuples are expanded best bound first; a tuple whose bound cannot reach the
incumbent is dropped. When the heap is empty the incumbent is proven
optimal; when the search is stopped early the top of the heap bounds every
configuration not yet ruled out, which gives the gap.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit
from vacfix.models.compliance import SCRATCH, judge_cases, moment_caps
from vacfix.models.linalg import inverse_spd
from vacfix.models.point import point_cases
from vacfix.search.constraints import margin_of
from vacfix.search.key import better, early_exit_bar, may_beat, quantize

COMPLIANCE, POINT = 0, 1
"""Judges."""
CELLS, DISTANCE, NO_SPACING = 0, 1, 2
"""Spacing rules."""
DONE, STEPS, FULL = 0, 1, 2
"""What a call to :func:`expand` ended with: heap empty or bound below the incumbent (proof
complete), its step budget used, or the heap full."""

# ist fields
SIZE, BOUNDED, PRUNED, LEAVES, CONFIGS, EVALUATED, FOUND, UPDATES, POPPED = range(9)
N_IST = 9


class Problem(NamedTuple):
    """Everything static the kernels read (tree order throughout)."""

    n: int
    judge: int
    lo: NDArray[np.int64]
    hi: NDArray[np.int64]
    left: NDArray[np.int64]
    right: NDArray[np.int64]
    cell: NDArray[np.int64]
    box: NDArray[np.float64]
    diam: NDArray[np.float64]
    pts: NDArray[np.float64]
    """(C, 3) candidate points."""
    cand_cell: NDArray[np.int64]
    orig: NDArray[np.int64]
    """(C,) the candidate index each tree position stands for (the tie rule's indices)."""
    mat: NDArray[np.float64]
    """Judge data per candidate: compliance K (C, 6, 6); point: unused (C, 1, 1)."""
    wmap: NDArray[np.float64]
    """Compliance H (C, 6, 6); point columns (C, 6) reshaped (C, 6, 1)."""
    geo0: NDArray[np.float64]
    """(C, 3) zeros: a single candidate's group size (the exact judge)."""
    node_mat: NDArray[np.float64]
    """(M, ...) the judge's matrices of each node's representative member (compliance K)."""
    node_wmap: NDArray[np.float64]
    """(M, ...) its wrench map (compliance H; point: its column)."""
    node_geo: NDArray[np.float64]
    """(M, 3) how far the members stray from it: compliance (dr, alpha, dq), see
    models.compliance.judge_cases; point (column deviation, 0, 0)."""
    node_nz_min: NDArray[np.float64]
    """(M,) smallest z component of a member's normal (the cosine of its largest tilt)."""
    w0: NDArray[np.float64]
    """(L, 6) load wrenches in the judge's units (compliance: scaled; point: b = -W)."""
    w1: NDArray[np.float64]
    w0_raw: NDArray[np.float64]
    """(L, 6) the wrench at zero press, unscaled (tipping bound)."""
    w1_raw: NDArray[np.float64]
    """(L, 6) the press wrench per newton, unscaled (energy and tipping bounds)."""
    arm: NDArray[np.float64]
    """(L,) distance of the press point from the COM (mm)."""
    prm: NDArray[np.float64]
    """Compliance core parameters; [0] is f_max for the point judge."""
    k_trans: float
    """Largest translational cup stiffness (N/mm)."""
    k_rot: float
    """Largest rotational cup stiffness (N·mm/rad)."""
    com: NDArray[np.float64]
    radius: float
    hull_rule: int
    spacing: int
    footprint: float
    stroke: float
    """Largest z-spread of the contacts (mm); inf when not constrained."""
    base_side: float
    """Side of the square magnetic bases centred under the cups (mm); two bases may not
    overlap. 0: not checked."""
    dirs: NDArray[np.float64]
    """(D, 2) unit directions of the margin bound."""
    cand_nz: NDArray[np.float64]
    """(C,) z component of each candidate's normal."""
    cols: NDArray[np.float64]
    """(C, 6) the point judge's equilibrium columns (zeros for compliance)."""
    node_cols: NDArray[np.float64]
    """(M, 6) the columns of each node's representative."""
    node_eta: NDArray[np.float64]
    """(M,) the largest deviation of a member's column from it."""
    zero1: NDArray[np.float64]
    """(C,) zeros."""
    dummy3: NDArray[np.float64]
    dummy4: NDArray[np.float64]


class State(NamedTuple):
    """Everything the kernels update."""

    heap_nodes: NDArray[np.int64]
    """(cap, 4) node tuples."""
    heap_key: NDArray[np.float64]
    """(cap, 3) their bounds (press, margin) and the order among equal press bounds: the margin
    bound where the press bound is finite, minus the tuple's size where it is not (so that with
    nothing to go on the search dives to small groups, and a first incumbent, instead of widening)."""
    ist: NDArray[np.int64]
    """Counters, see the field constants."""
    inc_pos: NDArray[np.int64]
    """(4,) tree positions of the incumbent."""
    inc_ids: NDArray[np.int64]
    """(4,) its sorted original indices."""
    inc_key: NDArray[np.float64]
    """(2,) its quantized (worst press, margin)."""
    order: NDArray[np.int64]
    """(L,) load cases, most recently decisive first."""
    out: NDArray[np.float64]
    """(L, 3) scratch for the judge."""
    mats: NDArray[np.float64]
    """(3, 6, 6) scratch matrices."""
    vec: NDArray[np.float64]
    """(64,) scratch vector."""
    xy: NDArray[np.float64]
    """(4, 6) scratch: contact XY, or one configuration's boxes."""
    ids: NDArray[np.int64]
    """(4,) scratch indices."""
    caps: NDArray[np.float64]
    """(L,) scratch: bending-moment caps per load case."""


# --- the heap (max on (press, margin)) ---


@jit
def _above(k: NDArray[np.float64], a: int, b: int) -> bool:
    if k[a, 0] != k[b, 0]:
        return k[a, 0] > k[b, 0]
    return k[a, 2] > k[b, 2]


@jit
def _swap(s: State, a: int, b: int) -> None:
    for j in range(4):
        t = s.heap_nodes[a, j]
        s.heap_nodes[a, j] = s.heap_nodes[b, j]
        s.heap_nodes[b, j] = t
    for j in range(3):
        x = s.heap_key[a, j]
        s.heap_key[a, j] = s.heap_key[b, j]
        s.heap_key[b, j] = x


@jit
def push(s: State, nodes: NDArray[np.int64], ub: float, ubm: float, size: float) -> None:
    """Add a tuple (the caller checked the capacity)."""
    i = s.ist[SIZE]
    s.ist[SIZE] = i + 1
    for j in range(4):
        s.heap_nodes[i, j] = nodes[j]
    s.heap_key[i, 0] = ub
    s.heap_key[i, 1] = ubm
    s.heap_key[i, 2] = ubm if math.isfinite(ub) else -size
    while i > 0:
        parent = (i - 1) // 2
        if not _above(s.heap_key, i, parent):
            break
        _swap(s, i, parent)
        i = parent


@jit
def _pop(s: State, nodes: NDArray[np.int64]) -> None:
    for j in range(4):
        nodes[j] = s.heap_nodes[0, j]
    last = s.ist[SIZE] - 1
    s.ist[SIZE] = last
    if last == 0:
        return
    _swap(s, 0, last)
    i = 0
    while True:
        a, b = 2 * i + 1, 2 * i + 2
        top = i
        if a < last and _above(s.heap_key, a, top):
            top = a
        if b < last and _above(s.heap_key, b, top):
            top = b
        if top == i:
            break
        _swap(s, i, top)
        i = top


# --- one configuration, exactly ---


@jit
def _judge_exact(p: Problem, s: State, pos: NDArray[np.int64], bar: float) -> float:
    """The judge's worst press of the configuration at tree positions pos (early stop below bar)."""
    if p.judge == COMPLIANCE:
        kinv, ksum, work = s.mats[0], s.mats[1], s.mats[2]
        for i in range(6):
            for j in range(i + 1):
                t = 0.0
                for c in range(p.n):
                    t += p.mat[pos[c], i, j]
                ksum[i, j] = t
        if inverse_spd(ksum, kinv, work) <= 0.0:
            return 0.0
        if bar > -math.inf and moment_caps(kinv, pos, p.geo0, p.w0, p.prm, s.caps, s.vec):
            n = p.n
            boxes = s.xy[:n]
            for a in range(n):
                for i in range(3):
                    boxes[a, i] = p.pts[pos[a], i]
                    boxes[a, i + 3] = p.pts[pos[a], i]
                s.vec[32 + a] = p.cand_nz[pos[a]]
            t = _tipping(p, boxes, s.vec[32 : 32 + n], s.caps, True, bar)
            if t < bar:
                return t
        return judge_cases(kinv, p.wmap, pos, p.geo0, p.w0, p.w1, s.order, p.prm, bar, s.out, False, p.dummy3, p.dummy4, s.vec)
    return point_cases(p.cols, pos, p.zero1, p.w0, p.w1, s.order, p.prm[0], bar, s.out, False, p.dummy3)


@jit
def _admissible(p: Problem, pos: NDArray[np.int64]) -> bool:
    n = p.n
    zlo, zhi = math.inf, -math.inf
    for a in range(n):
        z = p.pts[pos[a], 2]
        zlo = min(zlo, z)
        zhi = max(zhi, z)
        for b in range(a + 1, n):
            if p.spacing == CELLS:
                if p.cand_cell[pos[a]] == p.cand_cell[pos[b]]:
                    return False
            elif p.spacing == DISTANCE:
                dx = p.pts[pos[a], 0] - p.pts[pos[b], 0]
                dy = p.pts[pos[a], 1] - p.pts[pos[b], 1]
                if dx * dx + dy * dy < p.footprint * p.footprint - 1e-9:
                    return False
            if p.base_side > 0.0:
                if (abs(p.pts[pos[a], 0] - p.pts[pos[b], 0]) < p.base_side - 1e-9
                        and abs(p.pts[pos[a], 1] - p.pts[pos[b], 1]) < p.base_side - 1e-9):
                    return False  # the two magnetic bases overlap
    return zhi - zlo <= p.stroke


@jit
def _move_to_front(order: NDArray[np.int64], case: int) -> None:
    k = 0
    while order[k] != case:
        k += 1
    while k > 0:
        order[k] = order[k - 1]
        k -= 1
    order[0] = case


@jit
def consider(p: Problem, s: State, pos: NDArray[np.int64]) -> bool:
    """Score one configuration (tree positions) and keep it if it beats the incumbent."""
    n = p.n
    s.ist[CONFIGS] += 1
    if not _admissible(p, pos):
        return False
    xy = s.xy[:n, :2]
    ids = s.ids[:n]
    for a in range(n):
        xy[a, 0] = p.pts[pos[a], 0]
        xy[a, 1] = p.pts[pos[a], 1]
        ids[a] = p.orig[pos[a]]
    margin = margin_of(p.com[:2], xy, p.radius, p.hull_rule)
    if margin < 0.0:
        return False
    found = s.ist[FOUND] > 0
    qm = quantize(margin)
    if found and quantize(margin) < s.inc_key[1] and s.inc_key[0] == math.inf:
        return False  # an infinite worst press cannot be beaten on the press, only on the margin
    bar = early_exit_bar(s.inc_key[0]) if found else -math.inf
    s.ist[EVALUATED] += 1
    worst = _judge_exact(p, s, pos, bar)
    if worst < bar:
        # Remember which load case ruled it out: it is tried first next time.
        for c in range(s.order.shape[0]):
            if s.out[s.order[c], 0] == worst:
                _move_to_front(s.order, s.order[c])
                break
        return False
    ids.sort()
    qt = quantize(worst)
    if found and not better(qt, qm, ids, s.inc_key[0], s.inc_key[1], s.inc_ids[:n]):
        return False
    for a in range(n):
        s.inc_pos[a] = pos[a]
        s.inc_ids[a] = ids[a]
    s.inc_key[0] = qt
    s.inc_key[1] = qm
    s.ist[FOUND] = 1
    s.ist[UPDATES] += 1
    return True


# --- bounds over a node tuple ---


@jit
def _tuple_feasible(p: Problem, nodes: NDArray[np.int64]) -> bool:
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


@jit
def _margin_bound(p: Problem, nodes: NDArray[np.int64]) -> float:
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


@jit
def _energy_bound(p: Problem, nodes: NDArray[np.int64]) -> float:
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


@jit
def _node_boxes(p: Problem, s: State, nodes: NDArray[np.int64]) -> None:
    """The nodes' boxes into s.xy[:n] and their smallest normal z into s.vec[32:32 + n] (for _tipping)."""
    for a in range(p.n):
        for i in range(6):
            s.xy[a, i] = p.box[nodes[a], i]
        s.vec[32 + a] = p.node_nz_min[nodes[a]]


@jit
def _tipping(p: Problem, boxes: NDArray[np.float64], nz: NDArray[np.float64], caps: NDArray[np.float64], compliant: bool,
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
    v, mu, r, rho = p.prm[0], p.prm[1], p.prm[2], p.prm[3]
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
        return math.inf
    if not compliant:
        # gravity's geometric moment on the part's rotation theta, at most W h |theta|, and while it holds
        # |theta| <= kappa (N_j + f_max) at every cup (its bending and torsion within their limits):
        # a share W h kappa / n of it is one more bending arm per cup
        k_b, k_tau = p.prm[9], p.prm[10]
        kappa = math.sqrt((r / (2.0 * k_b)) ** 2 + (r * mu / k_tau) ** 2)
        weight = 0.0
        for case in range(p.w0_raw.shape[0]):
            weight = max(weight, -p.w0_raw[case, 2])
        rho = rho + weight * max(p.com[2] - zlo, 0.0) * kappa / n
    q = ((0.0 if compliant else rho) + xz * smax + mu * (xz + r * smax)) / den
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
            for side in (1.0, -1.0):
                # g(x) = side (e_x (x_y - a_y) - e_y (x_x - a_x)): signed distance from the line through a, b
                if n >= 3:
                    ok = True
                    for c in range(n):
                        if c != a and c != b:
                            cx = 0.5 * (boxes[c, 0] + boxes[c, 3])
                            cy = 0.5 * (boxes[c, 1] + boxes[c, 4])
                            if side * (ex * (cy - ay) - ey * (cx - ax)) <= 0.0:
                                ok = False
                    if not ok:
                        continue
                lowest = math.inf
                highest = 0.0
                for c in range(n):
                    bx = boxes[c]
                    # g is linear, so its extremes over the box are at the corners
                    gx0 = side * (-ey) * (bx[0] - ax)
                    gx1 = side * (-ey) * (bx[3] - ax)
                    gy0 = side * ex * (bx[1] - ay)
                    gy1 = side * ex * (bx[4] - ay)
                    lowest = min(lowest, min(gx0, gx1) + min(gy0, gy1))
                    highest += max(gx0, gx1) + max(gy0, gy1)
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


@jit
def bound(p: Problem, s: State, nodes: NDArray[np.int64], bar: float) -> float:
    """An upper bound on the worst press of every configuration in the tuple."""
    n = p.n
    sel = nodes[:n]
    if p.judge == COMPLIANCE:
        _node_boxes(p, s, nodes)
        ub = _tipping(p, s.xy[:n], s.vec[32 : 32 + n], s.caps, False, bar)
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
                _node_boxes(p, s, nodes)
                ub = min(ub, _tipping(p, s.xy[:n], s.vec[32 : 32 + n], s.caps, True, bar))
                if ub < bar:
                    return ub
            ub = min(ub, judge_cases(kinv, p.node_wmap, sel, p.node_geo, p.w0, p.w1, s.order, p.prm, bar, s.out, False,
                                     p.dummy3, p.dummy4, s.vec))
        if n == 2:
            ub = min(ub, _energy_bound(p, nodes))
        return ub
    return point_cases(p.node_cols, sel, p.node_eta, p.w0, p.w1, s.order, p.prm[0], bar, s.out, False, p.dummy3)


# --- leaves: every configuration of a tuple of leaf nodes ---


@jit
def _first(p: Problem, nodes: NDArray[np.int64], pos: NDArray[np.int64], start: int) -> bool:
    for q in range(start, p.n):
        lo = pos[q - 1] + 1 if q > 0 and nodes[q] == nodes[q - 1] else p.lo[nodes[q]]
        pos[q] = lo
        if lo >= p.hi[nodes[q]]:
            return False
    return True


@jit
def _next(p: Problem, nodes: NDArray[np.int64], pos: NDArray[np.int64]) -> bool:
    q = p.n - 1
    while q >= 0:
        pos[q] += 1
        if pos[q] < p.hi[nodes[q]]:
            if _first(p, nodes, pos, q + 1):
                return True
            continue
        q -= 1
    return False


@jit
def enumerate_leaves(p: Problem, s: State, nodes: NDArray[np.int64]) -> None:
    """Consider every configuration of a tuple whose nodes are all leaves."""
    pos = np.empty(p.n, dtype=np.int64)
    s.ist[LEAVES] += 1
    if not _first(p, nodes, pos, 0):
        return
    while True:
        consider(p, s, pos)
        if not _next(p, nodes, pos):
            return


# --- the main loop ---


@jit
def _incumbent_bar(s: State) -> float:
    return early_exit_bar(s.inc_key[0]) if s.ist[FOUND] > 0 else -math.inf


@jit
def _keep(s: State, ub: float, ubm: float) -> bool:
    if s.ist[FOUND] == 0:
        return True
    return may_beat(ub, ubm, s.inc_key[0], s.inc_key[1])


@jit
def _sort_tuple(nodes: NDArray[np.int64], n: int) -> None:
    for i in range(1, n):
        j = i
        while j > 0 and nodes[j - 1] > nodes[j]:
            t = nodes[j]
            nodes[j] = nodes[j - 1]
            nodes[j - 1] = t
            j -= 1


@jit
def offer(p: Problem, s: State, nodes: NDArray[np.int64]) -> None:
    """Bound a tuple and push it if it may hold a configuration ranking at or above the incumbent."""
    s.ist[BOUNDED] += 1
    if not _tuple_feasible(p, nodes):
        s.ist[PRUNED] += 1
        return
    ubm = _margin_bound(p, nodes)
    if ubm < 0.0:
        s.ist[PRUNED] += 1
        return
    bar = _incumbent_bar(s)
    ub = bound(p, s, nodes, bar)
    if not _keep(s, ub, ubm):
        s.ist[PRUNED] += 1
        return
    size = 0.0
    for a in range(p.n):
        size += p.diam[nodes[a]]
    push(s, nodes, ub, ubm, size)


@jit
def expand(p: Problem, s: State, max_steps: int) -> int:
    """Expand up to max_steps tuples, best bound first. Returns DONE, STEPS or FULL."""
    n = p.n
    cap = s.heap_nodes.shape[0]
    nodes = np.empty(4, dtype=np.int64)
    child = np.empty(4, dtype=np.int64)
    for _ in range(max_steps):
        if s.ist[SIZE] == 0:
            return DONE
        if s.ist[FOUND] > 0 and quantize(s.heap_key[0, 0] + 1e-12 * (abs(s.heap_key[0, 0]) + 1.0)) < s.inc_key[0]:
            s.ist[SIZE] = 0  # the largest press bound left cannot reach the incumbent: proven
            return DONE
        if s.ist[SIZE] + n + 1 > cap:
            return FULL
        ub, ubm = s.heap_key[0, 0], s.heap_key[0, 1]
        _pop(s, nodes)
        s.ist[POPPED] += 1
        if not _keep(s, ub, ubm):
            s.ist[PRUNED] += 1  # raised bar since it was pushed (or a tie it cannot win on the margin)
            continue
        # Split the largest inner node; a leaf-only tuple is enumerated.
        split = -1
        for a in range(n):
            if p.left[nodes[a]] >= 0 and (split < 0 or p.diam[nodes[a]] > p.diam[nodes[split]]):
                split = a
        if split < 0:
            enumerate_leaves(p, s, nodes)
            continue
        target = nodes[split]
        first = split
        while first > 0 and nodes[first - 1] == target:
            first -= 1
        mult = 0
        while first + mult < n and nodes[first + mult] == target:
            mult += 1
        lc, rc = p.left[target], p.right[target]
        for k in range(mult + 1):  # k copies of the right child, mult - k of the left
            for a in range(4):
                child[a] = nodes[a]
            for j in range(mult):
                child[first + j] = lc if j < mult - k else rc
            _sort_tuple(child, n)
            offer(p, s, child)
    return STEPS


@jit
def start(p: Problem, s: State) -> None:
    """Seed the heap with the root tuple (root repeated n times)."""
    nodes = np.zeros(4, dtype=np.int64)
    offer(p, s, nodes)


@jit
def refine(p: Problem, s: State, nbr_ptr: NDArray[np.int64], nbr: NDArray[np.int64], rounds: int) -> int:
    """Local search from the incumbent: move one module at a time to a neighbouring candidate
    while that improves the key. Returns the number of improvements."""
    n = p.n
    pos = np.empty(n, dtype=np.int64)
    improved = 0
    for _ in range(rounds):
        if s.ist[FOUND] == 0:
            return improved
        any_better = False
        for j in range(n):
            for a in range(n):
                pos[a] = s.inc_pos[a]
            base = s.inc_pos[j]
            for q in range(nbr_ptr[base], nbr_ptr[base + 1]):
                cand = nbr[q]
                clash = False
                for a in range(n):
                    if a != j and s.inc_pos[a] == cand:
                        clash = True
                if clash:
                    continue
                for a in range(n):
                    pos[a] = s.inc_pos[a]
                pos[j] = cand
                if consider(p, s, pos):
                    any_better = True
                    improved += 1
        if not any_better:
            return improved
    return improved


def make_state(n_cases: int, capacity: int) -> State:
    """Fresh search state with a heap of the given capacity."""
    return State(
        heap_nodes=np.zeros((capacity, 4), dtype=np.int64),
        heap_key=np.zeros((capacity, 3)),
        ist=np.zeros(N_IST, dtype=np.int64),
        inc_pos=np.zeros(4, dtype=np.int64),
        inc_ids=np.zeros(4, dtype=np.int64),
        inc_key=np.array([-math.inf, -math.inf]),
        order=np.arange(n_cases, dtype=np.int64),
        out=np.zeros((n_cases, 3)),
        mats=np.zeros((3, 6, 6)),
        vec=np.zeros(SCRATCH),
        xy=np.zeros((4, 6)),
        ids=np.zeros(4, dtype=np.int64),
        caps=np.zeros(n_cases),
    )


def grow(state: State, capacity: int) -> State:
    """The same state with a larger heap."""
    size = int(state.ist[SIZE])
    nodes = np.zeros((capacity, 4), dtype=np.int64)
    keys = np.zeros((capacity, 3))
    nodes[:size] = state.heap_nodes[:size]
    keys[:size] = state.heap_key[:size]
    return state._replace(heap_nodes=nodes, heap_key=keys)
