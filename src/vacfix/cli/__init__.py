"""The ``vacfix`` command line."""

from vacfix.cli.main import main

__all__ = ["main"]
