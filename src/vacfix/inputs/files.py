"""Input files: regular files only, read with a size limit.

Every file vacfix reads on a user's behalf (screws, cup, plan.json, and the
mesh path before the mesh reader sees it) goes through :func:`check_regular`
first, so that a named pipe blocks nothing, ``/dev/zero`` (or a symbolic link
to it) is not read until memory runs out, and a folder or a dangling link is
named as what it is. :func:`read_text` reads a small text input with a byte
limit, opened non-blocking and checked again on the open descriptor (so a path
swapped for a pipe between the check and the open cannot block either).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from vacfix.errors import VacfixError

MAX_TEXT_BYTES = 1 << 20
"""Largest screw, cup or other small text input (1 MiB: some 12,000 screws)."""


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode):
        return "a character device (like /dev/zero)"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def size_text(n: int) -> str:
    """A byte count for messages: 2.3 GB, 1.5 MB, 320 KB, 12 bytes."""
    if n >= 1 << 30:
        return f"{n / (1 << 30):.1f} GB"
    if n >= 1 << 20:
        return f"{n / (1 << 20):.1f} MB"
    if n >= 1 << 10:
        return f"{n / (1 << 10):.0f} KB"
    return f"{n} bytes"


def check_regular(
    path: str | Path,
    what: str,
    flag: str,
    error: type[VacfixError],
    limit: int | None = None,
    missing: str | None = None,
) -> Path:
    """The path of an existing regular file, or ``error`` naming what it is instead.

    Args:
        path: the file (symbolic links are followed).
        what: what the file is, for messages ("screw file").
        flag: the option that named it ("--screws").
        error: the exception class to raise.
        limit: largest size in bytes, if any.
        missing: the message for a path that does not exist (default: names ``flag``).

    Raises:
        error: missing, a folder, a pipe/device/socket, too large, or unreadable.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise error(f"{what} '{p}' is a symbolic link to '{os.readlink(p)}', which does not exist: "
                        f"check the path given to {flag}") from None
        raise error(missing or f"{what} '{p}' not found: check the path given to {flag}") from None
    except PermissionError:
        raise error(f"cannot read {what} '{p}': permission denied: check its permissions or give {flag} another file") from None
    except OSError as exc:
        raise error(f"cannot read {what} '{p}': {exc.strerror}: check the path given to {flag}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"'{p}' is a folder: {flag} takes a {what}, not a folder")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} '{p}' is {_kind(st.st_mode)}, not a regular file: give {flag} the path of a saved file")
    if limit is not None and st.st_size > limit:
        raise error(f"{what} '{p}' is {size_text(st.st_size)}; vacfix reads at most {size_text(limit)} for a {what}: "
                    f"check that {flag} names the right file")
    return p


def read_bytes(path: str | Path, what: str, flag: str, error: type[VacfixError], limit: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (see :func:`check_regular`)."""
    p = check_regular(path, what, flag, error, limit)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"cannot read {what} '{p}': {exc.strerror}: check the path given to {flag}") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # swapped between the check and the open
            raise error(f"{what} '{p}' is not a regular file: give {flag} the path of a saved file")
        chunks: list[bytes] = []
        size = 0
        while True:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise error(f"{what} '{p}' is larger than {size_text(limit)}: check that {flag} names the right file")
    except OSError as exc:
        raise error(f"cannot read {what} '{p}': {exc.strerror}") from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def read_text(path: str | Path, what: str, flag: str, error: type[VacfixError], limit: int = MAX_TEXT_BYTES) -> str:
    """UTF-8 text (a byte-order mark is dropped) of a regular file of at most ``limit`` bytes."""
    data = read_bytes(path, what, flag, error, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{what} '{path}' is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start:,}): "
            f"check that {flag} names a text file, or save it as UTF-8"
        ) from None
