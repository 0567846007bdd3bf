"""Compile the search's kernels on the second core while the first run works.

numba compiles a kernel on its first call and caches it on disk, one kernel at
a time on one core: the first ``vacfix plan`` after an install spent about
40 s compiling. The CLI therefore starts a child process
(``python -m vacfix._warmup_child FOLDER``) when the cache is cold. The child calls
the kernels the main process needs *later*, on a tiny problem built by the
same code (so the compiled types are the same), and leaves a marker file in
FOLDER after each phase:

1. ``parts``: the moment caps, the compliance judge's case loop and the
   tipping check, which the exact judge and the group bound share. The main
   process compiles the access checks, then the main loop
   (``kernels.expand``, which calls the group bound and the scoring through
   function pointers and so needs neither compiled:
   :func:`vacfix._jit.jit_calling`), the heaps' balancing and the two-module bounds meanwhile.
2. ``judge``: scoring one configuration (``kernels.consider``: admissibility,
   the COM margin, the exact judge). Meanwhile the main process compiles the
   group bound (``kernels.offer``), which it starts only once ``parts`` is
   there; the search's first call waits for ``judge``.
3. ``report``: the per-screw verdicts of the plan (the point model; the
   judge's verdicts run on the kernels of ``parts``).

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
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vacfix._jit import waited_for_compile

PHASES = ("parts", "judge", "report")

_child: subprocess.Popen[bytes] | None = None
_folder: Path | None = None


def enabled() -> bool:
    """Whether a warm-up may be started here: numba in use and not turned off."""
    from vacfix._jit import AVAILABLE

    return AVAILABLE and os.environ.get("VACFIX_WARMUP", "1") != "0"


def start() -> bool:
    """Start the warm-up child if it can help (numba in use, no child yet); returns whether it started.

    The caller checks that the cache is cold (:func:`vacfix._warmup_child.cache_is_warm`)."""
    global _child, _folder
    if _child is not None or not enabled():
        return False
    _folder = Path(tempfile.mkdtemp(prefix="vacfix-warmup-"))
    try:
        _child = subprocess.Popen([sys.executable, "-m", "vacfix._warmup_child", str(_folder), str(os.getpid())], stdin=subprocess.DEVNULL,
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
