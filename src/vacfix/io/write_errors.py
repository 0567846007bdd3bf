"""The OutputError a failed write reports: the file (as it would be named in the target) and the reason."""

from __future__ import annotations

import errno
import os
from pathlib import Path

from vacfix.errors import OutputError
from vacfix.io.ownership import MARKER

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
