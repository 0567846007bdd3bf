"""One switch for compiled kernels: numba when available, plain Python otherwise.

Every compiled function in vacfix is written once, in the subset of Python
that numba compiles. ``jit`` compiles it (cached on disk, no ``parallel``);
with ``VACFIX_NO_NUMBA=1`` or without numba the very same function runs as
plain Python, which is slow but gives identical results.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

_njit: Any
try:  # pragma: no cover - depends on the environment
    if os.environ.get("VACFIX_NO_NUMBA"):
        raise ImportError("disabled by VACFIX_NO_NUMBA")
    from numba import njit as _njit

    AVAILABLE = True
except ImportError:  # pragma: no cover
    _njit = None
    AVAILABLE = False


def jit(func: F) -> F:
    """Compile ``func`` with numba (nopython, cached) if available."""
    if _njit is None:
        return func
    return cast(F, _njit(cache=True, nogil=True)(func))

