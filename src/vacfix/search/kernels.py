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
  from support functions of the nodes' boxes in 16 directions (all in
  :mod:`vacfix.search.bounds`).

Tuples are expanded best bound first; a tuple whose bound cannot reach the
incumbent is dropped. When the heap is empty the incumbent is proven
optimal; when the search is stopped early the top of the heap bounds every
configuration not yet ruled out, which gives the gap.

Scoring one configuration exactly (:func:`consider`) is :mod:`vacfix.search.score`'s.
The static data is :class:`~vacfix.search.problem.Problem`, the heap and
incumbent :class:`~vacfix.search.heap.State`; both, with their codes, are
importable from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_calling, jit_inline, jit_internal
from vacfix.search.bounds import bound, bound_compliance, bound_point, margin_bound, tuple_feasible
from vacfix.search.heap import (
    BOUNDED,
    CONFIGS,
    DECISIVE,
    EVALUATED,
    FOUND,
    LEAVES,
    N_IST,
    POPPED,
    PRUNED,
    SIZE,
    UPDATES,
    State,
    grow,
    make_state,
    pop,
    push,
)
from vacfix.search.key import early_exit_bar, may_beat, quantize
from vacfix.search.problem import CELLS, COMPLIANCE, DISTANCE, NO_SPACING, POINT, Problem
from vacfix.search.score import CONSIDER, _move_to_front, _sort_tuple, consider

__all__ = [
    "BOUNDED", "CELLS", "COMPLIANCE", "CONFIGS", "CONSIDER", "OFFER", "DISTANCE", "DONE", "EVALUATED", "FOUND", "FULL", "LEAVES", "NO_SPACING",
    "N_IST", "POINT", "POPPED", "PRUNED", "SIZE", "STEPS", "UPDATES", "Problem", "State", "bound", "consider",
    "compile_expand", "enumerate_leaves", "expand", "grow", "make_state", "offer", "pop", "push", "refine", "start",
]

DONE, STEPS, FULL = 0, 1, 2
"""What a call to :func:`expand` ended with: heap empty or bound below the incumbent (proof
complete), its step budget used, or the heap full."""


# --- one configuration, exactly: vacfix.search.score ---


# --- leaves: every configuration of a tuple of leaf nodes ---


@jit_internal
def _first(p: Problem, nodes: NDArray[np.int64], pos: NDArray[np.int64], start: int) -> bool:
    for q in range(start, p.n):
        lo = pos[q - 1] + 1 if q > 0 and nodes[q] == nodes[q - 1] else p.lo[nodes[q]]
        pos[q] = lo
        if lo >= p.hi[nodes[q]]:
            return False
    return True


@jit_internal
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


@jit_inline
def enumerate_leaves(p: Problem, s: State, nodes: NDArray[np.int64], score: Callable[..., bool]) -> None:
    """Score (with ``score``: :func:`consider`) every configuration of a tuple whose nodes are all leaves."""
    pos = np.empty(p.n, dtype=np.int64)
    s.ist[LEAVES] += 1
    if not _first(p, nodes, pos, 0):
        return
    while True:
        score(p, s, pos)
        if not _next(p, nodes, pos):
            return


# --- the main loop ---


@jit_inline
def _incumbent_bar(s: State) -> float:
    return early_exit_bar(s.inc_key[0]) if s.ist[FOUND] > 0 else -math.inf


@jit_inline
def _keep(s: State, ub: float, ubm: float) -> bool:
    if s.ist[FOUND] == 0:
        return True
    return may_beat(ub, ubm, s.inc_key[0], s.inc_key[1])


def _offer_for(judge: int) -> Callable[[Problem, State, NDArray[np.int64]], None]:
    """:func:`offer` compiled for one judge (a constant of the closure, as in :func:`_consider_for`)."""

    @jit
    def offer(p: Problem, s: State, nodes: NDArray[np.int64]) -> None:
        s.ist[BOUNDED] += 1
        if not tuple_feasible(p, nodes):
            s.ist[PRUNED] += 1
            return
        ubm = margin_bound(p, nodes)
        if ubm < 0.0:
            s.ist[PRUNED] += 1
            return
        bar = _incumbent_bar(s)
        if judge == COMPLIANCE:
            ub = bound_compliance(p, s, nodes, bar)
        else:
            ub = bound_point(p, s, nodes, bar)
        if not _keep(s, ub, ubm):
            s.ist[PRUNED] += 1
            return
        size = 0.0
        for a in range(p.n):
            size += p.diam[nodes[a]]
        push(s, nodes, ub, ubm, size, s.ist[DECISIVE])

    return offer


OFFER = (_offer_for(COMPLIANCE), _offer_for(POINT))
"""The compiled :func:`offer` of each judge (by the problem's ``judge`` code)."""


