"""Output folders: vacfix deletes only what it wrote, and the output path always names a whole folder.

**Ownership.** A folder vacfix writes holds a marker (:data:`MARKER`) and a
manifest (:data:`MANIFEST`): the list of every entry vacfix wrote into it.
vacfix replaces an existing folder only when its listing is exactly that
manifest (entries may be missing, none may be added). Anything else in it —
a note, a photo folder, a hidden file — and the run refuses before any work,
naming the extra entries; ``--force`` does not change that. ``--force`` only
overrides a missing marker, and only for a folder that holds nothing but
entries named like vacfix's outputs (:data:`VACFIX_NAMES`; also how folders
written before the manifest existed are judged). An empty folder is fine
without it. The root, the home folder, the working directory and every
folder above it, and any folder that holds one of the run's input files are
never replaced.

**Crash-safe replace.** Everything is written into ``.NAME.vacfix-tmp-XXXX``
beside the target; the manifest is written last; then the new folder and the
old one trade places in one atomic step, Linux's
``renameat2(RENAME_EXCHANGE)`` (called through ctypes), and the old one,
now under the temporary name, is deleted. A kill at any moment leaves the
output path naming a complete folder, old or new. Where the exchange is not
available (other systems, some network file systems) the fallback is two
renames, target -> ``.NAME.vacfix-old-XXXX`` then temporary -> target, with a
window of two system calls in which the output path does not exist; the next
run then finds the old folder and puts it back. A symbolic link given as the
output path is followed: the folder it points to is replaced and the link
kept.

**Lock.** A run holds ``.NAME.vacfix-lock`` beside the target (``flock``)
from its first check to its last write; a second run on the same output
refuses at once, naming the first one's process id. The lock file is removed
when the run ends (a killed run's lock file is released by the system and
removed by the next run).

**Stale temporaries.** Under the lock, a run removes the temporary and old
folders that killed runs left beside (and inside) its target — only folders
with vacfix's names that hold vacfix's marker or nothing.

**Updating in place.** ``vacfix report`` and ``vacfix simulate`` add files to
a plan's folder without replacing it (:meth:`OutputDir.stage` in ``"update"``
mode): the new files are written into a temporary folder inside it, the
manifest is extended first, then each file is renamed over its old version
(each rename atomic; a kill in between leaves some files new, some old, each
complete). An existing entry not in the manifest is never overwritten.

**Signals.** :func:`install_signal_handlers` makes SIGINT raise
KeyboardInterrupt and SIGTERM raise :class:`Terminated` and remembers that
they came, so a library that swallows the exception (some optional imports
catch ``BaseException``) cannot make the run carry on and commit: the commit
checks :func:`check_interrupted` with both signals blocked. Where raising at
once is unsafe (right after a numba kernel returns, see :func:`_on_signal`)
the exception comes at the next check point, or from a watchdog thread as
soon as the main thread is elsewhere.

Testing knobs: ``VACFIX_SWAP=rename`` forces the two-rename fallback, and
``VACFIX_TEST_CRASH_AT=<point>`` makes the process SIGKILL itself at a named
point of the commit (``staged``, ``exchanged``, ``between-renames``,
``update-manifest``, ``update-partial``).
"""

from __future__ import annotations

import errno
import json
import os
import re
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any, Literal

from vacfix.errors import OutputError

MARKER = ".vacfix-output"
"""File that marks a folder as written by vacfix."""
MANIFEST = ".vacfix-manifest"
"""JSON list of every entry vacfix wrote into the folder (folders end in '/')."""
TMP_TAG = ".vacfix-tmp-"
OLD_TAG = ".vacfix-old-"
LOCK_TAG = ".vacfix-lock"

VACFIX_NAMES = re.compile(
    r"^(?:plan\.json|candidates\.json|stages\.ply|stages\.npz|table1\.(?:csv|md|tex)|report\.html|sim\.(?:json|md)"
    r"|scene\.xml|scene\.part\.stl|cell_sheet\.(?:pdf|png|csv)|fig_[A-Za-z0-9_.-]+\.(?:png|pdf)"
    r"|frames_screw[^/]*/|frames_screw[^/]*/frame_[0-9]+\.png)$"
)
"""Entries vacfix writes into an output folder (for folders without a manifest)."""

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_SHOWN = 5


