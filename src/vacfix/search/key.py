"""SPEC's ranking key, its tie rule and "holds" — written once.

A configuration ranks by, in order:

1. its worst screw's first-limit press (larger is better) — so one that
   holds every screw at the required press (worst >= press) ranks above one
   that does not;
2. its COM margin (larger is better);
3. ties: the lexicographically smallest sorted candidate indices.

Presses and margins are compared after rounding to 1e-6 (N, mm), so that
two computations of the same number that differ in the last bits compare
equal and the tie rule decides, whatever code path produced them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit_inline

QUANTUM = 1e-6
"""Resolution of the key's comparisons (N for presses, mm for margins)."""


@jit_inline
def quantize(x: float) -> float:
    """x rounded to QUANTUM (half up); infinities unchanged."""
    if not math.isfinite(x):
        return x
    return math.floor(x / 1e-6 + 0.5) * 1e-6


@jit_inline
def early_exit_bar(best_threshold: float) -> float:
    """A press below which a threshold rounds below ``best_threshold`` (already quantized)."""
    if best_threshold == math.inf:
        return math.inf
    return best_threshold - 0.5e-6


@jit_inline
def holds(worst_threshold: float, press: float) -> bool:
    """Whether a worst first-limit press holds every screw at the required press."""
    return quantize(worst_threshold) >= quantize(press)


@jit_inline
def better(thr_a: float, margin_a: float, ids_a: NDArray[np.int64], thr_b: float, margin_b: float, ids_b: NDArray[np.int64]) -> bool:
    """Whether configuration a ranks strictly above b (thresholds and margins already quantized;
    ids sorted ascending)."""
    if thr_a != thr_b:
        return thr_a > thr_b
    if margin_a != margin_b:
        return margin_a > margin_b
    for k in range(ids_a.shape[0]):
        if ids_a[k] != ids_b[k]:
            return ids_a[k] < ids_b[k]
    return False


@jit_inline
def may_beat(ub_thr: float, ub_margin: float, thr_b: float, margin_b: float) -> bool:
    """Whether a group whose keys are bounded by (ub_thr, ub_margin) can hold a configuration
    ranking at or above b (thr_b, margin_b quantized)."""
    ut = quantize(ub_thr + 1e-12 * (abs(ub_thr) + 1.0))
    if ut != thr_b:
        return ut > thr_b
    return quantize(ub_margin + 1e-12 * (abs(ub_margin) + 1.0)) >= margin_b
