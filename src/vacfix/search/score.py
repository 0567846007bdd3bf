"""Scoring one configuration exactly: admissibility, the COM margin, the judge, the incumbent's key.

:func:`consider` is what the search's leaves and its seed call for every configuration they look at;
it is compiled once per judge (:data:`CONSIDER`), the judge a constant of the closure, so that numba
compiles only that judge's code into it. The main loop calls it through a function pointer
(:mod:`vacfix.search.kernels`). Everything here is importable from kernels too.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline
from vacfix.models.compliance import judge_cases, moment_caps
from vacfix.models.linalg import inverse_spd
from vacfix.models.point_core import point_cases
from vacfix.search.bounds import tipping
from vacfix.search.constraints import margin_of
from vacfix.search.heap import CONFIGS, EVALUATED, FOUND, UPDATES, State
from vacfix.search.key import better, early_exit_bar, quantize
from vacfix.search.problem import CELLS, COMPLIANCE, DISTANCE, POINT, Problem

__all__ = ["CONSIDER", "consider"]


@jit_inline
def _judge_compliance(p: Problem, s: State, pos: NDArray[np.int64], bar: float) -> float:
    """The compliance judge's worst press of the configuration at tree positions pos (early stop below bar)."""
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
        t = tipping(p, boxes, s.vec[32 : 32 + n], s.caps, True, bar)
        if t < bar:
            return t
    return judge_cases(kinv, p.wmap, pos, p.geo0, p.w0, p.w1, s.order, p.prm, bar=bar, out=s.out, record=False, u_out=p.dummy3,
                       w_out=p.dummy4, scratch=s.vec)


@jit_inline
def _judge_point(p: Problem, s: State, pos: NDArray[np.int64], bar: float) -> float:
    """The point model's worst press of the configuration at tree positions pos (early stop below bar)."""
    return point_cases(p.cols, pos, p.zero1, p.w0, p.w1, s.order, p.prm[0], bar, out=s.out, record=False, f_out=p.dummy3)


@jit_inline
def _judge_exact(p: Problem, s: State, pos: NDArray[np.int64], bar: float) -> float:
    """The problem's judge (:func:`_judge_compliance` or :func:`_judge_point`), for callers outside the
    search's kernels (tests); each of those calls the one of its judge (:func:`_consider_for`)."""
    if p.judge == COMPLIANCE:
        return _judge_compliance(p, s, pos, bar)
    return _judge_point(p, s, pos, bar)


@jit_inline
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


@jit_inline
def _move_to_front(order: NDArray[np.int64], case: int) -> None:
    k = 0
    while order[k] != case:
        k += 1
    while k > 0:
        order[k] = order[k - 1]
        k -= 1
    order[0] = case


@jit_inline
def _sort_tuple(nodes: NDArray[np.int64], n: int) -> None:
    for i in range(1, n):
        j = i
        while j > 0 and nodes[j - 1] > nodes[j]:
            t = nodes[j]
            nodes[j] = nodes[j - 1]
            nodes[j - 1] = t
            j -= 1


def _consider_for(judge: int) -> Callable[[Problem, State, NDArray[np.int64]], bool]:
    """:func:`consider` compiled for one judge (a constant of the closure: numba compiles only that judge's code)."""

    @jit
    def consider(p: Problem, s: State, pos: NDArray[np.int64]) -> bool:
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
        if judge == COMPLIANCE:  # a constant here: the other judge's branch is not compiled
            worst = _judge_compliance(p, s, pos, bar)
        else:
            worst = _judge_point(p, s, pos, bar)
        if worst < bar:
            # Remember which load case ruled it out: it is tried first next time.
            for c in range(s.order.shape[0]):
                if s.out[s.order[c], 0] == worst:
                    _move_to_front(s.order, s.order[c])
                    break
            return False
        _sort_tuple(ids, n)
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

    return consider


CONSIDER = (_consider_for(COMPLIANCE), _consider_for(POINT))
"""The compiled :func:`consider` of each judge (by the problem's ``judge`` code)."""


def consider(p: Problem, s: State, pos: NDArray[np.int64]) -> bool:
    """Score one configuration (tree positions) and keep it if it beats the incumbent."""
    return bool(CONSIDER[p.judge](p, s, pos))
