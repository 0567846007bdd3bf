"""The vacfix error hierarchy.

Every expected failure (bad input, impossible request) raises a subclass of
:class:`VacfixError`. The CLI prints its message and exits with code 2; any
other exception is a bug and exits with code 3.
"""

from __future__ import annotations


class VacfixError(Exception):
    """Base class of every error vacfix raises on purpose."""


class MeshError(VacfixError):
    """The mesh file cannot be read or is unusable (empty, NaN, degenerate)."""


class ScrewFileError(VacfixError):
    """The screw annotation file is missing, malformed or has a bad entry."""


class ConfigError(VacfixError):
    """A parameter or a combination of options is invalid."""


class CupModelError(VacfixError):
    """The balloon-hand catalogue entry is unknown or malformed."""


class PlanFileError(VacfixError):
    """A plan.json is missing, malformed or of another schema version."""


class OutputError(VacfixError):
    """The output folder cannot be written."""


class NoCandidates(VacfixError):
    """No contact candidate survives the filters, so nothing can be planned."""
