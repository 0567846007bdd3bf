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
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vacfix.configurations import compatible_pairs, count_configurations, hull_margin, iter_configurations
from vacfix.statics import Loads, affine_forces, build_equilibrium, invert_gram, overload_threshold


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
    n_hull: int
    """Of those, how many pass the hull test."""
    n_hold_all: int
    """Of those, how many hold every screw."""
    thinned_to: int | None = None
    """Candidates left after thinning (None: all were searched)."""
    thin_step: int = 1
    """Sub-grid step used for thinning (1: none)."""
    messages: tuple[str, ...] = field(default_factory=tuple)
    """Why there is no configuration, or how the search was limited."""
    shortlist: NDArray[np.int64] | None = None
    """(K, n) runners-up for the area model's re-evaluation: the best rows by the
    point key and by hull margin (candidate indices, best first, deduplicated)."""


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
    budget: int = 20_000_000,
    grid_step: float = 2.0,
    progress: Callable[[str], None] | None = None,
    shortlist: int = 0,
) -> SearchResult:
    """The best n-module configuration by SPEC's key, searched exhaustively.

    With ``shortlist`` > 0, also keep that many runners-up by the point key
    and that many by hull margin (for the area model to re-evaluate).
    """
    say = progress or (lambda _m: None)
    all_idx = np.arange(cand.points.shape[0])
    messages: list[str] = []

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
        return SearchResult(n, None, False, 0.0, -np.inf, total, 0, 0, thinned, step, tuple(messages))
    assert best_row is not None
    return SearchResult(n, best_row, best_key[0], best_key[1], best_key[2], total, n_hull, n_hold, thinned, step, tuple(messages), short)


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

    from vacfix.configurations import compatible_pairs as pairs_ok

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
