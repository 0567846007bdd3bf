"""The exact search's mutable state: a binary max-heap of node tuples, the incumbent and scratch.

The heap is ordered on (press bound, then the tie order of
:attr:`State.heap_key`); the kernels of :mod:`vacfix.search.kernels` push
and pop it, :func:`make_state` and :func:`grow` allocate it from Python.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline, jit_internal
from vacfix.models.compliance import SCRATCH

# ist fields
SIZE, BOUNDED, PRUNED, LEAVES, CONFIGS, EVALUATED, FOUND, UPDATES, POPPED, DECISIVE = range(10)
N_IST = 10


class State(NamedTuple):
    """Everything the kernels update."""

    heap_nodes: NDArray[np.int64]
    """(cap, 4) node tuples."""
    heap_key: NDArray[np.float64]
    """(cap, 4) their bounds (press, margin), the order among equal press bounds: the margin
    bound where the press bound is finite, minus the tuple's size where it is not (so that with
    nothing to go on the search dives to small groups, and a first incumbent, instead of widening),
    and the load case that set the press bound (-1: none): its children's bounds try it first."""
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


@jit_inline
def _above(k: NDArray[np.float64], a: int, b: int) -> bool:
    if k[a, 0] != k[b, 0]:
        return k[a, 0] > k[b, 0]
    return k[a, 2] > k[b, 2]


@jit_inline
def _swap(s: State, a: int, b: int) -> None:
    for j in range(4):
        t = s.heap_nodes[a, j]
        s.heap_nodes[a, j] = s.heap_nodes[b, j]
        s.heap_nodes[b, j] = t
    for j in range(4):
        x = s.heap_key[a, j]
        s.heap_key[a, j] = s.heap_key[b, j]
        s.heap_key[b, j] = x


@jit_inline
def push(s: State, nodes: NDArray[np.int64], ub: float, ubm: float, size: float, case: int) -> None:
    """Add a tuple (the caller checked the capacity); case: the load case that set ub, or -1."""
    _place(s, nodes, ub, ubm, ubm if math.isfinite(ub) else -size, float(case))


@jit_internal
def _place(s: State, nodes: NDArray[np.int64], k0: float, k1: float, k2: float, k3: float) -> None:
    i = s.ist[SIZE]
    s.ist[SIZE] = i + 1
    for j in range(4):
        s.heap_nodes[i, j] = nodes[j]
    s.heap_key[i, 0] = k0
    s.heap_key[i, 1] = k1
    s.heap_key[i, 2] = k2
    s.heap_key[i, 3] = k3
    while i > 0:
        parent = (i - 1) // 2
        if not _above(s.heap_key, i, parent):
            break
        _swap(s, i, parent)
        i = parent


@jit
def pop(s: State, nodes: NDArray[np.int64]) -> None:
    """Move the top tuple into nodes and restore the heap."""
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


@jit
def transfer(src: State, dst: State, count: int) -> None:
    """Move src's best ``count`` tuples, keys and all, to dst (the caller checked dst's capacity)."""
    nodes = np.empty(4, dtype=np.int64)
    for _ in range(min(count, src.ist[SIZE])):
        k0, k1, k2, k3 = src.heap_key[0, 0], src.heap_key[0, 1], src.heap_key[0, 2], src.heap_key[0, 3]
        pop(src, nodes)
        _place(dst, nodes, k0, k1, k2, k3)



def make_state(n_cases: int, capacity: int) -> State:
    """Fresh search state with a heap of the given capacity."""
    return State(
        heap_nodes=np.zeros((capacity, 4), dtype=np.int64),
        heap_key=np.zeros((capacity, 4)),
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
    keys = np.zeros((capacity, 4))
    nodes[:size] = state.heap_nodes[:size]
    keys[:size] = state.heap_key[:size]
    return state._replace(heap_nodes=nodes, heap_key=keys)
