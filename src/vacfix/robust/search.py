"""``--robust``: the exact search by the worst-case key, with the load cases added as they are needed.

The robust key of a configuration is its smallest first-limit press over
every load case of :func:`vacfix.robust.cases.vertex_loads` (the judge's
parameters from :func:`vacfix.robust.cases.robust_params`).
:func:`vacfix.search.exact.search` with all of them finds it directly
(:func:`robust_judge`), but its cost grows with the number of load cases
(257 per screw by default). :func:`search_robust` gets the same answer by
constraint generation:

1. search with a working set of cases (at first each screw's nominal case:
   the first round *is* the nominal search);
2. judge the winner C* on every case; if no case outside the working set is
   worse for it than the working set's worst, stop: for any configuration C,
   key_all(C) <= key_work(C) <= key_work(C*) = key_all(C*) (the working set
   is a subset), and a tie with C* in the full key is a tie in the working
   key, broken the same way, so C* is the exact optimum of the full key;
3. else add, for every screw below C*'s working key, its worst case in each
   group of cases sharing a gravity vertex (a configuration that fails under
   gravity at one corner of the COM box often fails at the next), and repeat.

The first working set comes from the same rounds on two coarse lattices of
about 100 candidates (cheap), so that the rounds on every candidate are few
(measured: 1-4). Each round's cost is about a search's; the robust key is
lower than the nominal one and its search proves it with 2-10 times more node
tuples (benchmarks/robust_cases.py).

Each round's bound is an upper bound on the full key too, so a round stopped
by the time limit still gives a proven bound and the best configuration
judged on every case.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vacfix.models.compliance import ComplianceParams
from vacfix.robust.cases import VertexLoads
from vacfix.robust.judge import case_thresholds, quantized
from vacfix.search.exact import Judge, Progress, SearchOutcome, SearchSpace, search

LATTICE_OFFSETS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.5, 0.5), (0.5, 0.0), (0.0, 0.5))
"""Bin offsets of the warm-up lattices (in bin sides)."""


def robust_judge(kind: str, vloads: VertexLoads, params: ComplianceParams, f_max: float) -> Judge:
    """The search's judge on every load case of the set (``params`` from :func:`robust_params`)."""
    return Judge(kind, vloads.loads, params, f_max)


@dataclass(frozen=True)
class RobustSearch:
    """The robust search's answer and how it got there."""

    outcome: SearchOutcome
    """As :func:`vacfix.search.exact.search` gives it; ``worst`` is the full robust key of ``config``."""
    rounds: int
    """Searches run on all candidates."""
    cases_used: int
    """Load cases in the last working set (of ``cases_total``)."""
    cases_total: int
    """Load cases of the set."""
    round_times_s: tuple[float, ...] = field(default_factory=tuple)
    """Wall time of each search (s), the warm-up rounds on the lattice first."""
    warm_rounds: int = 0
    """Searches on the lattice of candidates that chose the first working set."""
    counts: dict[str, int] = field(default_factory=dict)
    """The searches' counts (node tuples bounded, configurations scored, ...) summed over every round."""

    def to_dict(self) -> dict[str, object]:
        """Plain-JSON view for plan.json (``robustness.searches[n]``)."""
        return {"rounds": self.rounds, "warm_rounds": self.warm_rounds, "cases_used": self.cases_used, "cases_total": self.cases_total,
                "round_times_s": [round(t, 3) for t in self.round_times_s], "counts": dict(self.counts)}


def _key(v: float) -> float:
    return float(quantized(np.array([v]))[0])


@dataclass
class _Rounds:
    """The state of the constraint generation."""

    work: NDArray[np.int64]
    best: tuple[float, float, NDArray[np.int64]] | None = None  # full key, margin, configuration
    last: SearchOutcome | None = None
    proven: bool = False
    times: list[float] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)


