"""The record of what a plan says about the uncertainty set: :class:`Robustness`, plan.json's ``robustness`` section.

:mod:`vacfix.robust.plan` makes it (:func:`~vacfix.robust.plan.assess_plan`,
:func:`~vacfix.robust.plan.plan_robust`); :mod:`vacfix.io.plan_file` writes and reads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError
from vacfix.results import fmt_press
from vacfix.robust.uncertainty import UncertaintySet
from vacfix.robust.worst import RobustAssessment

MODES: tuple[str, ...] = ("report", "robust")
"""'report': the nominal plan, assessed over the set; 'robust': the plan chosen by its worst case (``--robust``)."""


@dataclass(frozen=True)
class Robustness:
    """What a plan says about the uncertainty set (plan.json's ``robustness`` section)."""

    uncertainty: UncertaintySet
    """The set the plan was assessed over."""
    mode: str
    """'report' or 'robust' (see :data:`MODES`)."""
    assessments: dict[int, RobustAssessment | None]
    """Each configuration of the plan (``plan.by_n``) over the set; None where there is none. Only the chosen one has
    its COM polygons."""
    chosen_n: int | None
    """The plan's n."""
    robust_n: int | None
    """Fewest modules whose configuration holds every screw over the whole set (None: none of the plan's does)."""
    nominal_n: int | None
    """The n the nominal plan chose (mode 'robust': the default search's plan; mode 'report': ``chosen_n``)."""
    nominal: RobustAssessment | None = None
    """Mode 'robust': the nominal plan's configuration over the set (None in mode 'report': it is the chosen one)."""
    nominal_points: NDArray[np.float64] | None = None
    """(n, 3) the nominal plan's contacts (mm), mode 'robust' only."""
    messages: tuple[str, ...] = field(default_factory=tuple)
    """What the user should know, most important first."""
    searches: dict[int, dict[str, Any]] = field(default_factory=dict)
    """Mode 'robust': how each n's robust search went (:meth:`RobustSearch.to_dict` and its key, bound and proof)."""
    time_s: float = 0.0
    """Wall time of the robust work (s): the robust searches and configurations (mode 'robust') and the assessments."""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError(f"robustness mode must be one of {', '.join(MODES)}, got {self.mode!r}")

    @property
    def chosen(self) -> RobustAssessment | None:
        """The plan's configuration over the set."""
        return None if self.chosen_n is None else self.assessments.get(self.chosen_n)

    @property
    def is_robust(self) -> bool:
        """The plan's configuration holds every screw over the whole set."""
        a = self.chosen
        return bool(a is not None and a.holds_worst)

    def verdict(self) -> str:
        """One sentence: is the plan robust."""
        a = self.chosen
        if a is None:
            return "no configuration to assess over the uncertainty set"
        n = self.chosen_n
        if a.holds_worst:
            return f"the {n}-module plan is robust: every screw holds {a.press_n:g} N over the whole uncertainty set (worst screw {fmt_press(a.worst_n)} N)"
        if a.holds_nominal:
            return (f"the {n}-module plan holds only at the nominal point: its worst screw over the uncertainty set holds "
                    f"{fmt_press(a.worst_n)} N of the {a.press_n:g} N")
        return f"the {n}-module plan does not hold even at the nominal point; over the uncertainty set its worst screw holds {fmt_press(a.worst_n)} N"

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view (plan.json's ``robustness``; presses of None mean 'never')."""
        nominal = None
        if self.nominal is not None:
            nominal = {"n": self.nominal_n, "points": None if self.nominal_points is None else np.round(self.nominal_points, 4).tolist(),
                       **self.nominal.to_dict()}
        return {
            "mode": self.mode,
            "uncertainty": self.uncertainty.to_dict(),
            "uncertainty_text": self.uncertainty.describe(),
            "chosen_n": self.chosen_n,
            "robust_n": self.robust_n,
            "nominal_n": self.nominal_n,
            "robust": self.is_robust,
            "verdict": self.verdict(),
            "messages": list(self.messages),
            "configurations": {str(n): (None if a is None else a.to_dict()) for n, a in self.assessments.items()},
            "nominal": nominal,
            "searches": {str(n): s for n, s in self.searches.items()},
            "time_s": round(self.time_s, 3),
        }

