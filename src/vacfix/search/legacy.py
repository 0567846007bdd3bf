"""Plan selection: the exhaustive optimum over configurations, evaluated in batches.

For each n, every pairwise-compatible n-subset of the candidates is scored
by the lexicographic key SPEC prescribes:

1. it passes the hull test (margin >= 0), else it is not a configuration;
2. it holds every screw (no contact overloaded at the required press);
3. the worst screw's overload threshold, larger is better;
4. the hull margin, larger is better;
5. ties: the lexicographically smallest sorted candidate indices.

Blocks arrive in lexicographic order and the first maximum of a block is
kept, so the result is the exhaustive optimum whatever the block size.
When the number of configurations exceeds ``budget``, the candidates are
thinned to a coarser sub-grid first, and the plan says so.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from vacfix.models.point import Loads, affine_forces, build_equilibrium, invert_gram, overload_threshold
from vacfix.search import legacy_kernels as kernels
from vacfix.search.constraints import compatible_pairs, count_configurations, hull_margin, iter_configurations


@dataclass(frozen=True)
class Candidates:
    """The contact candidates handed to the search."""

    points: NDArray[np.float64]
    """(C, 3) contact positions (mm)."""
    normals: NDArray[np.float64]
    """(C, 3) unit normals into the object."""
    cells: NDArray[np.int64]
    """(C, 2) configuration cell of each candidate."""
    record_index: NDArray[np.int64]
    """(C,) index of each candidate in the stage record."""


@dataclass(frozen=True)
class SearchResult:
    """The best configuration of one size n, with its counts."""

    n: int
    """Number of modules."""
    config: NDArray[np.int64] | None
    """(n,) candidate indices of the best configuration, or None if none passes the hull test."""
    holds_all: bool
    """Whether it holds every screw at the required press (point model)."""
    worst_threshold: float
    """Smallest overload threshold over the screws (N), +inf if none overloads."""
    margin: float
    """Hull margin of the COM (mm)."""
    n_configurations: int
    """Pairwise-compatible n-subsets searched."""
    n_hull: int | None
    """Of those, how many pass the hull test (None: the pruned search does not count them)."""
    n_hold_all: int | None
    """Of those, how many hold every screw (None: not counted)."""
    thinned_to: int | None = None
    """Candidates left after thinning (None: all were searched)."""
    thin_step: int = 1
    """Sub-grid step used for thinning (1: none)."""
    messages: tuple[str, ...] = field(default_factory=tuple)
    """Why there is no configuration, or how the search was limited."""
    shortlist: NDArray[np.int64] | None = None
    """(K, n) runners-up for the area model's re-evaluation: the best rows by the
    point key and by hull margin (candidate indices, best first, deduplicated)."""
    method: str = "exhaustive"
    """How the optimum was found: "exhaustive" (every configuration scored), "pruned"
    (compiled branch and bound, exact), or "thinned" (exhaustive over a sub-grid)."""
    n_evaluated: int | None = None
    """Configurations whose statics were evaluated (the rest were pruned or failed the hull test)."""


class GramScorer:
    """Point-model forces of many configurations from per-candidate precomputation.

    Column c of every equilibrium matrix is a_c = [n_c; (p_c - com) x n_c],
    whatever configuration it is in, so A^T A is a gather from the (C, C) Gram
    matrix of the candidates and A^T b from (C, S) products: the normal
    equations of a configuration cost a few dozen flops. Rank-deficient or
    ill-conditioned configurations fall back to the SVD pseudo-inverse.
    """

    def __init__(self, cand: Candidates, com: NDArray[np.float64], loads: Loads) -> None:
        self.cand, self.com, self.loads = cand, com, loads
        cols = np.concatenate([cand.normals, np.cross(cand.points - com, cand.normals)], axis=1)  # (C, 6)
        self.gram = cols @ cols.T  # (C, C)
        b0 = loads.b_gravity[None, :] + loads.b_torque  # (S, 6)
        self.rhs = np.concatenate([cols @ b0.T, cols @ loads.b_press.T], axis=1)  # (C, 2S): gravity+torque, press
        self.n_screws = b0.shape[0]

    def forces(self, rows: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """alpha, beta (m, S, n) for configurations rows (m, n)."""
        m, n = rows.shape
        g = self.gram[rows[:, :, None], rows[:, None, :]]  # (m, n, n)
        rhs = self.rhs[rows]  # (m, n, 2S)
        inv, good = invert_gram(g)
        x = np.matmul(inv, rhs)  # (m, n, 2S)
        x = x.transpose(0, 2, 1)  # (m, 2S, n)
        s = self.n_screws
        alpha, beta = x[:, :s], x[:, s:]
        bad = np.flatnonzero(~good)
        if bad.size:
            a = build_equilibrium(self.cand.points[rows[bad]], self.cand.normals[rows[bad]], self.com)
            alpha[bad], beta[bad] = affine_forces(a, self.loads)
        return alpha, beta


PAIR_SCAN = 25
"""Pairs the compiled 2-module scan scores per budget unit (one unit: one 3-module tree walk)."""


def elementary_symmetric(counts: NDArray[np.int64], n: int) -> int:
    """e_n of the counts: the number of ways to pick n items from n distinct groups."""
    e = [1] + [0] * n
    for c in counts.tolist():
        for k in range(n, 0, -1):
            e[k] += e[k - 1] * int(c)
    return e[n]


def _score_block(
    block: NDArray[np.int64],
    cand: Candidates,
    com: NDArray[np.float64],
    loads: Loads,
    radius: float,
    f_max: float,
    press: float,
    hull_rule: str,
    scorer: GramScorer | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Rows of the block that pass the hull test, with holds_all, worst threshold, margin."""
    xy = cand.points[block][:, :, :2]  # (m, n, 2)
    margin = hull_margin(com[:2], xy, radius, hull_rule)
    keep = np.flatnonzero(margin >= 0)
    if keep.size == 0:
        return keep, np.zeros(0, bool), np.zeros(0), np.zeros(0)
    rows = block[keep]
    if scorer is None:
        a = build_equilibrium(cand.points[rows], cand.normals[rows], com)
        alpha, beta = affine_forces(a, loads)
    else:
        alpha, beta = scorer.forces(rows)
    threshold = overload_threshold(alpha, beta, f_max)  # (m, S)
    worst = threshold.min(axis=1)
    holds = (worst >= press) & np.all(alpha >= -f_max, axis=(1, 2))
    return keep, holds, worst, margin[keep]


