"""Work handed to a forked copy of this process, so that a second core can take half of a GIL-bound job.

matplotlib draws under the GIL, so threads cannot share the figures of a report; a forked child can, and it
starts in milliseconds with everything already imported and the plan already in memory (copy-on-write).

The child is only a speed-up. Where fork is not to be used (not Linux, one core, ``VACFIX_WORKERS=1`` as in a
batch's workers, a thread other than the main one, a child of this module itself), or the fork fails, or the
child fails, dies or stops making progress, :meth:`Forked.result` runs the work in this process instead: the
caller gets the same result (and the same exception, with its traceback) either way.

The child never runs its parent's cleanup. It starts with SIGINT and SIGTERM blocked (a Ctrl-C from the terminal
reaches every process of the group: the parent unwinds, kills and reaps the child), leaves by ``os._exit`` (no
exit handler, no ``finally`` of the caller, no temporary-folder cleanup), runs without the garbage collector (no
finalizer of its parent's garbage), and dies with its parent (``PR_SET_PDEATHSIG``), so that a parent killed
outright does not leave it writing or holding the output folder's lock.
"""

from __future__ import annotations

import gc
import os
import pickle
import select
import signal
import struct
import sys
import threading
import time
import warnings
from collections.abc import Callable
from typing import Generic, TypeVar

from vacfix._cores import cores_to_use
from vacfix.io.signals import check_interrupted, pending_interrupt

T = TypeVar("T")

STUCK_S = 20.0
"""How long the child may go without using any CPU before the parent kills it and does its share itself (a
child stuck on a lock another thread held at the fork: rare, but possible inside a threaded application). A
child that is slow but working (compiling kernels, on a loaded machine) is waited for."""

_HEADER = struct.Struct("<Q")
"""The child's message: its length, then the pickled result (a torn or missing message is a failure)."""

_in_child = [False]


def fork_allowed() -> bool:
    """Whether to hand work to a forked child: Linux, from the main thread of a process that is not itself such a
    child, with at least two cores that vacfix may use."""
    if not sys.platform.startswith("linux") or not hasattr(os, "fork") or _in_child[0]:
        return False
    return threading.current_thread() is threading.main_thread() and cores_to_use() >= 2


class Forked(Generic[T]):
    """``fn()`` started in a forked child now; :meth:`result` collects what it returned (pickled through a pipe).

    Use it as a context manager, so that a child still running when the caller leaves (an exception, Ctrl-C) is
    killed and reaped::

        with Forked(lambda: draw(names_b)) as other:
            mine = draw(names_a)
            theirs = other.result()
    """

    def __init__(self, fn: Callable[[], T], allowed: bool | None = None) -> None:
        self._fn = fn
        self._pid: int | None = None
        self._fd: int | None = None
        self._done: list[T] = []
        self.delivered = False
        """Whether :meth:`result` came from the child (False: this process did the work)."""
        if fork_allowed() if allowed is None else allowed:
            self._start()

    def _start(self) -> None:
        blockable = hasattr(signal, "pthread_sigmask")
        try:
            read, write = os.pipe()
        except OSError:
            return
        for stream in (sys.stdout, sys.stderr):  # nothing buffered twice (the child never flushes: os._exit)
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):  # closed, or a reader that has gone: not the child's business
                pass
        parent = os.getpid()
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM}) if blockable else None
        try:
            with warnings.catch_warnings():
                # Python 3.12+ warns on fork in a process with threads (vacfix's signal watcher, idle pools). The child
                # runs only fn, which takes no lock those threads hold, and a stuck child is killed (STUCK_S).
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
        except OSError:  # no memory or no process left: this process does the work
            os.close(read)
            os.close(write)
            return
        finally:
            if mask is not None and os.getpid() == parent:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if pid == 0:  # pragma: no cover - the child (coverage does not follow os._exit)
            code = 1
            try:
                os.close(read)
                code = _child(self._fn, write, parent)
            finally:
                os._exit(code)
        os.close(write)
        self._pid, self._fd = pid, read

    @property
    def forked(self) -> bool:
        """Whether a child was started and not yet collected."""
        return self._pid is not None

    def result(self) -> T:
        """What fn returned: the child's, or (no child, or it failed, died or was stuck) fn() run here."""
        if not self._done:
            data = self._collect()
            if data is not None:
                try:
                    self._done.append(pickle.loads(data))
                    self.delivered = True
                except Exception:  # noqa: BLE001 - a message that does not unpickle: do the work here
                    pass
            if not self._done:
                self._done.append(self._fn())
        return self._done[0]

    def _collect(self) -> bytes | None:
        """The child's whole message, or None when it failed, died or was stuck (it is reaped either way)."""
        if self._pid is None or self._fd is None:
            return None
        chunks: list[bytes] = []
        cpu, still_since = _cpu_ticks(self._pid), time.monotonic()
        try:
            while True:
                if not select.select([self._fd], [], [], 0.1)[0]:
                    if pending_interrupt():  # a Ctrl-C while waiting (the CLI raises it at vacfix's own check points)
                        check_interrupted()
                    now, ticks = time.monotonic(), _cpu_ticks(self._pid)
                    if ticks != cpu:
                        cpu, still_since = ticks, now
                    elif now - still_since > STUCK_S:
                        return None
                    continue
                chunk = os.read(self._fd, 1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
        finally:
            self.close()
        data = b"".join(chunks)
        if len(data) < _HEADER.size or _HEADER.unpack_from(data)[0] != len(data) - _HEADER.size:
            return None
        return data[_HEADER.size:]

    def close(self) -> None:
        """Kill the child if it still runs, reap it and close the pipe."""
        if self._pid is not None:
            pid, self._pid = self._pid, None
            try:
                os.kill(pid, signal.SIGKILL)  # it has sent its message, or it never will: either way it is done
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):  # reaped elsewhere (SIGCHLD ignored, a host's reaper)
                pass
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> Forked[T]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _cpu_ticks(pid: int) -> int:
    """The child's user + system CPU time in clock ticks (-1 when it cannot be read)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rsplit(b")", 1)[1].split()
        return int(fields[11]) + int(fields[12])
    except (OSError, IndexError, ValueError):
        return -1


def _child(fn: Callable[[], object], fd: int, parent: int) -> int:  # pragma: no cover - runs in the child
    """Run fn and send its pickled result; the exit code (the caller leaves by os._exit)."""
    _in_child[0] = True
    gc.disable()
    try:
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG: die with the parent
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        return 1
    try:
        body = pickle.dumps(fn(), protocol=pickle.HIGHEST_PROTOCOL)
    except BaseException:  # noqa: BLE001 - the parent does the work again and gets the error itself
        return 1
    data = memoryview(_HEADER.pack(len(body)) + body)
    try:
        while data:
            data = data[os.write(fd, data):]
    except OSError:
        return 1
    return 0