def offer(p: Problem, s: State, nodes: NDArray[np.int64]) -> None:
    """Bound a tuple and push it if it may hold a configuration ranking at or above the incumbent."""
    OFFER[p.judge](p, s, nodes)


LEAF_WORK = 8
"""Configurations considered in a leaf tuple that count as one step of :func:`expand` (about what bounding
an inner tuple's children costs), so that a round's time stays near its share whatever it expands."""


def expand(p: Problem, s: State, max_steps: int) -> int:
    """Expand tuples, best bound first, for max_steps steps: a popped tuple is one, and a leaf tuple
    one more per LEAF_WORK configurations it considers (at most max_steps tuples). Returns DONE, STEPS or FULL.

    The compiled loop calls :func:`offer` and :func:`consider` through function pointers
    (:func:`vacfix._jit.jit_calling`): it does not link and optimise their code again, so it compiles
    in about 3 s, without waiting for them (see :mod:`vacfix._warmup`)."""
    return int(_expand_loop(p, s, max_steps, OFFER[p.judge], CONSIDER[p.judge]))


def compile_expand(p: Problem, s: State) -> None:
    """Compile (or load) :func:`expand`'s loop for this problem's types, without calling it: before
    :func:`offer` and :func:`consider` are compiled (a call needs them)."""
    _expand_loop.prepare(p, s, 0, OFFER[p.judge], CONSIDER[p.judge])


def _expand(p: Problem, s: State, max_steps: int, offer: Callable[..., None], consider: Callable[..., bool]) -> int:
    n = p.n
    cap = s.heap_nodes.shape[0]
    nodes = np.empty(4, dtype=np.int64)
    child = np.empty(4, dtype=np.int64)
    work = 0
    while work < max_steps:
        work += 1
        if s.ist[SIZE] == 0:
            return DONE
        if s.ist[FOUND] > 0 and quantize(s.heap_key[0, 0] + 1e-12 * (abs(s.heap_key[0, 0]) + 1.0)) < s.inc_key[0]:
            s.ist[SIZE] = 0  # the largest press bound left cannot reach the incumbent: proven
            return DONE
        if s.ist[SIZE] + n + 1 > cap:
            return FULL
        ub, ubm, decisive = s.heap_key[0, 0], s.heap_key[0, 1], int(s.heap_key[0, 3])
        pop(s, nodes)
        s.ist[POPPED] += 1
        if not _keep(s, ub, ubm):
            s.ist[PRUNED] += 1  # raised bar since it was pushed (or a tie it cannot win on the margin)
            continue
        if decisive >= 0:
            _move_to_front(s.order, decisive)  # the case that bounded the parent most likely rules out its children
        # Split the largest inner node; a leaf-only tuple is enumerated.
        split = -1
        for a in range(n):
            if p.left[nodes[a]] >= 0 and (split < 0 or p.diam[nodes[a]] > p.diam[nodes[split]]):
                split = a
        if split < 0:
            before = s.ist[CONFIGS]
            enumerate_leaves(p, s, nodes, consider)
            work += (s.ist[CONFIGS] - before) // LEAF_WORK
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


def _expand_signature(types: Any, p: Any, s: Any, steps: Any) -> Any:
    """:func:`_expand`'s numba signature for these types of problem, state and step count."""
    tup = types.int64[::1]
    return types.int64(p, s, steps, types.FunctionType(types.none(p, s, tup)), types.FunctionType(types.boolean(p, s, tup)))


_expand_loop = jit_calling(_expand, _expand_signature)


def start(p: Problem, s: State) -> None:
    """Seed the heap with the root tuple (root repeated n times).

    Plain Python: a compiled wrapper would compile the whole bound a second time."""
    offer(p, s, np.zeros(4, dtype=np.int64))


def refine(p: Problem, s: State, nbr_ptr: NDArray[np.int64], nbr: NDArray[np.int64], rounds: int) -> int:
    """Local search from the incumbent: move one module at a time to a neighbouring candidate
    while that improves the key. Returns the number of improvements.

    Plain Python around the compiled :func:`consider` (a few thousand calls of about 10 us): a compiled
    loop would link and optimise consider's code again, about 4 s of a first run's compiling."""
    n = p.n
    pos = np.empty(n, dtype=np.int64)
    improved = 0
    for _ in range(rounds):
        if s.ist[FOUND] == 0:
            return improved
        any_better = False
        for j in range(n):
            base = int(s.inc_pos[j])
            for q in range(int(nbr_ptr[base]), int(nbr_ptr[base + 1])):
                cand = nbr[q]
                if any(a != j and s.inc_pos[a] == cand for a in range(n)):
                    continue
                pos[:] = s.inc_pos[:n]
                pos[j] = cand
                if consider(p, s, pos):
                    any_better = True
                    improved += 1
        if not any_better:
            return improved
    return improved
