"""Compiled search kernels (numba): the exhaustive 2-module scan and an exact, pruned 3-module search.

The 3-module search returns exactly what scoring every triple would: the best K
triples by SPEC's key (holds every screw, worst-screw threshold, hull margin,
smallest sorted indices) and, for the area model's shortlist, the K widest by
margin. It visits each triple once, as a pair (i, j) and a third point v > j in
the order of a k-d tree over the candidates, and skips whole tree nodes of v
that provably hold nothing better than the current bar (the K-th best so far).
A node is skipped when one of these holds for every v in it:

* **hull**: the COM lies at distance d > r from the line through i and j, and v
  lies less than d - r beyond it (then the COM is outside the disks' hull);
* **spacing**: the node shares a cell with i or j;
* **overload**: for one screw, some contact needs more than f_max of suction
  before the press reaches the bar's threshold W, so the triple's worst
  threshold is below W. The least-squares forces come from the
  Frisch-Waugh-Lovell theorem in the frame of the pair: with M the projector
  off span(a_i, a_j), u = M a_v and w = M b(W),

      f_v = (u . w) / |u|^2,     (f_i, f_j) = f2(b) - f_v G_ij^-1 A_ij^T a_v,

  where f2 is the pair's own least-squares solution. Over the node's box in
  column space (centre a_c, half-widths h) u . w lies within a_c . w +-
  |M delta| |w| and |u| within |M a_c| +- |M delta|, with
  |M delta| <= sum_k h_k |M e_k| (tight, because M maps most of the moment
  variation away), and G_ij^-1 A_ij^T a_v is linear in v's frame coordinates.
  Interval arithmetic on these gives each contact's force a bound.
* **margin**: a triple's margin is at most r plus the distance from the COM to
  any of its edges, which rules pairs and nodes out of the margin list and,
  when the bar never overloads (W = inf), out of the key list.

Certificates carry a slack (relative 1e-5 on f_max) so that rounding never
prunes a triple that the exact evaluation ranks among the best, and overload
certificates are only issued where every triple of the node is as well
conditioned as the evaluator requires (det G = det G_ij |u|^2 clears the same
bound), so the evaluator's result there is the closed-form one bounded here.

The bar starts from seeds — subsamples searched exactly by the same kernel —
and tightens as the search goes; chunks of pairs run on every core and post
their bars to each other. A stale or lost post only weakens pruning: the result
does not depend on scheduling, only the number of triples evaluated does.
"""

from __future__ import annotations

import math
import os

import numpy as np
from numpy.typing import NDArray

try:  # numba is a core dependency; if it cannot load, the numpy search takes over
    if os.environ.get("VACFIX_NO_NUMBA"):
        raise ImportError("VACFIX_NO_NUMBA is set")
    import numba
    from numba import njit, prange

    AVAILABLE = True
    WHY_UNAVAILABLE = ""
except Exception as exc:  # pragma: no cover - exercised only without numba
    AVAILABLE = False
    WHY_UNAVAILABLE = f"{type(exc).__name__}: {exc}"

    def njit(*_a, **_k):  # type: ignore[no-redef]
        def wrap(f):  # type: ignore[no-untyped-def]
            return f

        return wrap

    prange = range  # type: ignore[misc]

BAD_CAP = 4096
"""Ill-conditioned configurations kept per chunk for numpy to re-evaluate (more: the caller falls back)."""
SLACK_REL = 1e-5
"""Relative slack of the overload certificates (on f_max and on the press part)."""
NO_CELL = -(1 << 62)
"""node_cell of a tree node whose points span more than one cell."""
GOOD_DET = 1e-9
"""A Gram matrix is well conditioned when det G > GOOD_DET * (trace/n)^n (as in statics.invert_gram)."""


# --- exact evaluation of one configuration -------------------------------------------------


@njit(cache=True, inline="always")
def _dot6(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@njit(cache=True)
def _segdist(cx: float, cy: float, ax: float, ay: float, bx: float, by: float) -> float:
    abx, aby = bx - ax, by - ay
    t = ((cx - ax) * abx + (cy - ay) * aby) / max(abx * abx + aby * aby, 1e-300)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(cx - (ax + t * abx), cy - (ay + t * aby))


@njit(cache=True)
def margin3(cx: float, cy: float, xy: NDArray[np.float64], i: int, j: int, k: int, r: float) -> float:
    """Hull-of-disks margin of three contacts (configurations.hull_margin, rule 'disks')."""
    d = min(_segdist(cx, cy, xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1]),
            _segdist(cx, cy, xy[i, 0], xy[i, 1], xy[k, 0], xy[k, 1]))
    d = min(d, _segdist(cx, cy, xy[j, 0], xy[j, 1], xy[k, 0], xy[k, 1]))
    p = (i, j, k)
    pos = True
    neg = True
    for e in range(3):
        a, b = p[e], p[(e + 1) % 3]
        cr = (xy[b, 0] - xy[a, 0]) * (cy - xy[a, 1]) - (xy[b, 1] - xy[a, 1]) * (cx - xy[a, 0])
        pos = pos and cr > 0
        neg = neg and cr < 0
    return r + (d if (pos or neg) else -d)


@njit(cache=True)
def _threshold(alpha: float, beta: float, f_max: float) -> float:
    t = (-f_max - alpha) / beta if beta < 0 else np.inf
    if alpha < -f_max:
        t = 0.0
    return t


