"""One switch for compiled kernels: numba when available, plain Python otherwise.

Every compiled function in vacfix is written once, in the subset of Python
that numba compiles. ``jit`` compiles it (cached on disk, no ``parallel``);
with ``VACFIX_NO_NUMBA=1`` or without numba the very same function runs as
plain Python, which is slow but gives identical results.

numba's disk cache checks only the source file of the function it compiled,
not the files of the functions that one calls: after an edit of
``search/bounds.py`` alone (a ``git pull`` into an editable install), the
cached kernels of ``search/kernels.py`` would run the old bounds. So the cache
is tied to a fingerprint of every vacfix source file (path, size, mtime):
when it changes, vacfix's cached kernels are removed before anything loads
them, and compile afresh on first use.
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

_njit: Any
try:  # pragma: no cover - depends on the environment
    if os.environ.get("VACFIX_NO_NUMBA"):
        raise ImportError("disabled by VACFIX_NO_NUMBA")
    from numba import njit as _njit

    AVAILABLE = True
except ImportError:  # pragma: no cover
    _njit = None
    AVAILABLE = False


FINGERPRINT = "vacfix-jit-sources.txt"
"""The file in the package's top ``__pycache__`` holding the sources' fingerprint of the cached kernels."""


def sources_fingerprint(root: Path) -> str:
    """A hash of every .py file's relative path, size and modification time under root."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(root).as_posix()}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def refresh_cache(root: Path) -> bool:
    """Remove vacfix's cached kernels under root if its sources changed since they were cached.

    Returns True when it removed them (or found none to keep). Does nothing where the package
    folder cannot be written (an install numba caches elsewhere, whose files a reinstall renews).
    """
    cache = root / "__pycache__"
    stamp = cache / FINGERPRINT
    try:
        now = sources_fingerprint(root)
        if stamp.is_file() and stamp.read_text(encoding="utf-8").strip() == now:
            return False
        for pattern in ("*.nbi", "*.nbc"):
            for old in root.rglob(f"__pycache__/{pattern}"):
                old.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{FINGERPRINT}.{os.getpid()}")
        tmp.write_text(now + "\n", encoding="utf-8")
        os.replace(tmp, stamp)
        return True
    except OSError:  # read-only install, or a race with another process doing the same: harmless
        return False


if _njit is not None:  # pragma: no cover - depends on the environment
    refresh_cache(Path(__file__).resolve().parent)


_now = time.perf_counter


class _CompileClock:
    """Seconds this process has spent compiling kernels (numba's compile events, outermost only)."""

    def __init__(self) -> None:
        self.total = 0.0
        self._depth = 0
        self._t0 = 0.0

    def on_start(self, event: Any) -> None:
        if self._depth == 0:
            self._t0 = _now()
        self._depth += 1

    def on_end(self, event: Any) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.total += _now() - self._t0


_clock = _CompileClock()
if _njit is not None:  # pragma: no cover - depends on the environment
    from numba.core import event as _event

    class _Listener(_event.Listener):  # type: ignore[misc]
        def on_start(self, event: Any) -> None:
            _clock.on_start(event)

        def on_end(self, event: Any) -> None:
            _clock.on_end(event)

    _event.register("numba:compile", _Listener())


def waited_for_compile(seconds: float) -> None:
    """Count seconds lost to another process compiling kernels (vacfix._warmup) as compiling: waiting for
    it, or running the search's heaps in turn while it holds the other core."""
    _clock.total += seconds


def compile_seconds() -> float:
    """Seconds spent compiling kernels (or waiting for them) in this process so far (0 without numba)."""
    return _clock.total + (_now() - _clock._t0 if _clock._depth else 0.0)


def work_clock() -> float:
    """A clock (s) that stands still while numba compiles: time limits measure the work, not the
    first run's compilation, so a first run is given the same search time as any other."""
    return _now() - compile_seconds()


def jit(func: F) -> F:
    """Compile ``func`` with numba (nopython, cached) if available.

    Called from another kernel with a constant argument (``tipping(..., True, bar)``, an offset
    ``at=6``), numba would compile a copy specialised to that literal value, one per value: about
    3 s of a first run's compiling (measured on the demo). The kernels take such arguments as plain values instead (an int,
    a bool), so each is compiled once for every caller."""
    if _njit is None:
        return func
    return cast(F, _plain_calls(_njit(cache=True, nogil=True)(func)))


def jit_inline(func: F) -> F:
    """As :func:`jit`, for a kernel called only from other kernels: its body is inlined into each
    caller (numba's ``inline="always"``) instead of being compiled as a library of its own, which
    every caller would link and optimise again (measured: 66.6 s -> 44.6 s to compile the search's
    kernels on one core, with the exact judge, the group bound and the leaves' loop inlined)."""
    if _njit is None:
        return func
    return cast(F, _plain_calls(_njit(cache=True, nogil=True, inline="always")(func)))