def _generate(space: SearchSpace, kind: str, vloads: VertexLoads, params: ComplianceParams, f_max: float, n: int, state: _Rounds,
              deadline: float, progress: Progress | None, seed: bool, max_rounds: int, per_screw: int,
              group: NDArray[np.int64] | None, max_expansions: int | None = None, decided_below: float | None = None) -> _Rounds:
    """Rounds of search and full judgement until the winner has no worse case outside the working set."""
    for _ in range(max_rounds):
        left = math.inf if deadline == math.inf else deadline - time.perf_counter()
        if left <= 0:
            break
        sub = vloads.subset(state.work)
        t1 = time.perf_counter()
        res = search(space, Judge(kind, sub.loads, params, f_max), n, 0.0 if left == math.inf else max(left, 0.05), progress, seed=seed,
                     max_expansions=max_expansions, decided_below=decided_below)
        state.times.append(time.perf_counter() - t1)
        state.last = res
        for k, v in res.counts.items():
            state.counts[k] = state.counts.get(k, 0) + int(v)
        if res.config is None:
            state.proven = res.proven
            break
        thr, _ = case_thresholds(kind, space.points[res.config], space.normals[res.config], space.com, vloads.loads, params, f_max)
        full, held = float(thr.min()), float(thr[state.work].min())
        key = (_key(full), res.margin, res.config)
        if state.best is None or key[:2] > state.best[:2]:
            state.best = key
        if full >= held:  # no case outside the working set is worse for the winner: it is the optimum
            state.best, state.proven = key, res.proven
            break
        state.proven = False
        if not res.proven:
            break  # out of time: keep the best configuration judged on every case, and this round's bound
        add = _worst_cases(thr, vloads.loads.screw, vloads.loads.n_screws, held, state.work, per_screw, group)
        state.work = np.unique(np.concatenate([state.work, add]))
    return state


def _lattice(points: NDArray[np.float64], target: int, offset: tuple[float, float] = (0.0, 0.0)) -> NDArray[np.int64]:
    """About ``target`` candidates spread over the x-y footprint: the first in each square bin (bins shifted by
    ``offset`` bin sides)."""
    xy = points[:, :2]
    ext = np.maximum(np.ptp(xy, axis=0), 1e-9)
    side = max(float(np.sqrt(ext[0] * ext[1] / max(target, 1))), 1e-6)
    for _ in range(40):
        b = np.floor((xy - xy.min(axis=0)) / side + np.asarray(offset)).astype(np.int64)
        _, first = np.unique(b[:, 0] * (int(b[:, 1].max()) + 1) + b[:, 1], return_index=True)
        if first.size <= 1.3 * target:
            break
        side *= 1.15
    return np.sort(first).astype(np.int64)


