"""Atomic output folders: build under a temporary name, then rename into place.

A run writes everything into ``.<name>.vacfix-tmp-XXXX`` beside the target
folder and renames it to the target only when every file is written. An
existing target is replaced whole, and only if vacfix wrote it (it holds the
marker file) or the user passed ``force``; it is never half-overwritten.
If the run fails or is interrupted, the temporary folder is removed and the
previous target is untouched.
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

from vacfix.errors import OutputError

MARKER = ".vacfix-output"
"""File that marks a folder as written by vacfix (safe to replace)."""


class Terminated(BaseException):
    """Raised inside the run when SIGTERM arrives, so cleanup runs."""


def raise_on_sigterm(signum: int, frame: FrameType | None) -> None:
    """A SIGTERM handler that unwinds the run like Ctrl-C does."""
    raise Terminated()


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


def _check_target(target: Path, force: bool) -> None:
    if target.exists() and not target.is_dir():
        raise OutputError(f"output path '{target}' exists and is a file: choose a folder name with --out")
    if target.is_dir() and any(target.iterdir()) and not (target / MARKER).exists() and not force:
        raise OutputError(
            f"output folder '{target}' exists and was not written by vacfix: "
            "choose another --out, or pass --force to replace it whole"
        )


def preflight(target: str | Path, force: bool = False) -> None:
    """Fail early (before any work) if the output folder cannot be written.

    Raises:
        OutputError: the target holds someone else's files, or a parent is not a folder.
    """
    target = Path(target).absolute()
    _check_target(target, force)
    parent = target.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise OutputError(f"cannot create the output folder in '{target.parent}': '{parent}' is not a writable folder; choose a writable --out")


@contextmanager
def atomic_output_dir(target: str | Path, force: bool = False) -> Iterator[Path]:
    """Yield a temporary folder; on success it replaces ``target`` atomically.

    Raises:
        OutputError: the target cannot be written or holds someone else's files.
    """
    target = Path(target).absolute()
    _check_target(target, force)
    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.vacfix-tmp-", dir=parent))
    except OSError as exc:
        raise OutputError(f"cannot create the output folder in '{parent}': {exc.strerror}: choose a writable --out") from None

    old_term = None
    if signal.getsignal(signal.SIGTERM) is not raise_on_sigterm:
        try:
            old_term = signal.signal(signal.SIGTERM, raise_on_sigterm)
        except ValueError:  # not in the main thread
            old_term = None
    try:
        (tmp / MARKER).write_text("written by vacfix; this folder is replaced whole on the next run\n")
        yield tmp
        _replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


def _replace(tmp: Path, target: Path) -> None:
    """Move tmp to target; an existing target is moved aside first, then deleted."""
    os.chmod(tmp, 0o755)
    if target.exists():
        backup = Path(tempfile.mkdtemp(prefix=f".{target.name}.vacfix-old-", dir=target.parent))
        backup.rmdir()
        os.replace(target, backup)
        try:
            os.replace(tmp, target)
        except OSError:
            os.replace(backup, target)
            raise
        shutil.rmtree(backup, ignore_errors=True)
    else:
        os.replace(tmp, target)
