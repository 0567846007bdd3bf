"""Flag values: the error every bad option raises, and the argparse types that check each value.

Each numeric flag has a type function that refuses NaN, infinities, booleans
in disguise and values out of its range with a message naming the flag, so
that no run starts on a value that would hang, run out of memory or end in an
overflow after minutes of work. This module imports no numpy, and nothing of
:mod:`vacfix.cli` besides: every other module of the command line may import it.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable

from vacfix.errors import ConfigError

UP_AXES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")

FLAG_OF_FIELD = {
    "grid_mm": "--grid", "max_rays": "--max-rays", "k_neighbors": "--k", "theta_deg": "--theta",
    "seal_rays": "--seal-rays", "seal_height_mm": "--seal-height", "seal_ratio": "--seal-ratio",
    "continuity_delta_mm": "--delta", "cell_diagonal_mm": "--cell", "sweep_step_n": "--sweep-step",
    "press_n": "--press", "mu": "--mu", "n_min": "--nmin", "n_max": "--nmax", "footprint_mm": "--footprint",
    "time_limit_s": "--time-limit", "search_budget": "--search-budget", "table_z_mm": "--table-z", "profile": "--profile",
    "hull": "--hull", "spacing": "--spacing", "continuity_neighbors": "--continuity-neighbors",
}
"""Config fields and the flags that set them (messages name the flag)."""


class UsageError(ConfigError):
    """A bad option or option value; the message names the flag and the fix."""


def flagify(message: str) -> str:
    """A Config message with its field names replaced by the flags that set them."""
    for field, flag in sorted(FLAG_OF_FIELD.items(), key=lambda kv: -len(kv[0])):
        message = re.sub(rf"(?<![\w-]){field}(?![\w])", flag, message)
    return message


# --- value types -------------------------------------------------------------------------


def _g(v: float) -> str:
    return f"{int(v):,}" if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


class number:  # noqa: N801 - used like a type, as argparse's int and float are
    """An argparse type: a finite number (or whole number) in [lo, hi], open at lo if ``lo_open``.

    The range is kept on the object (``lo``, ``hi``, ``lo_open``, ``integer``), so tests and
    documentation read the same numbers the parser checks.
    """

    def __init__(self, flag: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
                 integer: bool = False, unit: str = "", fix: str = "") -> None:
        self.__name__ = flag
        self.lo, self.hi, self.lo_open, self.integer = lo, hi, lo_open, integer
        self.unit = f" {unit}" if unit else ""
        self.tail = f": {fix}" if fix else ""

    def __call__(self, text: str) -> float | int:
        t, u, tail = text.strip(), self.unit, self.tail
        try:
            v = float(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a {'whole ' if self.integer else ''}number{u}, got {text!r}{tail}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite number{u}, got {text!r}{tail}")
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            bound = f"{'above' if self.lo_open else 'at least'} {_g(self.lo)}{u}"
            raise argparse.ArgumentTypeError(f"must be {bound}, got {t}{tail}")
        if self.hi is not None and v > self.hi:
            raise argparse.ArgumentTypeError(f"must be at most {_g(self.hi)}{u}, got {t}{tail}")
        if self.integer:
            if not v.is_integer():
                raise argparse.ArgumentTypeError(f"must be a whole number, got {t}{tail}")
            return int(v)
        return v


def numbers(flag: str, n: int, limit: float = 1e6, what: str = "") -> Callable[[str], list[float]]:
    """An argparse type: ``n`` finite numbers separated by commas (or spaces, or semicolons)."""

    def parse(text: str) -> list[float]:
        parts = [v for v in re.split(r"[,;\s]+", text.strip()) if v != ""]
        try:
            values = [float(v) for v in parts]
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {n} comma-separated numbers{what}, got {text!r}") from None
        if len(values) != n:
            raise argparse.ArgumentTypeError(f"must be {n} comma-separated numbers{what}, got {len(values)} in {text!r}")
        if not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"must be {n} finite numbers{what}, got {text!r}")
        if any(abs(v) > limit for v in values):
            raise argparse.ArgumentTypeError(f"values must be within ±{limit:g}, got {text!r}")
        return values

    parse.__name__ = flag
    return parse


def up_axis(text: str) -> str:
    """An argparse type for --up: ±X, ±Y or ±Z (a missing sign means +)."""
    key = text.strip().upper()
    key = key if key[:1] in "+-" else "+" + key
    if key not in UP_AXES:
        raise argparse.ArgumentTypeError(f"must be one of {' '.join(UP_AXES)} (which of the file's axes points up), got {text!r}")
    return key