# --- signals ----------------------------------------------------------------------------


class Terminated(BaseException):
    """Raised inside the run when SIGTERM arrives, so cleanup runs."""


_received: list[int] = []
_committed: list[Path] = []


_delivered: list[bool] = []
_generation = [0]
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
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        old[signal.SIGINT] = signal.signal(signal.SIGINT, _on_signal)
    old[signal.SIGTERM] = signal.signal(signal.SIGTERM, _on_signal)
    mask = None
    main = threading.main_thread().ident
    if hasattr(signal, "pthread_sigmask") and hasattr(signal, "sigtimedwait") and main is not None:
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, set(old))
        threading.Thread(target=_watch, args=(_generation[0], set(old), main), name="vacfix-signals", daemon=True).start()

    def restore() -> None:
        _generation[0] += 1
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


def _crash_point(name: str) -> None:
    if os.environ.get("VACFIX_TEST_CRASH_AT") == name:
        os.kill(os.getpid(), signal.SIGKILL)


# --- listing and ownership ---------------------------------------------------------------


def listing(folder: Path, known: set[str] | None = None, limit: int | None = None, skip: Iterable[str] = ()) -> list[str]:
    """Entries under ``folder`` as relative paths (folders end in '/'), without the marker and manifest.

    Symbolic links are entries, never followed. With ``known``, a folder not
    in it is listed but not entered (everything in it is unknown too), and
    the walk stops after ``limit`` unknown entries. Top-level names in
    ``skip`` are left out altogether.
    """
    out: list[str] = []
    unknown = 0
    skipped = set(skip)
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        rel = os.path.relpath(dirpath, folder)
        prefix = "" if rel == "." else rel.replace(os.sep, "/") + "/"
        keep = []
        for d in sorted(dirnames):
            if prefix == "" and d in skipped:
                continue
            full = os.path.join(dirpath, d)
            name = prefix + d + ("" if os.path.islink(full) else "/")
            out.append(name)
            if known is not None and name not in known:
                unknown += 1
            elif not os.path.islink(full):
                keep.append(d)
        dirnames[:] = keep
        for f in sorted(filenames):
            name = prefix + f
            if prefix == "" and f in (MARKER, MANIFEST):
                continue
            out.append(name)
            if known is not None and name not in known:
                unknown += 1
        if limit is not None and unknown >= limit:
            break
    return out


