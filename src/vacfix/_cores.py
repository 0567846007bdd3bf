"""How many threads vacfix may use: ``VACFIX_WORKERS`` when set (a batch's workers set 1), else every core."""

from __future__ import annotations

import os


def allowed_threads() -> int | None:
    """``VACFIX_WORKERS`` as a count of at least 1; None when unset or not a number (use every core)."""
    try:
        return max(1, int(os.environ["VACFIX_WORKERS"]))
    except (KeyError, ValueError):
        return None


def cores_to_use() -> int:
    """``VACFIX_WORKERS`` when set, else the usable cores."""
    return allowed_threads() or usable_cores()


def usable_cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)
