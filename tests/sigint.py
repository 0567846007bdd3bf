"""SIGINT's default disposition for the Ctrl-C tests, whatever the test run inherited.

A process started from a background job (``nohup ... &``, a CI runner's job) inherits SIGINT as
ignored, and so would its children, which would then (rightly) ignore the tests' Ctrl-C.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager


def default_sigint() -> None:
    """For ``subprocess.Popen(preexec_fn=...)``: the child starts with SIGINT's default disposition
    (so that Python installs its KeyboardInterrupt handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextmanager
def python_sigint() -> Iterator[None]:
    """Python's own SIGINT handler (KeyboardInterrupt) in this process while the block runs."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