def read_manifest(folder: Path) -> set[str] | None:
    """The entries vacfix wrote into ``folder``, or None without a (readable) manifest."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    entries = data.get("entries") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
        return None
    return set(entries)


def write_manifest(folder: Path, entries: Iterable[str]) -> None:
    """Write the manifest atomically (a temporary file, then a rename)."""
    from vacfix import __version__

    tmp = folder / (MANIFEST + ".new")
    tmp.write_text(json.dumps({"written_by": f"vacfix {__version__}", "entries": sorted(set(entries))}, indent=0) + "\n",
                   encoding="utf-8")
    os.replace(tmp, folder / MANIFEST)


def _is_stale_temp(path: Path) -> bool:
    """A temporary folder a run left: vacfix's name, and vacfix's marker or nothing inside."""
    try:
        return path.is_dir() and not path.is_symlink() and ((path / MARKER).is_file() or not any(path.iterdir()))
    except OSError:
        return False


def remove_folder(path: Path) -> None:
    """Delete a folder vacfix owns, its marker last: a kill half-way leaves it recognisable as stale."""
    try:
        entries = list(os.scandir(path))
    except OSError:
        return
    for e in entries:
        if e.name == MARKER:
            continue
        try:
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path, ignore_errors=True)
            else:
                os.unlink(e.path)
        except OSError:
            pass
    try:
        os.unlink(path / MARKER)
    except OSError:
        pass
    try:
        os.rmdir(path)
    except OSError:
        pass


def _inner_temps(folder: Path) -> list[Path]:
    try:
        return [p for p in folder.iterdir() if p.name.startswith(TMP_TAG) and _is_stale_temp(p)]
    except OSError:
        return []


def _owned(folder: Path) -> tuple[set[str] | None, bool]:
    """(manifest entries or None, whether the marker is there)."""
    return read_manifest(folder), (folder / MARKER).is_file()


def foreign_entries(folder: Path, limit: int = _SHOWN + 1) -> tuple[list[str], bool]:
    """Entries of ``folder`` that vacfix did not write (up to ``limit``), and whether it has vacfix's marker.

    With a manifest, foreign means not in it; without one, not named like
    vacfix's outputs (:data:`VACFIX_NAMES`). vacfix's own stale temporary
    folders are not counted.
    """
    manifest, marked = _owned(folder)
    temps = {p.name for p in _inner_temps(folder)}
    if manifest is not None and marked:
        names = [n for n in listing(folder, manifest, limit, skip=temps) if n not in manifest]
    else:
        names = []
        for n in listing(folder, skip=temps):
            if not VACFIX_NAMES.match(n):
                names.append(n)
                if len(names) >= limit:
                    break
    return names[:limit], marked


def _names(entries: list[str]) -> str:
    shown = ", ".join(f"'{e}'" for e in entries[:_SHOWN])
    return shown + (" and more" if len(entries) > _SHOWN else "")


def _within(inner: Path, outer: Path) -> bool:
    return inner == outer or outer in inner.parents


def protected_reason(target: Path, inputs: Iterable[str | Path] = ()) -> str | None:
    """Why ``target`` (a resolved path) must never be replaced, or None."""
    if target == Path(target.anchor):
        return "is the root folder"
    try:
        home = Path(os.path.realpath(Path.home()))
    except (RuntimeError, KeyError):
        home = None
    if home is not None and target == home:
        return "is your home folder"
    try:
        cwd = Path(os.path.realpath(os.getcwd()))
    except OSError:
        cwd = None
    if cwd is not None and _within(cwd, target):
        return "is the working directory" if cwd == target else "is a folder above the working directory"
    for p in inputs:
        rp = Path(os.path.realpath(p))
        if rp != target and _within(rp, target):
            return f"holds the input file '{p}'"
    return None


# --- the exchange ---------------------------------------------------------------------------


def _renameat2() -> Any:
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths atomically; False where the system cannot (then nothing happened)."""
    if os.environ.get("VACFIX_SWAP") == "rename":
        return False
    fn = _renameat2()
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    import ctypes

    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _umask_mode() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o777 & ~mask


# --- errors ------------------------------------------------------------------------------------

_WRITE_ERRNOS = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is used up", errno.EFBIG: "the file is too large",
                 errno.EROFS: "the file system is read-only", errno.EACCES: "permission denied", errno.EPERM: "permission denied",
                 errno.EIO: "an input/output error"}


def _newest_file(folder: Path) -> str:
    """The file written last in ``folder`` (the one a write error without a file name was writing)."""
    best, when = str(folder), -1
    for dirpath, _, filenames in os.walk(folder):
        for f in filenames:
            try:
                t = os.stat(os.path.join(dirpath, f)).st_mtime_ns
            except OSError:
                continue
            if t > when and f != MARKER:
                best, when = os.path.join(dirpath, f), t
    return best


def write_error(exc: OSError, tmp: Path | None, target: Path, flag: str = "--out") -> OutputError:
    """An OutputError naming the path (as it would be in ``target``) and the reason."""
    name = str(exc.filename) if exc.filename else (_newest_file(tmp) if tmp is not None else str(target))
    if tmp is not None and name.startswith(str(tmp)):
        name = str(target) + name[len(str(tmp)):]
    reason = _WRITE_ERRNOS.get(exc.errno or 0, exc.strerror or str(exc))
    return OutputError(f"cannot write '{name}': {reason} ({exc.strerror}): free some space, fix the permissions, or "
                       f"choose another {flag}; nothing was replaced")