@njit(cache=True)
def statics3(a: NDArray[np.float64], i: int, j: int, k: int, b0: NDArray[np.float64], bp: NDArray[np.float64],
             f_max: float, stop_below: float) -> tuple[float, bool, bool]:
    """Worst-screw overload threshold of contacts (i, j, k), whether every alpha >= -f_max,
    and whether the Gram matrix was well conditioned (if not, the caller re-evaluates with numpy).

    Stops early (returning a value below ``stop_below``) once a screw's threshold drops below it.
    """
    g00 = _dot6(a[i], a[i])
    g11 = _dot6(a[j], a[j])
    g22 = _dot6(a[k], a[k])
    g01 = _dot6(a[i], a[j])
    g02 = _dot6(a[i], a[k])
    g12 = _dot6(a[j], a[k])
    i00 = g11 * g22 - g12 * g12
    i01 = g02 * g12 - g01 * g22
    i02 = g01 * g12 - g02 * g11
    i11 = g00 * g22 - g02 * g02
    i12 = g01 * g02 - g00 * g12
    i22 = g00 * g11 - g01 * g01
    det = g00 * i00 + g01 * i01 + g02 * i02
    scale = (g00 + g11 + g22) / 3.0
    if not det > GOOD_DET * scale**3:
        return 0.0, False, False
    i00 /= det
    i01 /= det
    i02 /= det
    i11 /= det
    i12 /= det
    i22 /= det
    worst = np.inf
    alpha_ok = True
    for s in range(b0.shape[0]):
        r0 = _dot6(a[i], b0[s])
        r1 = _dot6(a[j], b0[s])
        r2 = _dot6(a[k], b0[s])
        p0 = _dot6(a[i], bp[s])
        p1 = _dot6(a[j], bp[s])
        p2 = _dot6(a[k], bp[s])
        al0 = i00 * r0 + i01 * r1 + i02 * r2
        al1 = i01 * r0 + i11 * r1 + i12 * r2
        al2 = i02 * r0 + i12 * r1 + i22 * r2
        be0 = i00 * p0 + i01 * p1 + i02 * p2
        be1 = i01 * p0 + i11 * p1 + i12 * p2
        be2 = i02 * p0 + i12 * p1 + i22 * p2
        t = min(_threshold(al0, be0, f_max), _threshold(al1, be1, f_max), _threshold(al2, be2, f_max))
        t = max(t, 0.0)
        if al0 < -f_max or al1 < -f_max or al2 < -f_max:
            alpha_ok = False
        worst = min(worst, t)
        if worst < stop_below:
            break
    return worst, alpha_ok, True


# --- ranked lists ---------------------------------------------------------------------------


@njit(cache=True)
def _better(h: float, w: float, m: float, ids: NDArray[np.int64], h2: float, w2: float, m2: float,
            ids2: NDArray[np.int64]) -> bool:
    """Key (holds, worst, margin) larger, ties to the lexicographically smaller sorted indices."""
    if h != h2:
        return h > h2
    if w != w2:
        return w > w2
    if m != m2:
        return m > m2
    for q in range(ids.shape[0]):
        if ids[q] != ids2[q]:
            return ids[q] < ids2[q]
    return False


@njit(cache=True)
def _insert_key(keys: NDArray[np.float64], rows: NDArray[np.int64], filled: int, h: float, w: float, m: float,
                ids: NDArray[np.int64]) -> int:
    """Insert into the descending list keys (K, 3) / rows (K, n); returns the new fill count."""
    cap = keys.shape[0]
    pos = filled
    while pos > 0 and _better(h, w, m, ids, keys[pos - 1, 0], keys[pos - 1, 1], keys[pos - 1, 2], rows[pos - 1]):
        pos -= 1
    if pos >= cap:
        return filled
    last = min(filled, cap - 1)
    for q in range(last, pos, -1):
        keys[q] = keys[q - 1]
        rows[q] = rows[q - 1]
    keys[pos, 0], keys[pos, 1], keys[pos, 2] = h, w, m
    rows[pos] = ids
    return min(filled + 1, cap)


@njit(cache=True)
def _better_margin(m: float, ids: NDArray[np.int64], m2: float, ids2: NDArray[np.int64]) -> bool:
    if m != m2:
        return m > m2
    for q in range(ids.shape[0]):
        if ids[q] != ids2[q]:
            return ids[q] < ids2[q]
    return False


@njit(cache=True)
def _insert_margin(marg: NDArray[np.float64], rows: NDArray[np.int64], filled: int, m: float,
                   ids: NDArray[np.int64]) -> int:
    cap = marg.shape[0]
    pos = filled
    while pos > 0 and _better_margin(m, ids, marg[pos - 1], rows[pos - 1]):
        pos -= 1
    if pos >= cap:
        return filled
    last = min(filled, cap - 1)
    for q in range(last, pos, -1):
        marg[q] = marg[q - 1]
        rows[q] = rows[q - 1]
    marg[pos] = m
    rows[pos] = ids
    return min(filled + 1, cap)


