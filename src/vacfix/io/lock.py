"""The lock beside an output folder: ``.NAME.vacfix-lock``, held with ``flock`` for a whole run.

A second run on the same output refuses at once, naming the first one's
process id. The holder removes the lock file when it ends; a killed run's
lock is released by the system, and the next run takes the file over.
Without ``flock`` (other systems) the lock is an exclusive create, best
effort.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from vacfix.errors import OutputError


def acquire_lock(lock_path: Path, given: Path, parent: Path, flag: str) -> int:
    """Take the lock at ``lock_path`` and write this process's id into it; return its file descriptor.

    Args:
        lock_path: the lock file beside the output folder.
        given: the output path as the user gave it (for the messages).
        parent: the folder that holds the output folder (for the messages).
        flag: the option that named the output (for the messages).

    Raises:
        OutputError: another run holds the lock, or the lock file cannot be created.
    """
    try:
        import fcntl  # noqa: F401  (only whether it exists)
    except ImportError:  # no flock: an exclusive create, best effort
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            raise OutputError(f"another vacfix run is writing '{given}' (lock file '{lock_path}'): wait for it, "
                              "or delete the lock file if no run is active") from None
        except OSError as exc:
            raise OutputError(f"cannot lock '{lock_path}': {exc.strerror}: choose a writable {flag}") from None
        os.write(fd, f"{os.getpid()}\n".encode())
        return fd
    return flock_file(
        lock_path,
        cannot=lambda exc: (f"cannot create the output folder in '{parent}': cannot lock it ({exc.strerror}): "
                            f"choose a writable {flag}"),
        busy=lambda pid: (f"another vacfix run{' (process ' + pid + ')' if pid else ''} is writing '{given}' "
                          f"right now: wait for it to finish, or choose another {flag}"),
    )


def flock_file(path: Path, cannot: Callable[[OSError], str], busy: Callable[[str], str]) -> int:
    """Hold an exclusive ``flock`` on the file at path (created if needed) and write this process's id
    into it; return its file descriptor.

    If the previous holder removed the file between our open and our lock, the new file is taken
    instead. ``cannot(exc)`` words the error when the file cannot be opened, ``busy(pid)`` when
    another process holds it.

    Raises:
        OutputError: with one of those two messages.
    """
    import fcntl

    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(cannot(exc)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            pid = os.read(fd, 32).decode(errors="replace").strip()
            os.close(fd)
            raise OutputError(busy(pid)) from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the previous holder removed it after we opened it: take the new one
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return fd


def release_lock(fd: int, lock_path: Path) -> None:
    """Remove the lock file, then close ``fd`` (which releases the lock)."""
    try:
        os.unlink(lock_path)
    except OSError:
        pass
    os.close(fd)
