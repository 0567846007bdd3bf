"""Progress on stderr, results on stdout: safe with pipes, odd encodings and Ctrl-C.

A closed pipe (``vacfix plan ... | head -1``) must not change the run's exit
code: the first BrokenPipeError sends the rest of that stream to the null
device and the run carries on. Every progress line is also a point where a
swallowed Ctrl-C or SIGTERM takes effect (see :mod:`vacfix.io.outdir`).
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

from vacfix.io.outdir import check_interrupted


def robust_streams() -> None:
    """Characters the terminal's encoding lacks are escaped, never an error (``PYTHONIOENCODING=ascii``)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.reconfigure(errors="backslashreplace")  # type: ignore[union-attr]
        except (AttributeError, ValueError, OSError):
            pass


def _silence(stream: TextIO) -> None:
    """Send whatever is still written to a stream whose reader has gone to the null device."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, fd)
    finally:
        os.close(null)


def emit(text: str, stream: TextIO | None = None) -> None:
    """Print one line (or block) to ``stream`` (stdout by default), surviving a closed pipe."""
    stream = stream if stream is not None else sys.stdout
    try:
        print(text, file=stream, flush=True)
    except BrokenPipeError:
        _silence(stream)


class Console:
    """Progress lines on stderr and results on stdout, unless quiet."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def progress(self, message: str) -> None:
        check_interrupted()
        if not self.quiet:
            emit(f"  [{time.perf_counter() - self.t0:6.2f} s] {message}", sys.stderr)

    def out(self, text: str = "") -> None:
        emit(text, sys.stdout)

    def warn(self, text: str) -> None:
        emit(f"warning: {text}", sys.stderr)
