"""The ``vacfix`` command line (``vacfix.cli:main``)."""

try:
    from vacfix.cli.main import main
except KeyboardInterrupt:  # Ctrl-C while the command line itself loads: one line, not a traceback
    import sys

    sys.stderr.write("vacfix: interrupted; nothing was written\n")
    raise SystemExit(130) from None

__all__ = ["main"]
