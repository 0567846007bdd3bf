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


class _Terminated(BaseException):
    """Raised inside the run when SIGTERM arrives, so cleanup runs."""


def _check_target(target: Path, force: bool) -> None:
    if target.exists() and not target.is_dir():
        raise OutputError(f"output path '{target}' exists and is a file: choose a folder name with --out")
    if target.is_dir() and any(target.iterdir()) and not (target / MARKER).exists() and not force:
        raise OutputError(
            f"output folder '{target}' exists and was not written by vacfix: "
            "choose another --out, or pass --force to replace it whole"
        )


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

    def on_term(signum: int, frame: FrameType | None) -> None:
        raise _Terminated()

    old_term = None
    try:
        old_term = signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not in the main thread
        old_term = None
    try:
        (tmp / MARKER).write_text("written by vacfix; this folder is replaced whole on the next run\n")
        yield tmp
        _replace(tmp, target)
    except _Terminated:
        shutil.rmtree(tmp, ignore_errors=True)
        raise SystemExit(143) from None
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
