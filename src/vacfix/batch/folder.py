"""The batch's output folder: its own files, the part folders in it, and nothing else.

Layout of ``DIR``::

    DIR/batch.json          the batch's state (and what makes DIR a batch folder)
    DIR/summary.csv         one row per part
    DIR/index.html          the same, with links to each part's report
    DIR/PART/               one plan folder per part (vacfix.io.outdir: marker, manifest, atomic swap),
    DIR/PART/part.json      ... with the part's inputs hash

The rules follow :mod:`vacfix.io.outdir`. ``DIR`` must be new, empty, or a batch folder
(``batch.json``) that holds nothing but the entries above (and vacfix's temporaries and locks);
anything else in it — a note, another folder, a part folder without vacfix's marker — and the
batch refuses before any work, naming the entries. ``--force`` adopts a folder without
``batch.json`` only when every entry in it is one of the above. The root, the home folder, the
working directory and the folders above it, and any folder that holds an input file are never
used. One batch at a time holds ``DIR/.vacfix-batch.lock`` (``flock``). ``batch.json``,
``summary.csv`` and ``index.html`` are written to a temporary name and renamed into place; a part
folder is committed by :class:`~vacfix.io.outdir.OutputDir`, so a kill at any moment leaves every
``DIR/PART`` complete (old or new) and the next run cleans up what the kill left.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from vacfix.batch.fingerprint import PART_FILE
from vacfix.errors import OutputError
from vacfix.io.lock import flock_file
from vacfix.io.outdir import LOCK_TAG, MARKER, OLD_TAG, TMP_TAG, OutputDir, protected_reason, write_error

STATE = "batch.json"
SUMMARY = "summary.csv"
INDEX = "index.html"
LOCK = ".vacfix-batch.lock"
STATE_SCHEMA = "vacfix.batch"
STATE_VERSION = 1
_OWN = (STATE, SUMMARY, INDEX)
_OWN_TEMP = re.compile(r"^\.(batch\.json|summary\.csv|index\.html)\.tmp-[A-Za-z0-9_]+$")
_PART_LITTER = re.compile(r"^\.(?P<part>.+?)(?:" + re.escape(TMP_TAG) + r".*|" + re.escape(OLD_TAG) + r".*|"
                          + re.escape(LOCK_TAG) + r")$")
_SHOWN = 5


def write_atomic(path: Path, text: str) -> None:
    """Write a text file under a temporary name beside it, flush it to disk, then rename it into place."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _names(entries: list[str]) -> str:
    shown = ", ".join(f"'{e}'" for e in entries[:_SHOWN])
    return shown + (" and more" if len(entries) > _SHOWN else "")


def read_state(folder: Path) -> dict[str, Any] | None:
    """batch.json's content, None if there is none.

    Raises:
        OutputError: there is a batch.json, but not vacfix's.
    """
    path = folder / STATE
    if not os.path.lexists(path):
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise OutputError(f"'{path}' is not a vacfix batch state file ({exc}): vacfix leaves it alone; move it away, "
                          "or choose another --out") from None
    if not isinstance(data, dict) or data.get("schema") != STATE_SCHEMA or not isinstance(data.get("parts"), dict):
        raise OutputError(f"'{path}' is not a vacfix batch state file (no schema '{STATE_SCHEMA}'): vacfix leaves it alone; "
                          "move it away, or choose another --out")
    return data


