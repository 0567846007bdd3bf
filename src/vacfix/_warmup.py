"""Compile the search's kernels on the second core while the first run works.

numba compiles a kernel on its first call and caches it on disk, one kernel at
a time on one core: the first ``vacfix plan`` after an install spent about
40 s compiling. The CLI therefore starts this module as a child process
(``python -m vacfix._warmup FOLDER``) when the cache is cold. The child calls
the kernels the main process needs *later*, on a tiny problem built by the
same code (so the compiled types are the same), and leaves a marker file in
FOLDER after each phase:

1. ``judge``: the exact judge of one configuration (``kernels._judge_exact``:
   both judges' case loops, the moment caps, the tipping check). The main
   process compiles the search's setup and the group bound's own code
   meanwhile, then needs these.
2. ``leaves``: scoring every configuration of a leaf tuple (the COM margin,
   admissibility, the incumbent's key).
3. ``refine``: the local moves of the seed.
4. ``report``: the per-screw verdicts of the plan (judge, point model).

Every numba dispatcher checks the disk cache before compiling a kernel, also
when it is called from another kernel, so the main process loads what the
child has finished. Where it would start compiling a kernel the child is
still working on, it waits for that phase's marker instead (:func:`wait`):
waiting is shorter than compiling the same kernel twice. Nothing here changes
a result: the same functions run; only who compiled them differs.

``VACFIX_WARMUP=0`` turns it off; it is off where numba is not used, and when
the cache already holds the last phase's kernels.
"""

from __future__ import annotations

import atexit
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from vacfix._jit import waited_for_compile

PHASES = ("judge", "leaves", "refine", "report")

_child: subprocess.Popen[bytes] | None = None
_folder: Path | None = None


def enabled() -> bool:
    """Whether a warm-up may be started here: numba in use and not turned off."""
    from vacfix._jit import AVAILABLE

    return AVAILABLE and os.environ.get("VACFIX_WARMUP", "1") != "0"


def cache_is_warm() -> bool:
    """Whether numba's disk cache already holds kernels of the last phase (fresh for these sources)."""
    try:
        from vacfix.models.compliance_core import evaluate_configuration
        from vacfix.search.kernels import refine

        kernels: list[Any] = [refine, evaluate_configuration]
        return all(bool(d._cache._cache_file._load_index()) for d in kernels)
    except Exception:  # noqa: BLE001 - numba's cache internals moved: assume cold, a warm-up is harmless
        return False


def start() -> bool:
    """Start the warm-up child if it can help (cold cache, numba in use); returns whether it started."""
    global _child, _folder
    if _child is not None or not enabled() or cache_is_warm():
        return False
    _folder = Path(tempfile.mkdtemp(prefix="vacfix-warmup-"))
    try:
        _child = subprocess.Popen([sys.executable, "-m", "vacfix._warmup", str(_folder), str(os.getpid())], stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        shutil.rmtree(_folder, ignore_errors=True)
        _folder = None
        return False
    atexit.register(stop)
    return True


def running() -> bool:
    """Whether a warm-up child is still compiling."""
    return _child is not None and _child.poll() is None


def wait(phase: str, timeout: float = 120.0) -> None:
    """Return once the child has finished phase (or has ended, or after timeout); at once without a child."""
    if _child is None or _folder is None:
        return
    marker = _folder / phase
    t0 = time.monotonic()
    while not marker.exists() and _child.poll() is None and time.monotonic() < t0 + timeout:
        time.sleep(0.01)
    waited_for_compile(time.monotonic() - t0)  # time limits measure the search's work, not this


def stop() -> None:
    """End the child (if still running) and remove its folder."""
    global _child, _folder
    if _child is not None:
        if _child.poll() is None:
            _child.terminate()
            try:
                _child.wait(timeout=5)
            except subprocess.TimeoutExpired:  # pragma: no cover - a child that ignores SIGTERM
                _child.kill()
        _child = None
    if _folder is not None:
        shutil.rmtree(_folder, ignore_errors=True)
        _folder = None


# --- the child ---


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
    kernels._judge_exact(problem, state, np.array([0, 3, 6], dtype=np.int64), -math.inf)
    done("judge")
    kernels.enumerate_leaves(problem, state, np.zeros(4, dtype=np.int64))
    done("leaves")
    kernels.refine(problem, state, np.zeros(len(problem.pts) + 1, dtype=np.int64), np.zeros(0, dtype=np.int64), 1)
    done("refine")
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