# --- the output folder ---------------------------------------------------------------------------


class OutputDir:
    """One output folder of one run: checks, lock, staging and the commit.

    ``mode="replace"`` (plan, candidates, demo): the folder is written anew
    and replaces the old one whole. ``mode="update"`` (report, simulate into
    a plan's folder): files are added to the existing vacfix folder.

    Use::

        with OutputDir(out, force=..., inputs=[mesh, screws]) as od:   # checks and lock, before any work
            ...                                                          # the work
            with od.stage() as tmp:                                      # write into tmp
                (tmp / "plan.json").write_text(...)
    """

    def __init__(self, target: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = (),
                 mode: Literal["replace", "update"] = "replace", flag: str = "--out", suggest: str = "vacfix-out") -> None:
        self.given = Path(target)
        self.force = force
        self.inputs = [Path(p) for p in inputs]
        self.mode = mode
        self.flag = flag
        self.suggest = suggest
        if os.path.islink(self.given) and not os.path.exists(self.given):
            raise OutputError(f"{flag} '{self.given}' is a symbolic link to '{os.readlink(self.given)}', which does not exist: "
                              f"create that folder, or choose another {flag}")
        self.path = Path(os.path.realpath(self.given))
        self.parent = self.path.parent
        self._lock_fd: int | None = None
        self._lock_path = self.parent / f".{self.path.name}{LOCK_TAG}"
        self._created: list[Path] = []
        self.check()

    # checks -----------------------------------------------------------------

    def check(self) -> None:
        """Refuse (OutputError) if this folder must not, or cannot, be written."""
        t, g, flag = self.path, self.given, self.flag
        if self.mode == "replace":
            why = protected_reason(t, self.inputs)
            if why is not None:
                raise OutputError(f"{flag} '{g}' {why}: vacfix replaces its output folder whole, so it never writes "
                                  f"there (--force does not change this): give a folder of its own, e.g. {flag} {self.suggest}")
        if os.path.lexists(t) and not t.is_dir():
            raise OutputError(f"output path '{g}' exists and is a file: choose a folder name with {flag}")
        if self.mode == "update":
            if not t.is_dir():
                raise OutputError(f"'{g}' is not a folder: give {flag} a folder")
            if not (t / MARKER).is_file():
                raise OutputError(f"'{g}' was not written by vacfix (it has no {MARKER} marker), so vacfix adds nothing "
                                  f"to it: pass {flag} NEW_FOLDER to write there instead")
            return
        if t.is_dir():
            extra, marked = foreign_entries(t)
            if extra:
                raise OutputError(
                    f"output folder '{g}' holds {_names(extra)}, which vacfix did not write: vacfix replaces its output "
                    f"folder whole, so it leaves this one alone (--force does not change this): move those away, or "
                    f"choose another {flag}" if marked else
                    f"output folder '{g}' was not written by vacfix: it holds {_names(extra)}; vacfix replaces its output "
                    f"folder whole, so it leaves this one alone (--force does not change this): choose another {flag}"
                )
            if not marked and not self.force and listing(t, skip=[p.name for p in _inner_temps(t)]):
                raise OutputError(f"output folder '{g}' has no vacfix marker, though it holds only files named like "
                                  f"vacfix's: pass --force to replace it whole, or choose another {flag}")
        ancestor = t.parent
        while not ancestor.exists():
            ancestor = ancestor.parent
        if not ancestor.is_dir() or not os.access(ancestor, os.W_OK):
            raise OutputError(f"cannot create the output folder in '{g.parent}': '{ancestor}' is not a writable folder; "
                              f"choose a writable {flag}")

    # lock -------------------------------------------------------------------

    def __enter__(self) -> OutputDir:
        try:
            self._make_parents()
            self._lock()
        except BaseException:
            self._remove_created()
            raise
        try:
            self._recover()
            self.check()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self._unlock()
        if self.path not in _committed:
            self._remove_created()

    def _make_parents(self) -> None:
        missing = []
        p = self.parent
        while not p.exists():
            missing.append(p)
            p = p.parent
        for d in reversed(missing):
            try:
                d.mkdir()
            except FileExistsError:
                continue
            except OSError as exc:
                raise OutputError(f"cannot create the output folder in '{self.given.parent}': {exc.strerror}: "
                                  f"choose a writable {self.flag}") from None
            self._created.append(d)

    def _remove_created(self) -> None:
        for d in reversed(self._created):
            try:
                d.rmdir()
            except OSError:
                break
        self._created.clear()

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # no flock: an exclusive create, best effort
            try:
                self._lock_fd = os.open(self._lock_path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                raise OutputError(f"another vacfix run is writing '{self.given}' (lock file '{self._lock_path}'): wait for it, "
                                  "or delete the lock file if no run is active") from None
            except OSError as exc:
                raise OutputError(f"cannot lock '{self._lock_path}': {exc.strerror}: choose a writable {self.flag}") from None
            os.write(self._lock_fd, f"{os.getpid()}\n".encode())
            return
        while True:
            try:
                fd = os.open(self._lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise OutputError(f"cannot create the output folder in '{self.parent}': cannot lock it ({exc.strerror}): "
                                  f"choose a writable {self.flag}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                pid = os.read(fd, 32).decode(errors="replace").strip()
                os.close(fd)
                raise OutputError(f"another vacfix run{' (process ' + pid + ')' if pid else ''} is writing '{self.given}' "
                                  f"right now: wait for it to finish, or choose another {self.flag}") from None
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self._lock_path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the previous holder removed it after we opened it: take the new one
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._lock_fd = fd

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        try:
            os.unlink(self._lock_path)
        except OSError:
            pass
        os.close(self._lock_fd)
        self._lock_fd = None

    def _recover(self) -> None:
        """Put back a folder a killed fallback swap left aside; remove stale temporaries."""
        prefix = f".{self.path.name}"
        try:
            beside = [p for p in self.parent.iterdir() if p.name.startswith((prefix + TMP_TAG, prefix + OLD_TAG))]
        except OSError:
            beside = []
        stale = [p for p in beside if _is_stale_temp(p)]
        if not os.path.lexists(self.path):
            olds = sorted((p for p in stale if OLD_TAG in p.name and (p / MARKER).is_file()), key=lambda p: p.stat().st_mtime)
            if olds:
                os.rename(olds[-1], self.path)
                stale.remove(olds[-1])
        if self.path.is_dir() and (self.path / MARKER).is_file():
            stale += _inner_temps(self.path)
        for p in stale:
            remove_folder(p)

    # staging and commit -------------------------------------------------------

    @contextmanager
    def stage(self) -> Iterator[Path]:
        """Yield a temporary folder to write into; on success it becomes (or joins) the output.

        Raises:
            OutputError: the folder cannot be written (disk full, permissions),
                or the target changed hands during the run; nothing is replaced.
        """
        if self._lock_fd is None:
            raise RuntimeError("OutputDir.stage() outside its with-block")
        where = self.path if self.mode == "update" else self.parent
        prefix = TMP_TAG if self.mode == "update" else f".{self.path.name}{TMP_TAG}"
        try:
            tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=where))
            (tmp / MARKER).write_text("written by vacfix; it replaces this folder only while it holds nothing but "
                                      "what vacfix wrote (listed in .vacfix-manifest)\n", encoding="utf-8")
        except OSError as exc:
            raise write_error(exc, None, self.path, self.flag) from None
        own_term = None
        if signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
            try:
                own_term = signal.signal(signal.SIGTERM, _on_signal)
            except ValueError:
                own_term = None
        try:
            try:
                yield tmp
                check_interrupted()
                if self.mode == "update":
                    self._merge(tmp)
                else:
                    self._replace(tmp)
            except OSError as exc:
                if exc.errno in _WRITE_ERRNOS or any(str(f or "").startswith(str(tmp)) for f in (exc.filename, exc.filename2)):
                    raise write_error(exc, tmp, self.path, self.flag) from None
                raise
        except BaseException:
            with _signals_blocked():
                remove_folder(tmp)
            raise
        finally:
            if own_term is not None:
                signal.signal(signal.SIGTERM, own_term)

    def _replace(self, tmp: Path) -> None:
        write_manifest(tmp, listing(tmp))
        os.chmod(tmp, _umask_mode())
        with _signals_blocked():
            check_interrupted()
            self.check()  # a file added to the target during the run still stops the swap
            _crash_point("staged")
            if os.path.lexists(self.path):
                if not (self.path / MARKER).exists():
                    # An empty or --force'd folder: marked, so that a kill while it is deleted leaves known remains.
                    (self.path / MARKER).write_text("replaced by vacfix\n", encoding="utf-8")
                if exchange(tmp, self.path):
                    _committed.append(self.path)
                    _crash_point("exchanged")
                    remove_folder(tmp)
                    return
                old = Path(tempfile.mkdtemp(prefix=f".{self.path.name}{OLD_TAG}", dir=self.parent))
                old.rmdir()
                os.rename(self.path, old)
                _crash_point("between-renames")
                try:
                    os.rename(tmp, self.path)
                except OSError:
                    os.rename(old, self.path)
                    raise
                _committed.append(self.path)
                remove_folder(old)
            else:
                os.rename(tmp, self.path)
                _committed.append(self.path)

    def _merge(self, tmp: Path) -> None:
        manifest, _ = _owned(self.path)
        if manifest is None:  # a folder from before the manifest: its vacfix-named entries are vacfix's
            manifest = {n for n in listing(self.path, skip=[tmp.name]) if VACFIX_NAMES.match(n)}
        new = [p for p in sorted(tmp.iterdir()) if p.name != MARKER]
        clash = [p.name + ("/" if p.is_dir() else "") for p in new
                 if os.path.lexists(self.path / p.name) and not ({p.name, p.name + "/"} & manifest)]
        if clash:
            raise OutputError(f"'{self.given}' already holds {_names(clash)}, which vacfix did not write: move "
                              f"{'it' if len(clash) == 1 else 'them'} away, or pass {self.flag} NEW_FOLDER")
        added = {n for n in listing(tmp) if n != MARKER}
        with _signals_blocked():
            check_interrupted()
            write_manifest(self.path, manifest | added)
            _crash_point("update-manifest")
            for k, src in enumerate(new):
                dest = self.path / src.name
                if src.is_dir():
                    if dest.is_dir() and not dest.is_symlink():
                        if not exchange(src, dest):
                            aside = tmp / (".old-" + src.name)
                            os.rename(dest, aside)
                            os.rename(src, dest)
                    else:
                        if os.path.lexists(dest):
                            os.unlink(dest)
                        os.rename(src, dest)
                else:
                    if dest.is_dir() and not dest.is_symlink():
                        shutil.rmtree(dest)
                    os.replace(src, dest)
                if k == 0:
                    _crash_point("update-partial")
            _committed.append(self.path)
            remove_folder(tmp)


# --- the previous interface --------------------------------------------------------------------


def preflight(target: str | Path, force: bool = False, inputs: Iterable[str | Path] = ()) -> None:
    """Fail early (before any work) if the output folder cannot be replaced (no lock is taken).

    Raises:
        OutputError: naming the reason and the fix.
    """
    OutputDir(target, force=force, inputs=inputs)


@contextmanager
def atomic_output_dir(target: str | Path, force: bool = False, inputs: Iterable[str | Path] = ()) -> Iterator[Path]:
    """Yield a temporary folder; on success it replaces ``target`` (see :class:`OutputDir`).

    Raises:
        OutputError: the target cannot be written or holds someone else's files.
    """
    with OutputDir(target, force=force, inputs=inputs) as od, od.stage() as tmp:
        yield tmp