def search_robust(space: SearchSpace, kind: str, vloads: VertexLoads, params: ComplianceParams, f_max: float, n: int,
                  time_limit_s: float = 0.0, progress: Progress | None = None, *, seed: bool = True,
                  max_rounds: int = 50, per_screw: int = 1, warm: int = 100, spread: str = "gravity",
                  lattices: int = 2, max_expansions: int | None = None, decided_below: float | None = None) -> RobustSearch:
    """The best n-module configuration by the robust key (exact when ``outcome.proven``).

    Args:
        space: candidates and admissibility rules (``space.com`` the nominal COM).
        kind: 'compliance' or 'point'.
        vloads: the set's load cases (:func:`vacfix.robust.cases.vertex_loads` about ``space.com``).
        params: the judge's parameters (:func:`vacfix.robust.cases.robust_params`).
        f_max: the point judge's suction limit (N).
        n: number of modules.
        time_limit_s: for all rounds together (0: run to proof).
        progress: as for :func:`~vacfix.search.exact.search`.
        seed: as for :func:`~vacfix.search.exact.search`.
        max_rounds: stop (unproven) after this many rounds.
        per_screw: cases added per screw and round (its worst ones outside the working set) ...
        spread: ... in each group of cases sharing a gravity vertex (mass and COM shift): 'gravity'; or overall: 'screw'.
        warm: first find the working set on about this many candidates spread over the footprint
            (0: start from the nominal cases on all candidates) ...
        lattices: ... on this many lattices (bins shifted by half a side), their working sets joined.
        max_expansions: stop each round's search after this many node tuples (``--search-budget``; None: no budget).
        decided_below: stop a round on all candidates once its bound is below this press (N): the working set's key bounds
            the full key, so no configuration holds over the set (as the nominal search's ``decided_below``).
    """
    t0 = time.perf_counter()
    deadline = math.inf if time_limit_s <= 0 else t0 + time_limit_s
    group = gravity_groups(vloads) if spread == "gravity" else None
    state = _Rounds(work=np.flatnonzero(vloads.nominal).astype(np.int64))
    c = space.points.shape[0]
    if warm and c > 1.5 * warm:
        for offset in LATTICE_OFFSETS[:lattices]:
            sub = _lattice(space.points, warm, offset)
            small = SearchSpace(space.points[sub], space.normals[sub], space.cells[sub], space.com, space.radius,
                                hull_rule=space.hull_rule, spacing=space.spacing, footprint=space.footprint, stroke=space.stroke,
                                **_extra(space))
            pre = _generate(small, kind, vloads, params, f_max, n, _Rounds(work=state.work.copy()),
                            t0 + 0.25 * time_limit_s if time_limit_s > 0 else math.inf, progress=None, seed=seed,
                            max_rounds=max_rounds, per_screw=per_screw, group=group, max_expansions=max_expansions)
            state.work = pre.work
            state.times.extend(pre.times)
            for k, v in pre.counts.items():
                state.counts[k] = state.counts.get(k, 0) + v
    warm_rounds = len(state.times)
    state = _generate(space, kind, vloads, params, f_max, n, state, deadline, progress=progress, seed=seed, max_rounds=max_rounds,
                      per_screw=per_screw, group=group, max_expansions=max_expansions, decided_below=decided_below)
    last, best = state.last, state.best
    if last is None:
        out = SearchOutcome(n, None, -math.inf, -math.inf, math.inf, False, time.perf_counter() - t0, {})
    elif best is None:
        out = SearchOutcome(n, None, -math.inf, -math.inf, last.bound, last.proven, time.perf_counter() - t0, last.counts)
    else:
        bound = best[0] if state.proven else max(best[0], last.bound)
        out = SearchOutcome(n, np.sort(best[2]), best[0], best[1], bound, state.proven, time.perf_counter() - t0, last.counts)
    return RobustSearch(out, len(state.times) - warm_rounds, int(state.work.size), vloads.n_cases, tuple(state.times), warm_rounds,
                        dict(state.counts))


def _extra(space: SearchSpace) -> dict[str, float]:
    """SearchSpace fields beyond the first nine (present in newer versions)."""
    return {k: getattr(space, k) for k in ("base_side",) if hasattr(space, k)}


def _worst_cases(thr: NDArray[np.float64], screw: NDArray[np.int64], n_screws: int, bar: float, work: NDArray[np.int64],
                 per_screw: int, group: NDArray[np.int64] | None = None) -> NDArray[np.int64]:
    """Per screw, its ``per_screw`` worst cases outside the working set that are below ``bar``
    (with ``group``: that many in each group of cases, e.g. each gravity vertex)."""
    outside = np.ones(thr.size, dtype=bool)
    outside[work] = False
    out: list[int] = []
    groups = np.zeros(thr.size, dtype=np.int64) if group is None else group
    for s in range(n_screws):
        for g in np.unique(groups[screw == s]):
            rows = np.flatnonzero((screw == s) & (groups == g) & outside & (thr < bar))
            out.extend(int(r) for r in rows[np.argsort(thr[rows], kind="stable")[:per_screw]])
    return np.array(out, dtype=np.int64)


def gravity_groups(vloads: VertexLoads) -> NDArray[np.int64]:
    """(L,) one label per distinct gravity vertex (mass, COM shift): cases that share their zero-press load."""
    keys = np.round(np.column_stack([vloads.mass_kg, vloads.com_shift[:, :2]]), 9)
    _, label = np.unique(keys, axis=0, return_inverse=True)
    return np.asarray(label, dtype=np.int64).reshape(-1)
