"""The warm-up child of :mod:`vacfix._warmup`: compile the plan's later kernels, phase by phase.

Run as ``python -m vacfix._warmup_child FOLDER PARENT_PID`` by :func:`vacfix._warmup.start`; it
leaves a marker file named after each phase of :data:`vacfix._warmup.PHASES` in FOLDER, and ends
with its parent.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np


def cache_is_warm() -> bool:
    """Whether numba's disk cache already holds kernels of the last phase (fresh for these sources)."""
    try:
        from vacfix.models.point_core import point_cases
        from vacfix.search.kernels import CONSIDER
        from vacfix.search.problem import COMPLIANCE

        kernels: list[Any] = [CONSIDER[COMPLIANCE], point_cases]
        return all(bool(d._cache._cache_file._load_index()) for d in kernels)
    except Exception:  # noqa: BLE001 - numba's cache internals moved: assume cold, a warm-up is harmless
        return False


def _screws() -> list[Any]:
    from vacfix.inputs.screws import Screw

    down = np.array([0.0, 0.0, -1.0])
    return [Screw("0", np.array([60.0, 30.0, 40.0]), down), Screw("1", np.array([20.0, 10.0, 40.0]), down, 50.0)]


def _tiny_search() -> tuple[Any, Any, Any, Any]:
    """A 3-module search on 8 candidates, built by the search's own code (so: its kernel types)."""
    from vacfix.models.compliance import ComplianceParams
    from vacfix.models.loads import screw_loads
    from vacfix.search import kernels
    from vacfix.search.exact import Judge, SearchSpace, _problem

    xy = np.array([[x, y] for x in (0.0, 40.0, 80.0, 120.0) for y in (0.0, 60.0)])
    pts = np.column_stack([xy, np.zeros(len(xy))])
    normals = np.tile([0.0, 0.0, 1.0], (len(xy), 1))
    com = np.array([60.0, 30.0, 20.0])
    loads = screw_loads(0.5, com, _screws())
    space = SearchSpace(pts, normals, np.arange(len(xy), dtype=np.int64), com, 8.7, stroke=50.0)
    judge = Judge("compliance", loads, ComplianceParams(radius=8.7, f_max=5.7, mu=0.5, k_normal=30.0, k_tangential=15.0), 5.7)
    problem, _ = _problem(space, judge, 3, np.arange(len(xy), dtype=np.int64))
    return problem, kernels.make_state(loads.n_cases, 64), space, judge


def _shared_parts(problem: Any, state: Any, pos: Any) -> None:
    """The kernels the exact judge and the group bound share (the moment caps, the compliance judge's case
    loop, the tipping check), called as kernels.consider and kernels.offer call them."""
    from vacfix._jit import compile_for
    from vacfix.models.compliance_core import judge_cases
    from vacfix.models.softening import moment_caps
    from vacfix.search.bounds import tipping

    lower = problem.mat[pos].sum(axis=0)
    kinv = state.mats[0]
    kinv[...] = np.linalg.inv(np.tril(lower) + np.tril(lower, -1).T)
    moment_caps(kinv, pos, problem.geo0, problem.w0, problem.prm, state.caps, state.vec)
    judge_cases(kinv, problem.wmap, pos, problem.geo0, problem.w0, problem.w1, state.order, problem.prm, bar=-math.inf,
                out=state.out, record=False, u_out=problem.dummy3, w_out=problem.dummy4, scratch=state.vec)
    n = pos.size  # the tipping check has no Python wrapper (vacfix._jit.jit_internal)
    compile_for(tipping, problem, state.xy[:n], state.vec[32 : 32 + n], state.caps, True, -math.inf)


def _exit_with(parent: int) -> None:
    """End this process as soon as the parent has gone (killed, or ended without stopping it)."""
    while os.getppid() == parent:
        time.sleep(0.2)
    os._exit(0)


def main(folder: Path, parent: int | None = None) -> None:
    """Compile phase after phase, leaving a marker file in folder after each (and end with the
    parent process)."""
    from vacfix.assess import assess
    from vacfix.config import Config
    from vacfix.inputs.cups import SGB10
    from vacfix.search import kernels

    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()

    def done(phase: str) -> None:
        (folder / phase).touch()

    problem, state, space, judge = _tiny_search()
    pos = np.array([0, 3, 6], dtype=np.int64)
    _shared_parts(problem, state, pos)
    done("parts")
    kernels.consider(problem, state, pos)
    done("judge")
    sel = [0, 3, 6]
    assess(space.points[sel], space.normals[sel], space.com, _screws(), judge.loads, SGB10, Config())
    done("report")


if __name__ == "__main__":  # pragma: no cover - run as the child process
    import signal

    if hasattr(signal, "pthread_sigmask"):  # the parent blocks them in every thread (vacfix.io.signals); a child inherits the mask
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        main(Path(sys.argv[1]), int(sys.argv[2]) if len(sys.argv) > 2 else None)
    except BaseException:  # noqa: BLE001 - Ctrl-C, a stop, anything: the main process compiles what is missing
        os._exit(0)