@njit(cache=True)
def _sorted_ids(orig: NDArray[np.int64], i: int, j: int, k: int, out: NDArray[np.int64]) -> None:
    x, y, z = orig[i], orig[j], orig[k]
    if x > y:
        x, y = y, x
    if y > z:
        y, z = z, y
    if x > y:
        x, y = y, x
    out[0], out[1], out[2] = x, y, z


# --- 2 modules: exhaustive --------------------------------------------------------------------


@njit(cache=True)
def _compatible(i: int, j: int, cells: NDArray[np.int64], xy: NDArray[np.float64], by_distance: bool,
                footprint: float) -> bool:
    if by_distance:
        return math.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]) >= footprint - 1e-9
    return cells[i, 0] != cells[j, 0] or cells[i, 1] != cells[j, 1]


@njit(cache=True, parallel=True)
def search2(a, xy, cells, by_distance, footprint, b0, bp, cx, cy, r, f_max, press, k_short, n_chunks):  # type: ignore[no-untyped-def]
    """Every compatible pair: counts, and per chunk the best K by key and by margin.

    Returns per chunk: keys (K, 3), rows (K, 2), fill; margins (K,), rows (K, 2), fill;
    counts (n_configurations, n_hull, n_hold); and the ill-conditioned pairs that pass the hull test.
    """
    c = a.shape[0]
    keys = np.full((n_chunks, k_short, 3), -np.inf)
    krows = np.zeros((n_chunks, k_short, 2), np.int64)
    kfill = np.zeros(n_chunks, np.int64)
    marg = np.full((n_chunks, k_short), -np.inf)
    mrows = np.zeros((n_chunks, k_short, 2), np.int64)
    mfill = np.zeros(n_chunks, np.int64)
    counts = np.zeros((n_chunks, 3), np.int64)
    nbad = np.zeros(n_chunks, np.int64)
    badrows = np.zeros((n_chunks, BAD_CAP, 2), np.int64)
    for ch in prange(n_chunks):
        ids = np.zeros(2, np.int64)
        for i in range(ch, c, n_chunks):
            for j in range(i + 1, c):
                if not _compatible(i, j, cells, xy, by_distance, footprint):
                    continue
                counts[ch, 0] += 1
                m = r - _segdist(cx, cy, xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1])
                if not m >= 0:
                    continue
                counts[ch, 1] += 1
                ids[0], ids[1] = i, j
                mfill[ch] = _insert_margin(marg[ch], mrows[ch], mfill[ch], m, ids)
                g00 = _dot6(a[i], a[i])
                g11 = _dot6(a[j], a[j])
                g01 = _dot6(a[i], a[j])
                det = g00 * g11 - g01 * g01
                scale = (g00 + g11) / 2.0
                if not det > GOOD_DET * scale**2:
                    if nbad[ch] < BAD_CAP:
                        badrows[ch, nbad[ch], 0], badrows[ch, nbad[ch], 1] = i, j
                    nbad[ch] += 1
                    continue
                i00, i11, i01 = g11 / det, g00 / det, -g01 / det
                worst = np.inf
                alpha_ok = True
                for s in range(b0.shape[0]):
                    r0 = _dot6(a[i], b0[s])
                    r1 = _dot6(a[j], b0[s])
                    p0 = _dot6(a[i], bp[s])
                    p1 = _dot6(a[j], bp[s])
                    al0 = i00 * r0 + i01 * r1
                    al1 = i01 * r0 + i11 * r1
                    be0 = i00 * p0 + i01 * p1
                    be1 = i01 * p0 + i11 * p1
                    t = max(min(_threshold(al0, be0, f_max), _threshold(al1, be1, f_max)), 0.0)
                    if al0 < -f_max or al1 < -f_max:
                        alpha_ok = False
                    worst = min(worst, t)
                holds = worst >= press and alpha_ok
                if holds:
                    counts[ch, 2] += 1
                kfill[ch] = _insert_key(keys[ch], krows[ch], kfill[ch], 1.0 if holds else 0.0, worst, m, ids)
    return keys, krows, kfill, marg, mrows, mfill, counts, badrows, nbad


# --- 3 modules: pruned exact search -----------------------------------------------------------


@njit(cache=True)
def _pair_frame(a: NDArray[np.float64], i: int, j: int, q1: NDArray[np.float64], q2: NDArray[np.float64]) -> float:
    """Orthonormal basis (q1, q2) of span(a_i, a_j); returns det G_ij (0 if degenerate)."""
    n1 = math.sqrt(_dot6(a[i], a[i]))
    for t in range(6):
        q1[t] = a[i, t] / n1
    p = _dot6(q1, a[j])
    for t in range(6):
        q2[t] = a[j, t] - p * q1[t]
    n2 = math.sqrt(_dot6(q2, q2))
    if not n2 > 1e-12 * math.sqrt(_dot6(a[j], a[j])):
        return 0.0
    for t in range(6):
        q2[t] /= n2
    g00 = _dot6(a[i], a[i])
    g11 = _dot6(a[j], a[j])
    g01 = _dot6(a[i], a[j])
    return g00 * g11 - g01 * g01


@njit(cache=True, inline="always")
def _dot6r(q: NDArray[np.float64], m: NDArray[np.float64], row: int) -> float:
    return q[0] * m[row, 0] + q[1] * m[row, 1] + q[2] * m[row, 2] + q[3] * m[row, 3] + q[4] * m[row, 4] + q[5] * m[row, 5]


