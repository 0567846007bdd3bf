"""Signals: SIGINT and SIGTERM unwind a run, and a swallowed one still stops the commit.

:func:`install_signal_handlers` makes SIGINT raise KeyboardInterrupt and
SIGTERM raise :class:`Terminated` and remembers that they came, so a library
that swallows the exception (some optional imports catch ``BaseException``)
cannot make the run carry on and commit: the commit checks
:func:`check_interrupted` with both signals blocked. Where raising at once is
unsafe (right after a numba kernel returns, see :func:`_on_signal`) the
exception comes at the next check point, or from a watchdog thread as soon as
the main thread is elsewhere. :func:`committed` lists the output folders the
run has already written in full (:class:`vacfix.io.outdir.OutputDir` records
them), for the interruption message.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any


class Terminated(BaseException):
    """Raised inside the run when SIGTERM arrives, so cleanup runs."""


_received: list[int] = []
_active = [False]
_committed: list[Path] = []


_delivered: list[bool] = []
_generation = [0]
_inject_lock = threading.Lock()
"""Held while the watcher raises an interrupt in the main thread, and while a command's end stops it doing so."""
_critical = [0]
_UNSAFE: list[str] = []


def _unsafe_dirs() -> list[str]:
    """Where an interrupt must not be raised: vacfix's own modules (they call numba kernels), the
    threading machinery, numba, llvmlite."""
    if not _UNSAFE:
        import importlib.util

        _UNSAFE.append(os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep)
        import concurrent.futures
        import queue
        import threading

        # Thread bookkeeping: an exception raised inside Thread.start or a pool's queue can leave a
        # thread half-started and the run waiting for it for ever (measured: scipy's k-d query pool).
        for mod in (threading, queue):
            _UNSAFE.append(os.path.abspath(mod.__file__ or ""))
        _UNSAFE.append(os.path.dirname(os.path.abspath(concurrent.futures.__file__ or "")) + os.sep)
        for name in ("numba", "llvmlite"):
            try:
                spec = importlib.util.find_spec(name)
            except (ImportError, ValueError):
                spec = None
            for loc in (spec.submodule_search_locations or []) if spec is not None else []:
                _UNSAFE.append(os.path.abspath(loc) + os.sep)
    return _UNSAFE


def _safe(frame: FrameType | None) -> bool:
    """Whether an exception may be raised in the main thread where it now runs.

    Not in vacfix's own code (it checks at its own points), and not anywhere below numba, llvmlite
    or an import or a thread's start in the stack: an exception raised into numba's dispatcher or
    cache loading, or into the import machinery's locks, has crashed the process on the way out
    (SIGSEGV, measured: 1 in about 40 SIGTERMs in the first seconds of a run under load), and one
    raised inside Thread.start under scipy's k-d query left the run waiting for ever."""
    if _critical[0] != 0 or frame is None:
        return _critical[0] == 0
    if any(frame.f_code.co_filename.startswith(d) for d in _UNSAFE):
        return False
    below = _UNSAFE[1:]
    f: FrameType | None = frame
    while f is not None:
        name = f.f_code.co_filename
        if name.startswith("<frozen importlib") or any(name.startswith(d) for d in below):
            return False
        f = f.f_back
    return True


def _kind() -> type[BaseException]:
    return Terminated if _received and _received[0] == signal.SIGTERM else KeyboardInterrupt


def _on_signal(signum: int, frame: FrameType | None) -> None:
    """The Python-level handler (used where signals cannot be waited for in a thread): remember the
    signal; raise at once in other packages' code, else at the next check point."""
    _received.append(signum)
    if _safe(frame):
        _delivered.append(True)
        raise _kind()()


raise_on_sigterm = _on_signal
"""The SIGTERM handler (it unwinds the run like Ctrl-C does)."""


def _inject(main: int) -> None:
    """Raise the interrupt in the main thread as soon as it runs code where that is safe."""
    import ctypes
    import time as _time

    set_async = ctypes.pythonapi.PyThreadState_SetAsyncExc
    set_async.argtypes = [ctypes.c_ulong, ctypes.py_object]
    gen = _generation[0]
    while not _delivered and _generation[0] == gen:
        with _inject_lock:  # never after the command's end (restore() takes the lock to end it)
            if _generation[0] != gen:
                return
            frame = sys._current_frames().get(main)
            if frame is not None and _safe(frame):
                _delivered.append(True)
                set_async(main, _kind())
                return
        _time.sleep(0.02)


