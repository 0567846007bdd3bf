"""The ``vacfix`` command line: a thin layer over the Python API.

Exit codes: 0 success (a plan holds every screw), 1 the best plan still
fails some screw (with ``--robust``: also when its worst case over the
uncertainty set fails one), 2 bad input (one line naming the flag, file or field and
the fix; no traceback; nothing written), 3 an unexpected error (a short
message; the traceback is written to a file), 130 interrupted (Ctrl-C),
143 terminated (SIGTERM). The exit code is the same whether or not stdout
is a pipe that closed early.

This module imports no numpy: ``vacfix --help`` and bad options come back
at once; each command imports what it needs.
"""

from __future__ import annotations

import errno
import logging
import os
import signal
import sys
import tempfile
import traceback
from collections.abc import Sequence
from typing import Any

from vacfix.cli.console import emit, robust_streams
from vacfix.cli.parser import UsageError, build_parser, parse_args
from vacfix.errors import VacfixError
from vacfix.io.outdir import (
    Terminated,
    check_interrupted,
    committed,
    install_signal_handlers,
    interrupted,
    terminated_in,
)

__all__ = ["build_parser", "main"]

_IO_ERRNOS = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is used up", errno.EFBIG: "the file is too large",
              errno.EROFS: "the file system is read-only", errno.EACCES: "permission denied", errno.EPERM: "permission denied"}


def __getattr__(name: str) -> Any:  # the texts moved to vacfix.report.summary (imported on use: it needs numpy)
    if name in ("plan_summary", "sim_markdown", "stage_table", "format_table"):
        from vacfix.report import summary

        return getattr(summary, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _stopped(sig: int) -> int:
    done = committed()
    what = "terminated" if sig == 143 else "interrupted"
    tail = f"; '{done[-1]}' had already been written in full" if done else "; nothing was written"
    emit(f"vacfix: {what}{tail}", sys.stderr)
    return sig


def _error(message: str) -> int:
    emit(f"vacfix: error: {' '.join(message.split())}", sys.stderr)
    return 2


def _bug(debug: bool) -> int:
    if debug:
        raise
    with tempfile.NamedTemporaryFile("w", prefix="vacfix-traceback-", suffix=".txt", delete=False) as fh:
        traceback.print_exc(file=fh)
    emit(f"vacfix: unexpected error ({sys.exc_info()[1]!r}); this is a bug. "
         f"The traceback is in {fh.name}; rerun with --debug to see it", sys.stderr)
    return 3


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code.

    Run as the program (no ``argv``), an interrupted run ends with
    ``os._exit`` once its one line is printed and its temporary files are
    gone: interpreter shutdown after an interrupt in the middle of native
    thread pools (scipy's k-d tree queries, numba) can crash (SIGSEGV,
    measured: 9 to 15 of 20 signals during the normals stage), and there is
    nothing left to finalise.
    """
    try:
        code = _main(argv)
    except KeyboardInterrupt:  # a Ctrl-C before the handlers were in place (the first moments of start-up)
        code = _stopped(130)
    if argv is None and code in (130, 143):
        from vacfix import _warmup

        _warmup.stop()  # os._exit skips atexit: end the warm-up child here
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
    return code


def _main(argv: Sequence[str] | None) -> int:
    restore = install_signal_handlers(keep_blocked=argv is None)
    robust_streams()
    debug = False
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        debug = "--debug" in argv
        try:
            args = parse_args(argv)
            if not getattr(args, "func", None):
                emit(build_parser().format_help(), sys.stdout)
                return 2
            logging.basicConfig(level=logging.WARNING if not args.debug else logging.INFO, format="%(message)s")
            logging.getLogger("trimesh").setLevel(logging.ERROR)
            code = int(args.func(args))
            check_interrupted()
            return code
        except SystemExit as exc:  # --help, --version
            return exc.code if isinstance(exc.code, int) else 0
        except Terminated:
            return _stopped(143)
        except KeyboardInterrupt:
            return _stopped(130)
        except VacfixError as exc:
            if interrupted() is not None:
                return _stopped(143 if terminated_in(exc) or interrupted() == signal.SIGTERM else 130)
            if debug and not isinstance(exc, UsageError):
                raise
            return _error(str(exc))
        except OSError as exc:
            if interrupted() is not None:
                return _stopped(143 if interrupted() == signal.SIGTERM else 130)
            if exc.errno in _IO_ERRNOS and not debug:
                return _error(f"cannot {'write' if exc.errno != errno.EACCES else 'use'} '{exc.filename or '?'}': "
                              f"{_IO_ERRNOS[exc.errno]} ({exc.strerror}): free some space or fix the permissions")
            return _bug(debug)
        except Exception as exc:
            if terminated_in(exc) or interrupted() == signal.SIGTERM:
                return _stopped(143)
            if terminated_in(exc, KeyboardInterrupt) or interrupted() is not None:
                return _stopped(130)
            return _bug(debug)
    except KeyboardInterrupt:  # a second Ctrl-C while reporting the first
        return 130
    except Terminated:
        return 143
    finally:
        restore()


if __name__ == "__main__":
    sys.exit(main())
