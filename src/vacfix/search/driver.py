"""The search loop: rounds of compiled expansion on two heaps side by side.

A node tuple's bound and its children do not depend on any other tuple, so
the heap can be split. :data:`WORKERS` states (heap, incumbent, scratch),
each expanded in its own thread (the kernels release the GIL), run
:data:`ROUND` steps each, then meet: the better incumbent goes to every
state, and a state that has run low on tuples takes the best half of the
fullest one's. Where the incumbent is already the optimum (the seed finds it
on most parts) every tuple whose bound reaches it must be expanded whoever
does it, so the work is the same as one heap's and two cores take half the
time (measured in docs/benchmarks.md).

What a round does depends only on the states at its start, never on how
fast a thread runs: the result, the counts and where a work budget stops
the search are the same on any machine and with any number of cores. Only
the time limit, checked between rounds, depends on speed.
"""

from __future__ import annotations

import math
import os
import signal
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

from vacfix import _warmup
from vacfix._cores import cores_to_use
from vacfix._jit import waited_for_compile, work_clock
from vacfix.search import kernels
from vacfix.search.heap import State, transfer
from vacfix.search.key import better, holds

Progress = Callable[[str], None]

WORKERS = 2
"""States expanded side by side (threads); fixed, so that a search is the same on any machine."""
ROUND = 2048
"""Steps each state expands between two meetings (kernels.expand: a tuple, or a leaf tuple's configurations; about 50 ms)."""
SPARE_HEAP = 1 << 16
"""Initial heap capacity of the states beside the first (they double when full)."""

_pool: tuple[int, ThreadPoolExecutor] | None = None


class Deadline:
    """When to stop (a time limit on the search's work: compiling kernels does not count).

    ``lent`` seconds more are taken, once, by a search whose best found holds at the press
    when its own time is up (:meth:`borrow`)."""

    def __init__(self, seconds: float, lent: float = 0.0) -> None:
        self.t0 = work_clock()
        self.end = math.inf if seconds <= 0 else self.t0 + seconds
        self.lent = max(lent, 0.0) if seconds > 0 else 0.0

    def borrow(self) -> bool:
        """Take the lent time (once); whether there was any."""
        if self.lent <= 0:
            return False
        self.end += self.lent
        self.lent = 0.0
        return True

    def left(self) -> float:
        return self.end - work_clock()

    def elapsed(self) -> float:
        """Seconds since the start, not counting numba compiling kernels (see vacfix._jit.work_clock)."""
        return work_clock() - self.t0


def spawn(first: State) -> list[State]:
    """The first state (seeded, its root tuple pushed) and WORKERS - 1 empty ones sharing its incumbent."""
    states = [first]
    for _ in range(WORKERS - 1):
        s = kernels.make_state(first.out.shape[0], SPARE_HEAP)
        _copy_incumbent(first, s)
        states.append(s)
    return states


def run(problem: kernels.Problem, states: list[State], deadline: Deadline, say: Progress | None, label: str,
        max_expansions: int | None = None, decided_below: float | None = None) -> tuple[list[State], bool]:
    """Expand until proven, out of time or out of work; returns the states and whether the proof is complete.

    The work budget counts the tuples popped from the heaps, so a search stopped by it ends at the
    same point on any machine. With ``decided_below`` (a larger n follows), the search stops once
    its bound is below that press, and takes the deadline's lent time when its own is up while
    its best found holds at that press: its n is then the plan's."""
    _warmup.wait("judge")  # expand scores leaf tuples with the child's consider
    start = popped(states)
    last_report = time.perf_counter()
    while True:
        states = _balance(states)
        if _finished(states):
            return states, True
        steps = ROUND
        if max_expansions is not None:
            left = max_expansions - (popped(states) - start)
            if left <= 0:
                return states, False
            busy = sum(1 for s in states if s.ist[kernels.SIZE] > 0)
            steps = min(steps, -(-left // busy))
        states = _round(problem, states, steps)
        _share_incumbent(states)
        if _finished(states):  # the proof, whatever the clock says
            return states, True
        if deadline.left() <= 0 and not (decided_below is not None and _holds(states, decided_below) and deadline.borrow()):
            return states, False
        if decided_below is not None and bound(states) < decided_below:
            return states, False
        if say is not None and time.perf_counter() - last_report > 1.0:
            last_report = time.perf_counter()
            say(progress_line(label, states, deadline))


def _holds(states: list[State], press: float) -> bool:
    """Whether the best found holds every screw at the press (every state holds the best incumbent after a round)."""
    s = states[0]
    return bool(s.ist[kernels.FOUND]) and holds(float(s.inc_key[0]), press)


def _finished(states: list[State]) -> bool:
    return all(s.ist[kernels.SIZE] == 0 for s in states)


def _round(problem: kernels.Problem, states: list[State], steps: int) -> list[State]:
    """Every state with tuples left expands up to ``steps`` of them, the first in this thread, the others in the pool's.

    States run in turn on this thread while a first run's warm-up child holds the other core: the time a
    second thread would have saved (all but the longest state's) then counts as compiling
    (:func:`vacfix._jit.waited_for_compile`), so that the time limit buys a first run the rounds it buys
    every later run, and the same plan."""
    busy = [k for k, s in enumerate(states) if s.ist[kernels.SIZE] > 0]
    if threads() < 2:
        status, took = {}, []
        for k in busy:
            t0 = time.perf_counter()
            status[k] = kernels.expand(problem, states[k], steps)
            took.append(time.perf_counter() - t0)
        if len(took) > 1 and _cores() >= 2:  # in turn only because the warm-up child compiles
            waited_for_compile(sum(took) - max(took))
        return _grown(states, status)
    pool = _thread_pool() if len(busy) > 1 else None
    futures = [(k, pool.submit(kernels.expand, problem, states[k], steps)) for k in busy[1:]] if pool is not None else []
    status = {busy[0]: kernels.expand(problem, states[busy[0]], steps)}
    for k, f in futures:
        status[k] = f.result()
    return _grown(states, status)


def _thread_pool() -> ThreadPoolExecutor:
    """The pool for the states beside the first, made once per process (a forked child gets its own: its
    parent's threads did not come with it)."""
    global _pool
    if _pool is None or _pool[0] != os.getpid():
        _pool = (os.getpid(), ThreadPoolExecutor(max_workers=WORKERS - 1, thread_name_prefix="vacfix-search", initializer=_deaf))
    return _pool[1]


ASYNC_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2", "SIGALRM",
                                                         "SIGCHLD", "SIGPIPE", "SIGWINCH") if hasattr(signal, name))