def search_best(
    cand: Candidates,
    n: int,
    com: NDArray[np.float64],
    loads: Loads,
    radius: float,
    f_max: float,
    press: float,
    spacing: str = "cells",
    footprint: float = 60.0,
    hull_rule: str = "disks",
    budget: int = 4_000_000,
    grid_step: float = 2.0,
    progress: Callable[[str], None] | None = None,
    shortlist: int = 0,
    compiled: bool = True,
) -> SearchResult:
    """The best n-module configuration by SPEC's key, exactly.

    With ``shortlist`` > 0, also keep that many runners-up by the point key
    and that many by hull margin (for the area model to re-evaluate).

    For 2 and 3 modules with the disks hull rule the compiled kernels are used
    (``compiled=False`` forces the numpy search): the 2-module scan scores every
    pair, the 3-module branch and bound prunes only what provably cannot rank
    (see :mod:`vacfix.search.legacy_kernels`). Their budget counts candidate pairs: up to
    ``budget`` pairs for 3 modules (one tree walk each) and ``PAIR_SCAN`` times as
    many for 2. Otherwise (4 modules, the offsets hull rule, or numba missing)
    numpy scores every configuration, up to ``budget`` of them. Past the budget
    the candidates are thinned to a coarser sub-grid and the result says so.
    """
    say = progress or (lambda _m: None)
    all_idx = np.arange(cand.points.shape[0])
    messages: list[str] = []
    if compiled and kernels.AVAILABLE and hull_rule == "disks" and n in (2, 3) and cand.points.shape[0] >= n:
        # The budget counts candidate pairs: the 3-module search walks the tree once per pair;
        # the 2-module scan only scores each pair, PAIR_SCAN times cheaper.
        limit = budget * (1 if n == 3 else PAIR_SCAN)
        step, idx = 1, all_idx
        while idx.size * (idx.size - 1) // 2 > limit:
            step += 1
            ij = np.round(cand.points[:, :2] / grid_step).astype(np.int64)
            idx = all_idx[(ij[:, 0] % step == 0) & (ij[:, 1] % step == 0)]
        sub = cand if step == 1 else Candidates(cand.points[idx], cand.normals[idx], cand.cells[idx], cand.record_index[idx])
        fast = _search_compiled(sub, n, com, loads, radius, f_max, press, spacing, footprint, shortlist, say)
        if fast is not None:
            if step == 1:
                return fast
            messages.append(
                f"{n} modules: {cand.points.shape[0]:,} candidates are more than the search budget ({budget:,}) allows; "
                f"searched every {step}th grid point ({idx.size:,} candidates) — raise --search-budget for the full search"
            )
            return replace(
                fast, config=None if fast.config is None else idx[fast.config], thinned_to=int(idx.size), thin_step=step,
                shortlist=None if fast.shortlist is None else idx[fast.shortlist], messages=tuple(messages),
            )

    def estimate(sel: NDArray[np.int64]) -> int:
        """Configurations among the selected candidates, without a (C, C) matrix where that is big."""
        if spacing == "cells":  # exact: n candidates from n distinct cells
            _, per_cell = np.unique(cand.cells[sel], axis=0, return_counts=True)
            return elementary_symmetric(per_cell, n)
        if sel.size <= 3000:
            return count_configurations(compatible_pairs(cand.points[sel, :2], cand.cells[sel], spacing, footprint), n)
        return math.comb(int(sel.size), n)  # an upper bound for the distance rule

    step, idx, thinned = 1, all_idx, None
    total = estimate(idx)
    while total > budget:
        step += 1
        ij = np.round(cand.points[:, :2] / grid_step).astype(np.int64)
        idx = all_idx[(ij[:, 0] % step == 0) & (ij[:, 1] % step == 0)]
        total = estimate(idx)
        thinned = int(idx.size)
    ok = compatible_pairs(cand.points[idx, :2], cand.cells[idx], spacing, footprint)
    total = estimate(idx) if spacing == "cells" else count_configurations(ok, n)
    if thinned is not None:
        messages.append(
            f"{n} modules: {cand.points.shape[0]:,} candidates give more configurations than the search budget "
            f"({budget:,}); searched every {step}th grid point ({thinned:,} candidates, {total:,} configurations) — "
            "raise --search-budget for the full search"
        )
    sub = Candidates(cand.points[idx], cand.normals[idx], cand.cells[idx], cand.record_index[idx])
    say(f"{n} modules: scoring {total:,} configurations")

    scorer = GramScorer(sub, com, loads)
    blocks = list(iter_configurations(ok, n))
    ctx = _ScanContext(blocks, idx, sub, com, loads, radius, f_max, press, hull_rule, scorer, shortlist, n)
    workers = _worker_count(total)
    if workers > 1:
        say(f"{n} modules: scoring on {workers} processes")
        parts = _scan_parallel(ctx, workers)
    else:
        parts = [_scan(ctx, 0, len(blocks))]
    merged = _merge(parts, n, shortlist)
    best_key, best_row, n_hull, n_hold = merged.best_key, merged.best_row, merged.n_hull, merged.n_hold
    top_rows, wide_rows = merged.top_rows, merged.wide_rows
    short = None
    if shortlist:
        both = np.concatenate([top_rows, wide_rows])
        _, first = np.unique(both, axis=0, return_index=True)
        short = both[np.sort(first)]
    if best_key is None:
        return SearchResult(n, None, False, 0.0, -np.inf, total, 0, 0, thinned, step, tuple(messages),
                            method="thinned" if thinned is not None else "exhaustive", n_evaluated=0)
    assert best_row is not None
    return SearchResult(n, best_row, best_key[0], best_key[1], best_key[2], total, n_hull, n_hold, thinned, step, tuple(messages), short,
                        method="thinned" if thinned is not None else "exhaustive", n_evaluated=n_hull)


