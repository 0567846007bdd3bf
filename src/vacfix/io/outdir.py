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

**Layout.** This module holds :class:`OutputDir` (the checks, staging and
the commit) and re-exports the pieces it is built from:
:mod:`vacfix.io.ownership` (names, marker, manifest, stale temporaries,
protected folders), :mod:`vacfix.io.exchange` (the atomic swap),
:mod:`vacfix.io.lock`, :mod:`vacfix.io.signals` and
:mod:`vacfix.io.write_errors`.

Testing knobs: ``VACFIX_SWAP=rename`` forces the two-rename fallback, and
``VACFIX_TEST_CRASH_AT=<point>`` makes the process SIGKILL itself at a named
point of the commit (``staged``, ``exchanged``, ``between-renames``,
``update-manifest``, ``update-partial``).
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Literal

from vacfix.errors import OutputError
from vacfix.io.exchange import _crash_point, _umask_mode, exchange
from vacfix.io.lock import acquire_lock, release_lock
from vacfix.io.ownership import (
    LOCK_TAG,
    MANIFEST,
    MARKER,
    OLD_TAG,
    TMP_TAG,
    VACFIX_NAMES,
    _inner_temps,
    _names,
    _owned,
    foreign_entries,
    listing,
    protected_reason,
    read_manifest,
    recover,
    remove_folder,
    write_manifest,
)
from vacfix.io.signals import (
    Terminated,
    _committed,
    _on_signal,
    _signals_blocked,
    check_interrupted,
    committed,
    install_signal_handlers,
    interrupted,
    raise_on_sigterm,
    terminated_in,
)
from vacfix.io.write_errors import _WRITE_ERRNOS, write_error

__all__ = [
    "LOCK_TAG", "MANIFEST", "MARKER", "OLD_TAG", "TMP_TAG", "VACFIX_NAMES",
    "OutputDir", "Terminated", "atomic_output_dir", "check_interrupted", "committed", "exchange", "foreign_entries",
    "install_signal_handlers", "interrupted", "listing", "preflight", "protected_reason", "raise_on_sigterm",
    "read_manifest", "remove_folder", "terminated_in", "write_error", "write_manifest",
]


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
        self._lock_fd = acquire_lock(self._lock_path, self.given, self.parent, self.flag)

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        release_lock(self._lock_fd, self._lock_path)
        self._lock_fd = None

    def _recover(self) -> None:
        """Put back a folder a killed fallback swap left aside; remove stale temporaries."""
        recover(self.path, self.parent)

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