def _watch(gen: int, sigs: set[int], main: int) -> None:
    """Receive SIGINT/SIGTERM for the whole process (every thread has them blocked) and pass them on."""
    while True:
        try:
            info = signal.sigtimedwait(sigs, 0.1)
        except (OSError, ValueError):
            return
        if _generation[0] != gen:  # the command is over: hand the signal back to the main thread
            if info is not None:
                signal.pthread_kill(main, info.si_signo)
            return
        if info is None:
            continue
        if _delivered and _received:  # a second Ctrl-C while the first is being handled: quit now
            os.write(2, b"vacfix: interrupted again; quitting now\n")
            os._exit(143 if info.si_signo == signal.SIGTERM else 130)
        _received.append(info.si_signo)
        _inject(main)


def _clear_async() -> None:
    """Drop an interrupt queued for the main thread but not raised yet."""
    try:
        import ctypes
        import threading

        clear = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_ulong, ctypes.c_void_p)(("PyThreadState_SetAsyncExc", ctypes.pythonapi))
        ident = threading.main_thread().ident
        if ident is not None:
            clear(ident, None)
    except (AttributeError, OSError, ImportError):
        pass


def install_signal_handlers(keep_blocked: bool = False) -> Callable[[], None]:
    """SIGINT -> KeyboardInterrupt, SIGTERM -> Terminated, both remembered; returns a restore function.

    Where the system allows (POSIX), SIGINT and SIGTERM are blocked in every
    thread and received by one watcher thread (``sigtimedwait``), so no thread
    of a numba, OpenMP or BLAS pool is ever interrupted by them: an
    interrupted numba kernel crashes the process (SIGSEGV; measured on the
    2-module scan of the example: 4 of 24 Ctrl-Cs, none of 24 this way). The
    watcher raises the exception in the main thread (CPython's asynchronous
    exception, raised between bytecodes) once the main thread runs code other
    than vacfix's own or numba's; vacfix's code raises it at its next check
    point (every progress line, the commit, the end of the command). A second
    signal while the first is handled quits at once. A SIGINT that the process
    inherited as ignored (a background job) stays ignored. Outside the main
    thread nothing is installed.

    ``keep_blocked`` (the program, not a caller of ``main([...])``): the restore
    function leaves SIGINT and SIGTERM blocked, so a signal that comes after the
    command has finished (while the process exits) is discarded and the exit code
    is the command's, not a death by the signal.
    """
    import threading

    _received.clear()
    _committed.clear()
    _delivered.clear()
    _generation[0] += 1
    _unsafe_dirs()
    old: dict[int, Any] = {}
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    _active[0] = True
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        old[signal.SIGINT] = signal.signal(signal.SIGINT, _on_signal)
    old[signal.SIGTERM] = signal.signal(signal.SIGTERM, _on_signal)
    mask = None
    main = threading.main_thread().ident
    if hasattr(signal, "pthread_sigmask") and hasattr(signal, "sigtimedwait") and main is not None:
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, set(old))
        threading.Thread(target=_watch, args=(_generation[0], set(old), main), name="vacfix-signals", daemon=True).start()

    def restore() -> None:
        with _inject_lock:  # an interrupt the watcher is about to raise in the main thread is raised before this, or never
            _generation[0] += 1
        _active[0] = False
        if mask is not None and not keep_blocked:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if _received:
            _clear_async()
        for sig, handler in old.items():
            try:
                signal.signal(sig, handler)
            except (ValueError, TypeError):
                pass

    return restore


def interrupted() -> int | None:
    """The first SIGINT/SIGTERM received since the handlers were installed, if any."""
    return _received[0] if _received else None


def pending_interrupt() -> bool:
    """Whether a SIGINT/SIGTERM came during the command now running (False outside one: after a command's
    end, one it received is history, not a reason to stop a library call)."""
    return _active[0] and bool(_received)


def check_interrupted() -> None:
    """Raise KeyboardInterrupt or Terminated if a signal came, even if something swallowed it."""
    if _received:
        _delivered.append(True)
        raise _kind()()


def committed() -> list[Path]:
    """Output folders this run has already written in full (for the interruption message)."""
    return list(_committed)


def terminated_in(exc: BaseException | None, kind: type[BaseException] | None = None) -> bool:
    """Whether Terminated (or ``kind``) is this exception or in its chain (an import may wrap it)."""
    seen = 0
    kind = kind or Terminated
    while exc is not None and seen < 20:
        if isinstance(exc, kind):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False


@contextmanager
def _signals_blocked() -> Iterator[None]:
    """No interrupt is raised inside (a commit, a cleanup): it comes right after."""
    _critical[0] += 1
    mask = getattr(signal, "pthread_sigmask", None)
    old = mask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM}) if mask is not None else None
    try:
        yield
    finally:
        if mask is not None:
            mask(signal.SIG_SETMASK, old)
        _critical[0] -= 1