class BatchDir:
    """The batch's output folder for one run: checks, the lock, atomic writes and part commits.

    Use::

        with BatchDir(out, folders, inputs=...) as bd:    # checks and lock, before any work
            bd.commit_part(folder, files, inputs)          # a part's plan folder, atomically
            bd.write(SUMMARY, text)                        # the batch's own files, atomically
    """

    def __init__(self, out: str | Path, folders: Iterable[str], *, inputs: Iterable[str | Path] = (), force: bool = False,
                 flag: str = "--out") -> None:
        self.given = Path(out)
        self.path = Path(os.path.realpath(self.given))
        self.folders = list(folders)
        self.inputs = [Path(p) for p in inputs]
        self.force = force
        self.flag = flag
        self.state: dict[str, Any] = {}
        self._lock_fd: int | None = None
        self._created = False
        self.check()

    # checks ------------------------------------------------------------------------------

    def known_parts(self, state: dict[str, Any] | None) -> set[str]:
        """Part folders this batch folder may hold: the catalogue's and those an earlier run recorded."""
        return set(self.folders) | set((state or {}).get("parts", {}))

    def _ours(self, name: str, known: set[str]) -> bool:
        if name in _OWN or name == LOCK or _OWN_TEMP.match(name):
            return True
        m = _PART_LITTER.match(name)
        if m and m.group("part") in known:
            return True
        full = self.path / name
        return name in known and full.is_dir() and not full.is_symlink() and (full / MARKER).is_file()

    def check(self) -> None:
        """Refuse (OutputError) a folder the batch must not write."""
        g, flag = self.given, self.flag
        why = protected_reason(self.path, self.inputs)
        if why is not None:
            raise OutputError(f"{flag} '{g}' {why}: vacfix batch writes a folder of its own there, so it never uses this "
                              f"one (--force does not change this): give a new folder, e.g. {flag} batch-out")
        if os.path.lexists(self.path) and not self.path.is_dir():
            raise OutputError(f"output path '{g}' exists and is a file: choose a folder name with {flag}")
        if not self.path.is_dir():
            return
        state = read_state(self.path)
        try:
            entries = sorted(os.listdir(self.path))
        except OSError as exc:
            raise OutputError(f"cannot read the output folder '{g}': {exc.strerror}: choose another {flag}") from None
        known = self.known_parts(state)
        foreign = [e + ("/" if (self.path / e).is_dir() else "") for e in entries if not self._ours(e, known)]
        if foreign:
            unmarked = [e for e in foreign if e.rstrip("/") in known]
            hint = (f" ({_names(unmarked)} {'is' if len(unmarked) == 1 else 'are'} named like a part but not written by vacfix)"
                    if unmarked else "")
            raise OutputError(f"output folder '{g}' holds {_names(foreign)}, which vacfix did not write{hint}: vacfix batch "
                              f"keeps its folder to itself (--force does not change this): move those away, or choose "
                              f"another {flag}")
        if state is None and any(e != LOCK and not _OWN_TEMP.match(e) for e in entries) and not self.force:
            raise OutputError(f"output folder '{g}' has no {STATE}, though it holds only vacfix's part folders: pass --force "
                              f"to use it as this batch's folder, or choose another {flag}")

    # lock --------------------------------------------------------------------------------

    def __enter__(self) -> BatchDir:
        if not self.path.exists():
            try:
                self.path.mkdir(parents=True)
            except FileExistsError:
                pass
            except OSError as exc:
                raise OutputError(f"cannot create the output folder '{self.given}': {exc.strerror}: choose a writable "
                                  f"{self.flag}") from None
            self._created = True
        try:
            self._lock()
            self.check()
            self.state = read_state(self.path) or {"schema": STATE_SCHEMA, "schema_version": STATE_VERSION, "parts": {}}
            self._clean_own_temps()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        if self._lock_fd is not None:
            try:
                os.unlink(self.path / LOCK)
            except OSError:
                pass
            os.close(self._lock_fd)
            self._lock_fd = None
        if self._created:
            try:
                self.path.rmdir()  # only if the run wrote nothing there
            except OSError:
                pass

    def _lock(self) -> None:
        self._lock_fd = flock_file(
            self.path / LOCK,
            cannot=lambda exc: (f"cannot lock the output folder '{self.given}' ({exc.strerror}): choose a writable "
                                f"{self.flag}"),
            busy=lambda pid: (f"another vacfix batch{' (process ' + pid + ')' if pid else ''} is writing '{self.given}' "
                              f"right now: wait for it to finish, or choose another {self.flag}"),
        )

    def _clean_own_temps(self) -> None:
        for name in os.listdir(self.path):
            if _OWN_TEMP.match(name):
                try:
                    os.unlink(self.path / name)
                except OSError:
                    pass

    # writing -----------------------------------------------------------------------------

    def write(self, name: str, text: str) -> None:
        """One of the batch's own files, atomically."""
        if self._lock_fd is None:
            raise RuntimeError("BatchDir.write() outside its with-block")
        try:
            write_atomic(self.path / name, text)
        except OSError as exc:
            raise write_error(exc, None, self.path / name, self.flag) from None
        self._created = False

    def save_state(self) -> None:
        """batch.json, atomically."""
        self.write(STATE, json.dumps(self.state, indent=1, sort_keys=False, allow_nan=False, default=str) + "\n")

    def part_dir(self, folder: str, inputs: Iterable[str | Path] = ()) -> OutputDir:
        """The part folder's OutputDir (its checks run now: OutputError if it holds someone else's files)."""
        return OutputDir(self.path / folder, inputs=[*self.inputs, *inputs], flag=self.flag, suggest=str(self.given))

    def recover_part(self, folder: str, inputs: Iterable[str | Path] = ()) -> None:
        """Take the part folder's lock once: puts back a folder a killed commit left aside, removes stale temporaries.

        Raises:
            OutputError: the part folder holds files vacfix did not write.
        """
        with self.part_dir(folder, inputs):
            pass

    def has_litter(self, folder: str) -> bool:
        """Whether a killed run left temporaries or a lock of this part folder."""
        prefix = f".{folder}"
        return any(n.startswith(prefix) and _PART_LITTER.match(n) and _PART_LITTER.match(n).group("part") == folder  # type: ignore[union-attr]
                   for n in os.listdir(self.path))

    def commit_part(self, folder: str, files: Iterable[tuple[str, bytes]], record: dict[str, Any],
                    inputs: Iterable[str | Path] = ()) -> None:
        """Write a part's plan folder (the worker's files and part.json) and swap it into place atomically.

        Raises:
            OutputError: the part folder holds someone else's files, or cannot be written.
        """
        with self.part_dir(folder, inputs) as od, od.stage() as tmp:
            for rel, data in files:
                target = (tmp / rel).resolve()
                if tmp.resolve() not in target.parents:
                    raise OutputError(f"a worker sent the file name {rel!r} for part '{folder}', which leaves its folder")
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(data)
            (tmp / PART_FILE).write_text(json.dumps(record, indent=1, allow_nan=False, default=str) + "\n", encoding="utf-8")
        self._created = False