@njit(cache=True, inline="always")
def _min_product(alo: float, ahi: float, blo: float, bhi: float) -> float:
    """min of x*y over [alo, ahi] x [blo, bhi]."""
    return min(alo * blo, alo * bhi, ahi * blo, ahi * bhi)


@njit(cache=True)
def _by_orig(orig: NDArray[np.int64], i: int, j: int, k: int) -> tuple[int, int, int]:
    """The three positions sorted by their original candidate index."""
    if orig[i] > orig[j]:
        i, j = j, i
    if orig[j] > orig[k]:
        j, k = k, j
    if orig[i] > orig[j]:
        i, j = j, i
    return i, j, k


@njit(cache=True)
def _wide_dead(mid: NDArray[np.float64], half: NDArray[np.float64], nd: int, xy: NDArray[np.float64], p: int,
               cx: float, cy: float, rho: float) -> bool:
    """Whether every line from point p through the node's box passes within rho of the COM
    (then no triple with that edge has a margin of r + rho or more)."""
    if not rho > 0:
        return False
    ux, uy = cx - xy[p, 0], cy - xy[p, 1]
    sign = 0
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            dx = mid[nd, 0] + sx * half[nd, 0] - xy[p, 0]
            dy = mid[nd, 1] + sy * half[nd, 1] - xy[p, 1]
            dot = dx * ux + dy * uy
            sg = 1 if dot > 0 else (-1 if dot < 0 else 0)
            if sg == 0 or (sign != 0 and sg != sign):
                return False
            sign = sg
            if not abs(dx * uy - dy * ux) < rho * math.hypot(dx, dy) * (1 - 1e-9):
                return False
    return True


@njit(cache=True)
def _bar(keys: NDArray[np.float64], kfill: int, k_short: int, seed_key: NDArray[np.float64]) -> tuple[float, float, float]:
    """The better of the seed key and the K-th best key of a chunk's list."""
    kh, kw, km = seed_key[0], seed_key[1], seed_key[2]
    if kfill >= k_short:
        nh, nw, nm = keys[k_short - 1, 0], keys[k_short - 1, 1], keys[k_short - 1, 2]
        if nh > kh or (nh == kh and (nw > kw or (nw == kw and nm > km))):
            kh, kw, km = nh, nw, nm
    return kh, kw, km


