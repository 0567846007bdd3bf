"""The ``vacfix`` command line (``vacfix.cli:main``)."""

from vacfix.cli.main import main

__all__ = ["main"]