def jit_internal(func: F) -> F:
    """As :func:`jit`, for a kernel that only other kernels call by name (never through a pointer): it is
    built without numba's Python and C wrappers. The Python wrapper of a kernel that takes the search's
    Problem (42 arrays) unboxes each of them: about 0.6 s of compiling for a trivial kernel, 0.09 s
    without (measured). Python cannot call such a kernel (it raises TypeError; numba's own dispatcher
    would crash the interpreter); :func:`compile_for` compiles it for the types of a call."""
    if _njit is None:
        return func
    return cast(F, _plain_calls(_internal_dispatcher(func)))


def _internal_dispatcher(func: Callable[..., Any]) -> Any:
    try:
        from numba.core.registry import CPUDispatcher
    except ImportError:  # pragma: no cover - another numba: keep the wrappers
        return _njit(cache=True, nogil=True)(func)

    class InternalDispatcher(CPUDispatcher):  # type: ignore[misc, valid-type]
        def __call__(self, *args: Any, **kwargs: Any) -> Any:
            raise TypeError(f"{self.py_func.__qualname__} is a kernel that only other kernels call (vacfix._jit.jit_internal)")

    disp = InternalDispatcher(py_func=func, locals={}, targetoptions={"nopython": True, "nogil": True, "no_cpython_wrapper": True,
                                                                      "no_cfunc_wrapper": True})
    disp.enable_caching()
    return disp


def compile_for(kernel: Callable[..., Any], *args: Any) -> None:
    """Compile (or load from the cache) a kernel for these arguments' types, as a call would, without
    calling it: the way to prepare a :func:`jit_internal` kernel, which Python cannot call. Without
    numba, nothing."""
    if _njit is None:
        return
    from numba import typeof

    cast(Any, kernel).compile(tuple(typeof(a) for a in args))


class CallingKernel:
    """A kernel made by :func:`jit_calling`: call it as the function; :meth:`prepare` compiles it only."""

    def __init__(self, func: Callable[..., Any], signature: Callable[..., Any]) -> None:
        import threading

        self.func = func
        self.signature = signature
        self.__doc__ = func.__doc__
        self._compiled: dict[tuple[Any, ...], list[Any]] = {}  # types -> [kernel, the callees (ids) it has been called with]
        self._lock = threading.Lock()

    def prepare(self, *args: Any) -> Any:
        """The compiled kernel for these arguments' types (compiled, or loaded from the cache, now), not
        the kernels it calls."""
        return self._entry(args)[0] if _njit is not None else self.func

    def __call__(self, *args: Any) -> Any:
        if _njit is None:
            return self.func(*args)
        entry = self._entry(args)
        callees = tuple(id(a) for a in args if callable(a))
        if callees not in entry[1]:
            with self._lock:
                _load_callees(entry[0], args)
                entry[1].add(callees)
        return entry[0](*args)

    def _entry(self, args: tuple[Any, ...]) -> list[Any]:
        from numba import typeof, types

        key = tuple(typeof(a) for a in args if not callable(a))  # the kernels it calls are not part of the key
        entry = self._compiled.get(key)
        if entry is None:
            with self._lock:  # the search's two threads make their first call at once
                entry = self._compiled.get(key)
                if entry is None:
                    entry = self._compiled[key] = [_njit(self.signature(types, *key), cache=True, nogil=True, no_cfunc_wrapper=True)(self.func),
                                                    set()]  # called from Python, never through a pointer: no C wrapper
        return entry


def _load_callees(kernel: Any, args: tuple[Any, ...]) -> None:
    """Compile or load each kernel that ``kernel`` calls through a pointer as a call from Python would:
    by its argument types alone. Made into a function pointer first, numba would compile a called kernel
    under its signature with the return type, a key of its own in the disk cache: a second compile of a
    kernel that the cache (or the warm-up child) already holds under its argument types."""
    from numba import types

    (sig,) = kernel.signatures
    for arg, param in zip(args, kernel.overloads[sig].signature.args):
        if callable(arg) and isinstance(param, types.FunctionType) and hasattr(arg, "compile"):
            arg.compile(tuple(param.signature.args))


def jit_calling(func: Callable[..., Any], signature: Callable[..., Any]) -> CallingKernel:
    """As :func:`jit`, for a kernel whose last arguments are kernels it calls: it calls them through
    function pointers (numba's first-class functions) instead of linking their code into its own.

    numba links a called kernel's library into the caller and optimises the whole again, so a loop
    that calls the search's two largest kernels took 6-8 s to compile, and could start only once both
    were compiled (measured on the demo's first run). Calling through pointers, the loop compiles on
    its own in about 3 s (measured on the demo's first run), at any time.

    ``signature(types, *data_types)`` gives the numba signature for the types of the data arguments
    (all but the kernels; ``types`` is ``numba.types``); the kernel is compiled (cached on disk) once
    per such types. Without numba the function runs as plain Python."""
    return CallingKernel(func, signature)


def _plain_calls(dispatcher: Any) -> Any:
    """Type calls from other kernels with the arguments' plain types (numba's Literal[int](6) as int64)."""
    from numba.core import types

    resolve = getattr(dispatcher, "get_call_template", None)
    if resolve is None:  # pragma: no cover - another numba: keep its own behaviour
        return dispatcher

    def get_call_template(args: Any, kws: Any) -> Any:
        return resolve(tuple(types.unliteral(a) for a in args), {k: types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    return dispatcher