@njit(cache=True, parallel=True)
def search3(a, a2, rhs0, rhsp, xy, cells, orig, by_distance, footprint, b0, bp, cx, cy, r, f_max, press,
            node_mid, node_half, node_ac, node_a2c, node_hw, node_start, node_end, node_left,
            node_right, node_cell, node_rhs0, node_rhsp, frontier,
            seed_key, seed_margin, k_short, k_wide, n_chunks, shared_w, key_list, i_lo, i_hi):  # type: ignore[no-untyped-def]
    """The best K triples by key and by margin, per chunk of first indices, with pruning.

    Arrays are in tree order: node k holds points node_start[k]:node_end[k], lies in the
    XY box node_mid +- node_half and in the column-space box node_ac +- node_hw. Each walk
    starts from the nodes ``frontier`` (a cut through the tree: the levels above it are
    seldom pruned as a whole, so testing them is wasted work).
    ``seed_key`` (3,) is a key that K real triples reach (the pruning starts from it);
    ``seed_margin`` a margin that K real triples reach. With ``key_list`` False only the
    margin list is kept (a geometric search: no statics). ``shared_w`` (1,) is where chunks
    post the worst-screw threshold of their K-th best, so every chunk prunes with the
    best bar found anywhere; a stale or lost post only weakens pruning, never the result.
    Returns per chunk the two ranked
    lists and their fills, the ill-conditioned triples met (at most BAD_CAP per chunk are
    kept; the count is exact), and counters (pairs walked, nodes visited, points tested,
    triples evaluated). Only first indices i_lo <= i < i_hi are walked (tree order): the
    caller walks a long search in batches, between which it reports progress, can be
    interrupted, and raises the bars.
    """
    c = a.shape[0]
    s_n = b0.shape[0]
    n_nodes = node_mid.shape[0]
    keys = np.full((n_chunks, k_short, 3), -np.inf)
    krows = np.zeros((n_chunks, k_short, 3), np.int64)
    kfill = np.zeros(n_chunks, np.int64)
    marg = np.full((n_chunks, k_wide), -np.inf)
    mrows = np.zeros((n_chunks, k_wide, 3), np.int64)
    mfill = np.zeros(n_chunks, np.int64)
    stats = np.zeros((n_chunks, 4), np.int64)
    badrows = np.zeros((n_chunks, BAD_CAP, 3), np.int64)
    nbad = np.zeros(n_chunks, np.int64)
    f_cert = f_max * (1.0 + SLACK_REL) + SLACK_REL
    a2_top = a2.max() if c else 0.0
    for ch in prange(n_chunks):
        ids = np.zeros(3, np.int64)
        q1 = np.zeros(6)
        q2 = np.zeros(6)
        y1 = np.zeros(s_n)
        y2 = np.zeros(s_n)
        wn = np.zeros(s_n)
        score = np.zeros(s_n)
        perm = np.arange(s_n)
        stack = np.zeros(n_nodes + frontier.shape[0] + 2, np.int64)
        # The cut where the walk of the previous pair stopped: consecutive j are neighbours in the
        # tree, so the next walk starts there, trying each node's last killer screw first.
        front = np.zeros(n_nodes + frontier.shape[0], np.int64)
        front_next = np.zeros(n_nodes + frontier.shape[0], np.int64)
        killer = np.zeros(n_nodes, np.int64)
        bw = np.zeros(6)
        mcol = np.zeros(6)
        aq1 = np.zeros(6)
        aq2 = np.zeros(6)
        f2i = np.zeros(s_n)
        f2j = np.zeros(s_n)
        ti1 = ti2 = tj1 = tj2 = 0.0
        # a . b(W) for every point and node at the bar's W, refreshed when the bar moves
        rhs_w = np.empty((c, s_n))
        node_w = np.empty((n_nodes, s_n))
        w_cached = np.nan
        for i in range(ch + max(0, (i_lo - ch + n_chunks - 1) // n_chunks) * n_chunks, min(i_hi, c), n_chunks):
            n_front = 0
            for j in range(i + 1, c):
                if not _compatible(i, j, cells, xy, by_distance, footprint):
                    continue
                kh, kw, km = _bar(keys[ch], kfill[ch], k_short, seed_key)
                if kfill[ch] >= k_short and keys[ch, k_short - 1, 1] > shared_w[0]:
                    shared_w[0] = keys[ch, k_short - 1, 1]
                posted = shared_w[0]
                if posted > kw:
                    kw, km = posted, -np.inf  # another chunk's bar: its worst threshold, not its margin
                mw = seed_margin
                if k_wide > 0 and mfill[ch] >= k_wide:
                    mw = max(mw, marg[ch, k_wide - 1])
                # Pair geometry: unit normal of line ij towards the COM, the COM's distance to it.
                ex, ey = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
                el = math.hypot(ex, ey)
                nx, ny, dc = 0.0, 0.0, 0.0
                if el > 0:
                    nx, ny = -ey / el, ex / el
                    dc = nx * (cx - xy[i, 0]) + ny * (cy - xy[i, 1])
                    if dc < 0:
                        nx, ny, dc = -nx, -ny, -dc
                hull_cut = dc > r
                phi_min = dc - r - 1e-9 + nx * xy[i, 0] + ny * xy[i, 1]  # v needs nx x + ny y >= phi_min
                mbound = r + _segdist(cx, cy, xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1])
                need_wide = k_wide > 0 and mbound >= mw - 1e-9
                inf_mode = kw == np.inf
                # With no contact ever overloading at the bar, the margin decides among the best.
                if not need_wide and (not key_list or (inf_mode and mbound < km - 1e-9)):
                    continue
                stats[ch, 0] += 1
                det_ij = _pair_frame(a, i, j, q1, q2)
                can_kill = det_ij > 0 and kw > 0
                rho_w = mw - r  # a triple enters the margin list only if every edge line is this far from the COM
                f_use = SLACK_REL if inf_mode else f_cert
                gfac = 0.0
                good_pt = 0.0
                if can_kill:
                    if not inf_mode and kw != w_cached:
                        for v in range(c):
                            for s in range(s_n):
                                rhs_w[v, s] = rhs0[v, s] + kw * rhsp[v, s]
                        for nd in range(n_nodes):
                            for s in range(s_n):
                                node_w[nd, s] = node_rhs0[nd, s] + kw * node_rhsp[nd, s]
                        w_cached = kw
                    for s in range(s_n):
                        for t in range(6):
                            bw[t] = bp[s, t] if inf_mode else b0[s, t] + kw * bp[s, t]
                        y1[s] = _dot6(q1, bw)
                        y2[s] = _dot6(q2, bw)
                        wn[s] = math.sqrt(max(_dot6(bw, bw) - y1[s] * y1[s] - y2[s] * y2[s], 0.0))
                    for t in range(6):
                        mcol[t] = math.sqrt(max(1.0 - q1[t] * q1[t] - q2[t] * q2[t], 0.0)) * (1 + 1e-12) + 1e-15
                        aq1[t] = abs(q1[t])
                        aq2[t] = abs(q2[t])
                    # Contacts i and j: f_i = f2_i - f_v c_i(v), with f2 the pair's own least-squares
                    # forces and c(v) = G_ij^-1 A_ij^T a_v = T x_v linear in v's frame coordinates.
                    g00 = _dot6(a[i], a[i])
                    g11 = _dot6(a[j], a[j])
                    g01 = _dot6(a[i], a[j])
                    h00, h01, h11 = g11 / det_ij, -g01 / det_ij, g00 / det_ij
                    pi1, pj1, pj2 = _dot6(q1, a[i]), _dot6(q1, a[j]), _dot6(q2, a[j])  # (q2 . a_i = 0)
                    ti1, ti2 = h00 * pi1 + h01 * pj1, h01 * pj2
                    tj1, tj2 = h01 * pi1 + h11 * pj1, h11 * pj2
                    for s in range(s_n):
                        ri = rhsp[i, s] if inf_mode else rhs_w[i, s]
                        rj = rhsp[j, s] if inf_mode else rhs_w[j, s]
                        f2i[s] = h00 * ri + h01 * rj
                        f2j[s] = h01 * ri + h11 * rj
                    # Conditioning: det G = det G_ij |u|^2 must clear GOOD_DET scale^3 for every v.
                    scale = (_dot6(a[i], a[i]) + _dot6(a[j], a[j]) + a2_top) / 3.0
                    good_pt = 1.001 * GOOD_DET * scale**3 / det_ij
                    gfac = math.sqrt(good_pt)
                    # Try first the screws that pull hardest on the tree's centre (they kill most).
                    x1 = _dot6r(q1, node_ac, 0)
                    x2 = _dot6r(q2, node_ac, 0)
                    for s in range(s_n):
                        lin = node_rhsp[0, s] if inf_mode else node_w[0, s]
                        score[s] = (lin - x1 * y1[s] - x2 * y2[s]) / max(wn[s], 1e-300)
                        perm[s] = s
                    for s in range(1, s_n):
                        q = s
                        while q > 0 and score[perm[q]] < score[perm[q - 1]]:
                            perm[q], perm[q - 1] = perm[q - 1], perm[q]
                            q -= 1
                top = 0
                if n_front == 0 or n_front > n_nodes // 3:
                    for q in range(frontier.shape[0] - 1, -1, -1):
                        stack[top] = frontier[q]
                        top += 1
                else:
                    for q in range(n_front - 1, -1, -1):
                        stack[top] = front[q]
                        top += 1
                n_next = 0
                while top > 0:
                    top -= 1
                    nd = stack[top]
                    if node_end[nd] <= j + 1:
                        continue
                    front_next[n_next] = nd  # a stop, unless it is split below
                    n_next += 1
                    stats[ch, 1] += 1
                    # spacing: the node lies in i's or j's cell
                    if not by_distance and node_cell[nd, 0] != NO_CELL:
                        if (node_cell[nd, 0] == cells[i, 0] and node_cell[nd, 1] == cells[i, 1]) or (
                                node_cell[nd, 0] == cells[j, 0] and node_cell[nd, 1] == cells[j, 1]):
                            continue
                    # hull: v must lie at least dc - r beyond the line, towards the COM
                    if hull_cut and (nx * node_mid[nd, 0] + ny * node_mid[nd, 1] + abs(nx) * node_half[nd, 0]
                                     + abs(ny) * node_half[nd, 1]) < phi_min:
                        continue
                    wide_dead = not need_wide or _wide_dead(node_mid, node_half, nd, xy, i, cx, cy, rho_w) or _wide_dead(
                        node_mid, node_half, nd, xy, j, cx, cy, rho_w)
                    if wide_dead and not key_list:
                        continue
                    if can_kill and key_list and wide_dead:
                        x1 = _dot6r(q1, node_ac, nd)
                        x2 = _dot6r(q2, node_ac, nd)
                        uc = math.sqrt(max(node_a2c[nd] - x1 * x1 - x2 * x2, 0.0))
                        # |M delta| <= sum_k hw_k |M e_k| over the node's box: M maps most of the moment
                        # variation away, so this is far tighter than the box's radius.
                        rn = (node_hw[nd, 0] * mcol[0] + node_hw[nd, 1] * mcol[1] + node_hw[nd, 2] * mcol[2]
                              + node_hw[nd, 3] * mcol[3] + node_hw[nd, 4] * mcol[4] + node_hw[nd, 5] * mcol[5])
                        fu2 = f_use * (uc + rn) * (uc + rn)
                        # For contacts i and j: intervals of |u|^2 and of c(v) over the box.
                        dlo = (uc - rn) * (uc - rn) if uc > rn else 0.0
                        dhi = (uc + rn) * (uc + rn)
                        use_ij = dlo > good_pt
                        if use_ij:
                            e1 = (aq1[0] * node_hw[nd, 0] + aq1[1] * node_hw[nd, 1] + aq1[2] * node_hw[nd, 2]
                                  + aq1[3] * node_hw[nd, 3] + aq1[4] * node_hw[nd, 4] + aq1[5] * node_hw[nd, 5])
                            e2 = (aq2[0] * node_hw[nd, 0] + aq2[1] * node_hw[nd, 1] + aq2[2] * node_hw[nd, 2]
                                  + aq2[3] * node_hw[nd, 3] + aq2[4] * node_hw[nd, 4] + aq2[5] * node_hw[nd, 5])
                            ci_mid, ci_rad = ti1 * x1 + ti2 * x2, abs(ti1) * e1 + abs(ti2) * e2
                            cj_mid, cj_rad = tj1 * x1 + tj2 * x2, abs(tj1) * e1 + abs(tj2) * e2
                        killed = False
                        first = killer[nd]
                        for s0 in range(-1, s_n):
                            s = first if s0 < 0 else perm[s0]
                            if s0 >= 0 and s == first:
                                continue
                            lin = (node_rhsp[nd, s] if inf_mode else node_w[nd, s]) - x1 * y1[s] - x2 * y2[s]
                            # u . w <= a_c . w + |M delta| |w|; killing also needs u . w < -|w| gfac,
                            # which makes |u| > gfac: every triple of the node is well conditioned.
                            if lin + rn * wn[s] + fu2 < -wn[s] * gfac:
                                killed = True
                            elif use_ij:
                                nlo, nhi = lin - rn * wn[s], lin + rn * wn[s]
                                flo = nlo / dlo if nlo < 0 else nlo / dhi
                                fhi = nhi / dhi if nhi < 0 else nhi / dlo
                                killed = (f2i[s] - _min_product(flo, fhi, ci_mid - ci_rad, ci_mid + ci_rad) < -f_use
                                          or f2j[s] - _min_product(flo, fhi, cj_mid - cj_rad, cj_mid + cj_rad) < -f_use)
                            if killed:
                                killer[nd] = s
                                break
                        if killed:
                            continue
                    if node_left[nd] >= 0:
                        n_next -= 1  # split: its children stop instead
                        stack[top] = node_left[nd]
                        stack[top + 1] = node_right[nd]
                        top += 2
                        continue
                    # leaf: each point on its own
                    for v in range(max(node_start[nd], j + 1), node_end[nd]):
                        if not (_compatible(i, v, cells, xy, by_distance, footprint)
                                and _compatible(j, v, cells, xy, by_distance, footprint)):
                            continue
                        stats[ch, 2] += 1
                        if hull_cut and nx * xy[v, 0] + ny * xy[v, 1] < phi_min:
                            continue
                        m = -np.inf
                        if need_wide:  # the margin list takes it whatever its statics
                            m = margin3(cx, cy, xy, i, j, v, r)
                            if not m >= 0:
                                continue
                            _sorted_ids(orig, i, j, v, ids)
                            mfill[ch] = _insert_margin(marg[ch], mrows[ch], mfill[ch], m, ids)
                        if not key_list:
                            continue
                        if can_kill:
                            x1 = _dot6r(q1, a, v)
                            x2 = _dot6r(q2, a, v)
                            u2 = a2[v] - x1 * x1 - x2 * x2
                            if u2 > good_pt:
                                killed = False
                                fu2 = f_use * u2
                                ci = ti1 * x1 + ti2 * x2
                                cj = tj1 * x1 + tj2 * x2
                                for s0 in range(s_n):
                                    s = perm[s0]
                                    nv = (rhsp[v, s] if inf_mode else rhs_w[v, s]) - x1 * y1[s] - x2 * y2[s]
                                    fv = nv / u2
                                    if nv + fu2 < 0 or f2i[s] - fv * ci < -f_use or f2j[s] - fv * cj < -f_use:
                                        killed = True
                                        break
                                if killed:
                                    continue
                        if not need_wide:
                            m = margin3(cx, cy, xy, i, j, v, r)
                            if not m >= 0:
                                continue
                            _sorted_ids(orig, i, j, v, ids)
                        stats[ch, 3] += 1
                        if inf_mode and m < km - 1e-9:
                            continue
                        # Evaluate in the order of the original indices, so the arithmetic (and so
                        # the key, to the last bit) does not depend on the tree.
                        p0, p1, p2 = _by_orig(orig, i, j, v)
                        worst, alpha_ok, good3 = statics3(a, p0, p1, p2, b0, bp, f_max, kw)
                        if not good3:
                            if nbad[ch] < BAD_CAP:
                                badrows[ch, nbad[ch], 0] = i
                                badrows[ch, nbad[ch], 1] = j
                                badrows[ch, nbad[ch], 2] = v
                            nbad[ch] += 1
                            continue
                        if worst < kw:
                            continue
                        holds = worst >= press and alpha_ok
                        kfill[ch] = _insert_key(keys[ch], krows[ch], kfill[ch], 1.0 if holds else 0.0, worst, m, ids)
                for q in range(n_next):
                    front[q] = front_next[q]
                n_front = n_next
    return keys, krows, kfill, marg, mrows, mfill, badrows, nbad, stats


@njit(cache=True)
def _listed(rows: NDArray[np.int64], filled: int, ids: NDArray[np.int64]) -> bool:
    for q in range(filled):
        if rows[q, 0] == ids[0] and rows[q, 1] == ids[1] and rows[q, 2] == ids[2]:
            return True
    return False


@njit(cache=True)
def polish3(a, xy, cells, orig, by_distance, footprint, b0, bp, cx, cy, r, f_max, press, starts, k_short,
            k_wide, rounds):  # type: ignore[no-untyped-def]
    """Good triples fast, to seed the bar: from each start row, swap one contact at a time
    for the candidate that improves the key most, for a few rounds. Every triple met is a
    real configuration, so the K-th best of them is a bar the exact search may start from.

    Returns the best K distinct (keys, rows, fill) by key and (margins, rows, fill) by margin.
    """
    c = a.shape[0]
    keys = np.full((k_short, 3), -np.inf)
    krows = np.zeros((k_short, 3), np.int64)
    kfill = 0
    marg = np.full((max(k_wide, 1), ), -np.inf)
    mrows = np.zeros((max(k_wide, 1), 3), np.int64)
    mfill = 0
    ids = np.zeros(3, np.int64)
    for st in range(starts.shape[0]):
        cur = starts[st].copy()
        for _ in range(rounds):
            moved = False
            for pos in range(3):
                o1, o2 = cur[(pos + 1) % 3], cur[(pos + 2) % 3]
                best_h, best_w, best_m, best_v = -np.inf, -np.inf, -np.inf, -1
                for v in range(c):
                    if v == o1 or v == o2:
                        continue
                    if not (_compatible(o1, v, cells, xy, by_distance, footprint)
                            and _compatible(o2, v, cells, xy, by_distance, footprint)):
                        continue
                    m = margin3(cx, cy, xy, o1, o2, v, r)
                    if not m >= 0:
                        continue
                    _sorted_ids(orig, o1, o2, v, ids)
                    if k_wide > 0 and not _listed(mrows, mfill, ids):
                        mfill = _insert_margin(marg, mrows, mfill, m, ids)
                    p0, p1, p2 = _by_orig(orig, o1, o2, v)
                    worst, alpha_ok, good3 = statics3(a, p0, p1, p2, b0, bp, f_max, -np.inf)
                    if not good3:
                        continue
                    h = 1.0 if (worst >= press and alpha_ok) else 0.0
                    if not _listed(krows, kfill, ids):
                        kfill = _insert_key(keys, krows, kfill, h, worst, m, ids)
                    if h > best_h or (h == best_h and (worst > best_w or (worst == best_w and m > best_m))):
                        best_h, best_w, best_m, best_v = h, worst, m, v
                if best_v >= 0 and best_v != cur[pos]:
                    cur[pos] = best_v
                    moved = True
            if not moved:
                break
    return keys, krows, kfill, marg, mrows, mfill


def threads() -> int:
    """Threads for the kernels: VACFIX_WORKERS if set, else every core (at most 4)."""
    want = os.environ.get("VACFIX_WORKERS")
    n = int(want) if want and want.isdigit() else (os.cpu_count() or 1)
    return max(1, min(n, 4))


def set_threads() -> None:
    """Point numba's thread pool at :func:`threads` (never past the pool it started with)."""
    if AVAILABLE:
        numba.set_num_threads(min(threads(), numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


# --- the k-d tree the 3-module search walks ---------------------------------------------------


class Tree:
    """A k-d tree over the candidates' equilibrium columns a = [n; (p - com) x n].

    Each split halves a node along the column coordinate of widest spread (on a
    flat patch that is position; where normals turn it follows them too), so
    nodes are tight where the overload bounds need them to be. Each node keeps
    its XY box (``mid`` +- ``half``), its column-space box (``ac`` +- ``hw``),
    its cell if all its points share one, and a_c . b for the load vectors.
    ``order`` permutes the candidates into tree order: every node holds a
    contiguous run ``start:end`` of it.
    """

    def __init__(self, xy: NDArray[np.float64], cols: NDArray[np.float64], cells: NDArray[np.int64],
                 b0: NDArray[np.float64], bp: NDArray[np.float64], leaf: int = 4) -> None:
        c = xy.shape[0]
        order = np.arange(c)
        lo: list[NDArray[np.float64]] = []
        hi: list[NDArray[np.float64]] = []
        start: list[int] = []
        end: list[int] = []
        left: list[int] = []
        right: list[int] = []

        def build(s: int, e: int) -> int:
            nd = len(start)
            sub = order[s:e]
            lo.append(xy[sub].min(axis=0))
            hi.append(xy[sub].max(axis=0))
            start.append(s)
            end.append(e)
            left.append(-1)
            right.append(-1)
            if e - s > leaf:
                # Split where the columns spread most: nodes tight in column space prune best
                # (on a flat patch that is XY; where normals turn, it follows them too).
                blk = cols[sub]
                axis = int(np.argmax(blk.max(axis=0) - blk.min(axis=0)))
                o = np.lexsort((sub, blk[:, axis]))
                order[s:e] = sub[o]
                mid = (s + e) // 2
                left[nd] = build(s, mid)
                right[nd] = build(mid, e)
            return nd

        build(0, c)
        self.order = order
        self.lo, self.hi = np.array(lo), np.array(hi)
        self.start, self.end = np.array(start, np.int64), np.array(end, np.int64)
        self.left, self.right = np.array(left, np.int64), np.array(right, np.int64)
        ac = cols[order]
        n = len(start)
        self.ac = np.empty((n, 6))
        self.hw = np.empty((n, 6))
        self.cell = np.full((n, 2), NO_CELL, np.int64)
        cl = cells[order]
        for k in range(n):
            blk = ac[self.start[k]:self.end[k]]
            centre = 0.5 * (blk.min(axis=0) + blk.max(axis=0))
            self.ac[k] = centre
            self.hw[k] = 0.5 * (blk.max(axis=0) - blk.min(axis=0)) * (1 + 1e-12) + 1e-12
            cb = cl[self.start[k]:self.end[k]]
            if np.all(cb == cb[0]):
                self.cell[k] = cb[0]
        self.a2c = (self.ac**2).sum(axis=1)
        self.depth = np.zeros(n, np.int64)
        for k in range(n):
            for child in (self.left[k], self.right[k]):
                if child >= 0:
                    self.depth[child] = self.depth[k] + 1
        self.mid = 0.5 * (self.lo + self.hi)
        self.half = 0.5 * (self.hi - self.lo) * (1 + 1e-12) + 1e-12
        self.rhs0 = self.ac @ b0.T
        self.rhsp = self.ac @ bp.T

    def frontier(self, depth: int) -> NDArray[np.int64]:
        """The nodes at the given depth, and the leaves above it, in tree order."""
        pick = (self.depth == depth) | ((self.depth < depth) & (self.left < 0))
        nodes = np.flatnonzero(pick)
        return nodes[np.argsort(self.start[nodes], kind="stable")].astype(np.int64)
