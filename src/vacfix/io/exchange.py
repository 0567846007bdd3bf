"""The atomic exchange of two folders (Linux's ``renameat2(RENAME_EXCHANGE)``) and the commit's test knobs.

``VACFIX_SWAP=rename`` makes :func:`exchange` report that it cannot swap (so
the caller falls back to two renames), and ``VACFIX_TEST_CRASH_AT=<point>``
makes the process SIGKILL itself at a named point of the commit
(:func:`_crash_point`).
"""

from __future__ import annotations

import errno
import os
import signal
import sys
from pathlib import Path
from typing import Any

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _crash_point(name: str) -> None:
    if os.environ.get("VACFIX_TEST_CRASH_AT") == name:
        os.kill(os.getpid(), signal.SIGKILL)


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
