"""Work handed to a forked copy of this process, so that a second core can take half of a GIL-bound job.

matplotlib draws under the GIL, so threads cannot share the figures of a report; a forked child can, and it
starts in milliseconds with everything already imported and the plan already in memory (copy-on-write).

The child is only a speed-up. Where fork is not to be used (not Linux, one core, ``VACFIX_WORKERS=1`` as in a
batch's workers), or the child fails, dies or is late, :meth:`Forked.result` runs the work in this process
instead, so the caller gets the same result (and the same exception, with its traceback) either way. The child
never runs cleanup: it leaves by ``os._exit``, so it cannot remove a temporary folder or run exit handlers that
belong to the parent, and SIGINT/SIGTERM stay as the parent had them (the CLI keeps them blocked in every
thread, so a Ctrl-C reaches the parent alone, which kills the child on its way out).
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import sys
import time
import warnings
from collections.abc import Callable
from typing import Generic, TypeVar

from vacfix._cores import allowed_threads, usable_cores
from vacfix.io.signals import check_interrupted

T = TypeVar("T")

LATE_S = 30.0
"""How long the parent waits for the child once its own share is done, before it kills the child and does
the child's share itself (a child stuck on a lock another thread held at the fork: rare, but possible when
vacfix runs inside a threaded application)."""


def fork_allowed() -> bool:
    """Whether to hand work to a forked child: Linux (fork is cheap and safe for this work), and at least two
    cores that vacfix may use."""
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return False
    return (allowed_threads() or usable_cores()) >= 2


class Forked(Generic[T]):
    """``fn()`` started in a forked child now; :meth:`result` collects what it returned (pickled through a pipe).

    Use as a context manager, so that a child still running when the caller leaves (an exception, Ctrl-C) is
    killed and reaped::

        with Forked(lambda: draw(names_b)) as other:
            mine = draw(names_a)
            theirs = other.result()
    """

    def __init__(self, fn: Callable[[], T], allowed: bool | None = None) -> None:
        self._fn = fn
        self._pid: int | None = None
        self._fd: int | None = None
        if not (fork_allowed() if allowed is None else allowed):
            return
        read, write = os.pipe()
        with warnings.catch_warnings():
            # Python 3.12+ warns on fork in a process with threads (vacfix's signal watcher, idle pools). The child
            # runs only fn, which takes no lock those threads hold, and the parent's deadline covers the rest.
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:  # pragma: no cover - the child (coverage does not follow os._exit)
            os.close(read)
            _child(fn, write)
        os.close(write)
        self._pid, self._fd = pid, read

    @property
    def forked(self) -> bool:
        """Whether a child was started (False: :meth:`result` runs fn here)."""
        return self._pid is not None

    def result(self, late_s: float = LATE_S) -> T:
        """What fn returned: the child's, or (no child, or it failed or took more than late_s from now) fn() run here."""
        data = self._collect(late_s)
        if data is not None:
            try:
                return pickle.loads(data)  # type: ignore[no-any-return]
            except Exception:  # noqa: BLE001 - a torn message: do the work here
                pass
        return self._fn()

    def _collect(self, late_s: float) -> bytes | None:
        """The child's message, or None when it failed, died or was late (it is killed and reaped either way)."""
        if self._pid is None or self._fd is None:
            return None
        chunks: list[bytes] = []
        end = time.monotonic() + late_s
        ended = False
        try:
            while True:
                left = end - time.monotonic()
                if left <= 0:
                    return None
                if not select.select([self._fd], [], [], min(left, 0.1))[0]:
                    check_interrupted()  # a Ctrl-C while waiting (the CLI raises it at vacfix's own check points)
                    continue
                chunk = os.read(self._fd, 1 << 20)
                if not chunk:
                    ended = True
                    break
                chunks.append(chunk)
        finally:
            status = self.close(wait=ended)
        return b"".join(chunks) if status == 0 else None

    def close(self, wait: bool = False) -> int | None:
        """Reap the child (killing it first unless wait: it has closed its end and is leaving) and close the
        pipe; its exit code, None when it was killed."""
        status: int | None = None
        if self._pid is not None:
            pid, self._pid = self._pid, None
            if not wait:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:  # pragma: no cover - already reaped elsewhere
                    pass
            _, raw = os.waitpid(pid, 0)
            status = os.waitstatus_to_exitcode(raw)
            if status < 0:
                status = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        return status

    def __enter__(self) -> Forked[T]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _child(fn: Callable[[], object], fd: int) -> None:  # pragma: no cover - runs in the child
    """Run fn, send its pickled result, and leave without any of the parent's cleanup."""
    code = 1
    try:
        data = memoryview(pickle.dumps(fn(), protocol=pickle.HIGHEST_PROTOCOL))
        while data:
            data = data[os.write(fd, data):]
        code = 0
    except BaseException:  # noqa: BLE001 - the parent does the work again and gets the error itself
        pass
    finally:
        os._exit(code)