"""Signals a search thread blocks, so that the kernel delivers them to the main thread."""


def _deaf() -> None:
    """Block the process's asynchronous signals in a search thread, so that the kernel delivers them to a
    thread that handles them. The CLI blocks SIGINT and SIGTERM in every thread already and reads them in
    a watcher thread (vacfix.io.signals); this keeps a Python API caller's Ctrl-C in its main thread,
    where Python runs its handlers, and never inside a compiled kernel of the search's thread."""
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, ASYNC_SIGNALS)


def threads() -> int:
    """Threads for the states: ``VACFIX_WORKERS`` (a batch's workers set 1), else the usable cores; at most WORKERS.
    One thread runs the states in turn, with the same result and counts: also while a first run's warm-up
    child still compiles the report's kernels on the other core (a second thread would only slow it)."""
    if _warmup.running():
        return 1
    return _cores()


def _cores() -> int:
    return min(WORKERS, cores_to_use())


def _grown(states: list[State], status: dict[int, int]) -> list[State]:
    """The states, those whose heap filled (FULL) with twice the room."""
    out = list(states)
    for k, st in status.items():
        if st == kernels.FULL:
            out[k] = kernels.grow(out[k], 2 * out[k].heap_nodes.shape[0])
    return out


def _copy_incumbent(src: State, dst: State) -> None:
    dst.inc_pos[:] = src.inc_pos
    dst.inc_ids[:] = src.inc_ids
    dst.inc_key[:] = src.inc_key
    dst.ist[kernels.FOUND] = src.ist[kernels.FOUND]


def _share_incumbent(states: list[State]) -> None:
    """Give every state the best incumbent of all (SPEC's key and tie rule)."""
    best = None
    for s in states:
        if s.ist[kernels.FOUND] and (best is None or better(s.inc_key[0], s.inc_key[1], s.inc_ids, best.inc_key[0], best.inc_key[1],
                                                            best.inc_ids)):
            best = s
    if best is not None:
        for s in states:
            if s is not best:
                _copy_incumbent(best, s)


def _balance(states: list[State]) -> list[State]:
    """Move the best half of the fullest heap's surplus to the emptiest, when that one has a quarter of it or less."""
    out = list(states)
    sizes = [int(s.ist[kernels.SIZE]) for s in out]
    big = max(range(len(out)), key=lambda k: (sizes[k], -k))
    small = min(range(len(out)), key=lambda k: (sizes[k], k))
    if sizes[big] < 2 or 4 * sizes[small] > sizes[big]:
        return out
    count = (sizes[big] - sizes[small]) // 2
    need = sizes[small] + count
    if need > out[small].heap_nodes.shape[0]:
        out[small] = kernels.grow(out[small], max(need, 2 * out[small].heap_nodes.shape[0]))
    transfer(out[big], out[small], count)
    return out


def popped(states: list[State]) -> int:
    """Tuples popped from all heaps."""
    return sum(int(s.ist[kernels.POPPED]) for s in states)


def total(states: list[State], field: int) -> int:
    """A counter summed over the states."""
    return sum(int(s.ist[field]) for s in states)


def bound(states: list[State]) -> float:
    """The proven bound on any configuration's worst press: the incumbent's or the best tuple left on a heap."""
    first = states[0]
    best = float(first.inc_key[0]) if first.ist[kernels.FOUND] else -math.inf
    for s in states:
        if s.ist[kernels.SIZE]:
            best = max(best, float(s.heap_key[0, 0]))
    return best


def progress_line(label: str, states: list[State], deadline: Deadline) -> str:
    first = states[0]
    best = float(first.inc_key[0]) if first.ist[kernels.FOUND] else -math.inf
    top = bound(states)
    return (f"{label}: best {_fmt(best)} N, bound {_fmt(top)} N"
            + (f" (gap {_fmt(top - best)} N)" if math.isfinite(best) and math.isfinite(top) else "")
            + f"; {total(states, kernels.BOUNDED):,} groups bounded, {total(states, kernels.EVALUATED):,} configurations scored, "
            f"{deadline.elapsed():.1f} s")


def _fmt(x: float) -> str:
    return "none" if x == -math.inf else ("unbounded" if x == math.inf else f"{x:.2f}")