def _count(cand: Candidates, n: int, spacing: str, footprint: float) -> int:
    if spacing == "cells":
        _, per_cell = np.unique(cand.cells, axis=0, return_counts=True)
        return elementary_symmetric(per_cell, n)
    return count_configurations(compatible_pairs(cand.points[:, :2], cand.cells, spacing, footprint), n)


def _rank(rows: NDArray[np.int64], keys: NDArray[np.float64], k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The best k distinct rows by key (holds, worst, margin) descending, then by sorted indices."""
    if rows.shape[0] == 0:
        return rows, keys
    rows = np.sort(rows, axis=1)
    o = np.lexsort(tuple(rows[:, q] for q in range(rows.shape[1] - 1, -1, -1)) + (-keys[:, 2], -keys[:, 1], -keys[:, 0]))
    rows, keys = rows[o], keys[o]
    _, first = np.unique(rows, axis=0, return_index=True)
    keep = np.sort(first)[:k]
    return rows[keep], keys[keep]


def _rank_margin(rows: NDArray[np.int64], margins: NDArray[np.float64], k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The k widest distinct rows by margin, then by sorted indices (as :func:`_rank`)."""
    rows, keys = _rank(rows, np.column_stack([np.zeros((margins.size, 2)), margins]), k)
    return rows, keys[:, 2].copy()


_ILL_CONDITIONED = "{n} modules: too many ill-conditioned configurations for the compiled search; numpy takes over"


def _lists(values: NDArray[np.float64], rows: NDArray[np.int64], fill: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The kernels' per-chunk ranked lists, concatenated."""
    n = rows.shape[-1]
    if rows.shape[1] == 0:
        return values.reshape((0,) + values.shape[2:]), np.zeros((0, n), np.int64)
    vals = np.concatenate([values[ch, : int(fill[ch])] for ch in range(fill.shape[0])])
    return vals, np.concatenate([rows[ch, : int(fill[ch])] for ch in range(fill.shape[0])]).reshape(-1, n)


CHUNKS = 64
"""Chunks of first indices the kernels split the work into (spread over the cores)."""
BATCH_PAIRS = 200_000
"""Candidate pairs per call of the 3-module kernel (about a second's walk): between calls
the search reports progress and acts on interrupts."""
SEED_STARTS = 16
"""Best triples of the seeding subsamples that are polished into the starting bar."""
PROGRESS_EVERY_S = 2.0
"""Least time between two progress lines of one search."""


def _pairs_before(c: int, i: int) -> int:
    """Pairs (i', j), i' < j < c, whose first index i' is below i."""
    return i * (c - 1) - i * (i - 1) // 2


def _batches(c: int) -> NDArray[np.int64]:
    """Bounds of runs of first indices holding about BATCH_PAIRS pairs each."""
    total = _pairs_before(c, c)
    n_b = max(1, min(64, -(-total // BATCH_PAIRS)))
    targets = np.arange(1, n_b) * (total / n_b)
    first = np.arange(c + 1)
    cum = first * (c - 1) - first * (first - 1) // 2
    inner = np.searchsorted(cum, targets)
    return np.unique(np.concatenate([[0], inner, [c]])).astype(np.int64)


def _search_compiled(
    cand: Candidates, n: int, com: NDArray[np.float64], loads: Loads, radius: float, f_max: float, press: float,
    spacing: str, footprint: float, shortlist: int, say: Callable[[str], None],
) -> SearchResult | None:
    """The compiled 2-module scan or 3-module branch and bound; None when numpy must take over."""
    kernels.set_threads()
    c = cand.points.shape[0]
    cols = np.ascontiguousarray(np.concatenate([cand.normals, np.cross(cand.points - com, cand.normals)], axis=1))
    b0 = np.ascontiguousarray(loads.b_gravity[None, :] + loads.b_torque)
    bp = np.ascontiguousarray(loads.b_press)
    xy = np.ascontiguousarray(cand.points[:, :2])
    cells = np.ascontiguousarray(cand.cells.astype(np.int64))
    by_distance = spacing != "cells"
    k_short, k_wide = max(1, shortlist), shortlist
    geometry = (by_distance, float(footprint))
    total = _count(cand, n, spacing, footprint)
    if n == 2:
        say(f"2 modules: scoring all {total:,} configurations")
        keys, krows, kfill, marg, mrows, mfill, counts, badrows, nbad = kernels.search2(
            cols, xy, cells, *geometry, b0, bp, float(com[0]), float(com[1]), float(radius), float(f_max), float(press),
            k_short, CHUNKS)
        order = np.arange(c)
        n_hull: int | None = int(counts[:, 1].sum())
        n_hold: int | None = int(counts[:, 2].sum())
        evaluated: int | None = n_hull
    else:
        say(f"3 modules: branch and bound over {total:,} configurations")
        a2 = (cols**2).sum(axis=1)
        rhs0, rhsp = cols @ b0.T, cols @ bp.T

        def tree_of(sel: NDArray[np.int64]) -> tuple[kernels.Tree, NDArray[np.int64]]:
            tree = kernels.Tree(xy[sel], cols[sel], cells[sel], b0, bp)
            return tree, sel[tree.order]

        def run3(sel: NDArray[np.int64], bar: NDArray[np.float64], bar_margin: float, key_list: bool = True,
                 wide: int = k_wide, built: tuple[kernels.Tree, NDArray[np.int64]] | None = None,
                 i_range: tuple[int, int] | None = None, k: int = k_short):  # type: ignore[no-untyped-def]
            """search3 over the candidates sel (in the order of their own tree) from the given bars,
            for first indices in i_range (tree order; default all)."""
            tree, t = built or tree_of(sel)
            lo, hi = i_range or (0, t.size)
            out = kernels.search3(
                cols[t], a2[t], rhs0[t], rhsp[t], np.ascontiguousarray(xy[t]), cells[t], t, *geometry, b0, bp,
                float(com[0]), float(com[1]), float(radius), float(f_max), float(press), tree.mid, tree.half, tree.ac,
                tree.a2c, tree.hw, tree.start, tree.end, tree.left, tree.right, tree.cell, tree.rhs0, tree.rhsp,
                tree.frontier(3), bar, float(bar_margin), k, wide, CHUNKS, np.full(1, -np.inf), key_list,
                int(lo), int(hi))
            return out, t

        # Seed the bars: spread-out subsamples of growing size, each searched exactly from the bars
        # of the one before, then their best improved one contact at a time over every candidate.
        # Every triple met is a real configuration, so K-th bests of them are bars K triples reach.
        bar, bar_margin = np.full(3, -np.inf), -np.inf
        best_rows = np.zeros((0, 3), np.int64)

        k_seed = max(k_short, SEED_STARTS)

        def raise_bars(keys_l: NDArray[np.float64], rows_l: NDArray[np.int64], margins: NDArray[np.float64]) -> None:
            nonlocal bar, bar_margin, best_rows
            rows_l, keys_l = _rank(rows_l, keys_l, k_seed)
            if rows_l.shape[0]:
                best_rows = rows_l
            if rows_l.shape[0] >= k_short and tuple(keys_l[k_short - 1]) > tuple(bar):
                bar = keys_l[k_short - 1].copy()
            if k_wide and margins.size >= k_wide:
                bar_margin = max(bar_margin, float(np.sort(margins)[::-1][k_wide - 1]))

        if c > 360:
            size = 120
            while size * 3 <= c:
                (s_keys, s_rows, s_kfill, s_marg, _, s_mfill, *_), _ = run3(
                    np.linspace(0, c - 1, size).round().astype(np.int64), bar, bar_margin, k=k_seed)
                keys_l, rows_l = _lists(s_keys, s_rows, s_kfill)
                raise_bars(keys_l, rows_l, np.concatenate([s_marg[ch, : int(s_mfill[ch])] for ch in range(CHUNKS)]))
                size *= 3
            t_all = kernels.Tree(xy, cols, cells, b0, bp).order
            pos = np.empty(c, np.int64)
            pos[t_all] = np.arange(c)
            p_keys, p_rows, p_fill, p_marg, _, p_mfill = kernels.polish3(
                cols[t_all], np.ascontiguousarray(xy[t_all]), cells[t_all], t_all, *geometry, b0, bp, float(com[0]),
                float(com[1]), float(radius), float(f_max), float(press), np.ascontiguousarray(pos[best_rows]),
                k_seed, k_wide, 3)
            raise_bars(p_keys[:p_fill], p_rows[:p_fill], p_marg[:p_mfill] if k_wide else np.zeros(0))
        # The key list, then (a cheaper, geometric walk) the margin list, each in batches of first
        # indices: between batches the bars rise to the best found so far, progress is reported,
        # and an interrupt (Ctrl-C, SIGTERM) is acted on.
        built = tree_of(np.arange(c))
        order = built[1]
        bounds = _batches(c)
        clock = time.perf_counter()
        last = clock
        k_keys, k_rows = np.zeros((0, 3)), np.zeros((0, 3), np.int64)
        bad_parts: list[NDArray[np.int64]] = []
        stats = np.zeros(4, np.int64)
        walks = [True, False] if k_wide else [True]
        m_vals, m_rows = np.zeros(0), np.zeros((0, 3), np.int64)
        for key_list in walks:
            for b in range(len(bounds) - 1):
                out, _ = run3(order, bar, bar_margin, key_list=key_list, wide=0 if key_list else k_wide, built=built,
                              i_range=(int(bounds[b]), int(bounds[b + 1])))
                keys, krows, kfill, marg, mrows, mfill, badrows, nbad, b_stats = out
                if key_list:
                    if np.any(nbad > kernels.BAD_CAP):
                        say(_ILL_CONDITIONED.format(n=n))
                        return None
                    stats += b_stats.sum(axis=0)
                    bad_parts += [order[badrows[ch, : int(nbad[ch])]] for ch in range(CHUNKS)]
                    got_k, got_r = _lists(keys, krows, kfill)
                    k_rows, k_keys = _rank(np.concatenate([k_rows, got_r]), np.concatenate([k_keys, got_k]), k_short)
                    raise_bars(k_keys, k_rows, np.zeros(0))
                else:
                    got_m, got_r = _lists(marg, mrows, mfill)
                    m_rows, m_vals = _rank_margin(np.concatenate([m_rows, got_r]), np.concatenate([m_vals, got_m]), k_wide)
                    raise_bars(np.zeros((0, 3)), np.zeros((0, 3), np.int64), m_vals)
                now = time.perf_counter()
                if now - last >= PROGRESS_EVERY_S and b + 2 < len(bounds):
                    done = _pairs_before(c, int(bounds[b + 1])) / max(_pairs_before(c, c), 1)
                    bar_txt = f"; best worst-screw threshold so far {bar[1]:.1f} N" if key_list and np.isfinite(bar[1]) else ""
                    say(f"3 modules: {'' if key_list else 'margin list: '}{done:.0%} of the pairs walked in "
                        f"{now - clock:.1f} s{bar_txt}")
                    last = now
        n_hull = n_hold = None
        evaluated = int(stats[3])
        bad = np.concatenate(bad_parts).reshape(-1, n) if bad_parts else np.zeros((0, n), np.int64)
    if n == 2:
        if np.any(nbad > kernels.BAD_CAP):
            say(_ILL_CONDITIONED.format(n=n))
            return None
        k_keys, k_rows = _lists(keys, krows, kfill)
        m_vals, m_rows = _lists(marg, mrows, mfill)
        bad = np.concatenate([order[badrows[ch, : int(nbad[ch])]] for ch in range(CHUNKS)]).reshape(-1, n)
    # Ill-conditioned configurations: numpy's SVD path, as the exhaustive search does.
    if bad.shape[0]:
        keep, holds, worst, margin = _score_block(bad, cand, com, loads, radius, f_max, press, "disks")
        k_rows = np.concatenate([k_rows, bad[keep]])
        k_keys = np.concatenate([k_keys, np.column_stack([holds.astype(float), worst, margin])])
        if n_hold is not None:
            n_hold += int(holds.sum())
        if n == 3 and evaluated is not None:
            evaluated += int(keep.size)
    k_rows, k_keys = _rank(k_rows, k_keys, k_short)
    method = "exhaustive" if n == 2 else "pruned"
    if k_rows.shape[0] == 0:
        return SearchResult(n, None, False, 0.0, -np.inf, total, n_hull, n_hold, None, 1, (), method=method, n_evaluated=evaluated)
    short = None
    if shortlist:
        w_rows, _ = _rank_margin(m_rows, m_vals, k_wide)
        both = np.concatenate([k_rows, w_rows])
        _, first = np.unique(both, axis=0, return_index=True)
        short = both[np.sort(first)]
    best = k_keys[0]
    return SearchResult(n, k_rows[0].copy(), bool(best[0] > 0.5), float(best[1]), float(best[2]), total, n_hull, n_hold,
                        None, 1, (), short, method=method, n_evaluated=evaluated)


@dataclass
class _ScanContext:
    blocks: list[NDArray[np.int64]]
    idx: NDArray[np.int64]
    sub: Candidates
    com: NDArray[np.float64]
    loads: Loads
    radius: float
    f_max: float
    press: float
    hull_rule: str
    scorer: GramScorer
    shortlist: int
    n: int


@dataclass
class _Partial:
    """What a run of blocks contributes; merging partials in order equals one serial scan."""

    best_key: tuple[bool, float, float] | None
    best_row: NDArray[np.int64] | None
    n_hull: int
    n_hold: int
    top_rows: NDArray[np.int64]
    top_keys: NDArray[np.float64]
    wide_rows: NDArray[np.int64]
    wide_margin: NDArray[np.float64]


def _keep_top(rows: NDArray[np.int64], keys: NDArray[np.float64], k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    o = np.lexsort((-keys[:, 2], -keys[:, 1], -keys[:, 0]))[:k]  # stable: earlier rows win ties
    return rows[o], keys[o]


def _keep_wide(rows: NDArray[np.int64], margin: NDArray[np.float64], k: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    o = np.argsort(-margin, kind="stable")[:k]
    return rows[o], margin[o]


def _scan(ctx: _ScanContext, begin: int, end: int) -> _Partial:
    """Score blocks[begin:end] in order."""
    n, k_short = ctx.n, ctx.shortlist
    out = _Partial(None, None, 0, 0, np.zeros((0, n), np.int64), np.zeros((0, 3)), np.zeros((0, n), np.int64), np.zeros(0))
    for local in ctx.blocks[begin:end]:
        keep, holds, worst, margin = _score_block(local, ctx.sub, ctx.com, ctx.loads, ctx.radius, ctx.f_max, ctx.press, ctx.hull_rule, ctx.scorer)
        if keep.size == 0:
            continue
        block = ctx.idx[local]
        out.n_hull += int(keep.size)
        out.n_hold += int(holds.sum())
        # First maximum of (holds, worst, margin) in block order = lexicographically smallest row.
        order = np.lexsort((-margin, -worst, ~holds))
        k = int(order[0])
        key = (bool(holds[k]), float(worst[k]), float(margin[k]))
        if out.best_key is None or key > out.best_key:
            out.best_key, out.best_row = key, block[keep[k]].copy()
        if k_short:
            rows = block[keep]
            keys = np.column_stack([holds.astype(float), worst, margin])
            out.top_rows, out.top_keys = _keep_top(np.concatenate([out.top_rows, rows[order[:k_short]]]),
                                                   np.concatenate([out.top_keys, keys[order[:k_short]]]), k_short)
            om = np.argsort(-margin, kind="stable")[:k_short]
            out.wide_rows, out.wide_margin = _keep_wide(np.concatenate([out.wide_rows, rows[om]]),
                                                        np.concatenate([out.wide_margin, margin[om]]), k_short)
    return out


def _merge(parts: list[_Partial], n: int, k_short: int) -> _Partial:
    out = _Partial(None, None, 0, 0, np.zeros((0, n), np.int64), np.zeros((0, 3)), np.zeros((0, n), np.int64), np.zeros(0))
    for p in parts:
        out.n_hull += p.n_hull
        out.n_hold += p.n_hold
        if p.best_key is not None and (out.best_key is None or p.best_key > out.best_key):
            out.best_key, out.best_row = p.best_key, p.best_row
        if k_short:
            out.top_rows, out.top_keys = _keep_top(np.concatenate([out.top_rows, p.top_rows]), np.concatenate([out.top_keys, p.top_keys]), k_short)
            out.wide_rows, out.wide_margin = _keep_wide(np.concatenate([out.wide_rows, p.wide_rows]),
                                                        np.concatenate([out.wide_margin, p.wide_margin]), k_short)
    return out


PARALLEL_MIN_CONFIGURATIONS = 1_000_000
"""Below this many configurations one process scores them all (forking costs more)."""

_CTX: _ScanContext | None = None


def _worker_count(total: int) -> int:
    import multiprocessing as mp
    import os

    if total < PARALLEL_MIN_CONFIGURATIONS or "fork" not in mp.get_all_start_methods():
        return 1
    want = os.environ.get("VACFIX_WORKERS")
    n = int(want) if want and want.isdigit() else (os.cpu_count() or 1)
    return max(1, min(n, 4))


def _init_worker() -> None:
    """Workers die quietly when the pool (or the user) stops them; the parent reports."""
    import signal

    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _scan_range(bounds: tuple[int, int]) -> _Partial:
    assert _CTX is not None
    return _scan(_CTX, *bounds)


def _scan_parallel(ctx: _ScanContext, workers: int) -> list[_Partial]:
    """Score contiguous runs of blocks in forked workers; the partials come back in order."""
    import multiprocessing as mp

    global _CTX
    sizes = np.array([b.shape[0] for b in ctx.blocks], dtype=np.int64)
    cuts = np.searchsorted(np.cumsum(sizes), np.arange(1, workers) * sizes.sum() / workers)
    edges = [0, *[int(c) + 1 for c in cuts], len(ctx.blocks)]
    ranges = [(edges[i], max(edges[i], edges[i + 1])) for i in range(workers)]
    _CTX = ctx
    try:
        with mp.get_context("fork").Pool(workers, initializer=_init_worker) as pool:
            return pool.map(_scan_range, ranges)
    finally:
        _CTX = None


def brute_force_best(
    cand: Candidates,
    n: int,
    com: NDArray[np.float64],
    loads: Loads,
    radius: float,
    f_max: float,
    press: float,
    spacing: str = "cells",
    footprint: float = 60.0,
    hull_rule: str = "disks",
) -> tuple[NDArray[np.int64] | None, tuple[bool, float, float] | None]:
    """The same optimum by itertools over every subset, one at a time (the test oracle)."""
    from itertools import combinations

    from vacfix.search.constraints import compatible_pairs as pairs_ok

    ok = pairs_ok(cand.points[:, :2], cand.cells, spacing, footprint)
    scorer = GramScorer(cand, com, loads)
    best = None
    best_key = None
    for combo in combinations(range(cand.points.shape[0]), n):
        if not all(ok[a, b] for a, b in combinations(combo, 2)):
            continue
        row = np.array(combo)[None]
        keep, holds, worst, margin = _score_block(row, cand, com, loads, radius, f_max, press, hull_rule, scorer)
        if keep.size == 0:
            continue
        key = (bool(holds[0]), float(worst[0]), float(margin[0]))
        if best_key is None or key > best_key:
            best, best_key = row[0], key
    return best, best_key
