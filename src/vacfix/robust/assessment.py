"""The record of one configuration over an uncertainty set: :class:`RobustAssessment`, one :class:`RobustScrew` per screw.

:func:`vacfix.robust.worst.assess_robust` computes it; plan.json's
``robustness.configurations`` holds it (:mod:`vacfix.io.plan_file`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from vacfix.results import fmt_press
from vacfix.robust.polygon import ComPolygon
from vacfix.robust.uncertainty import UncertaintySet
from vacfix.search.key import holds

GROUP_NAMES: dict[str, str] = {
    "mass": "mass", "com": "COM position", "press_point": "press point", "press_direction": "press direction",
    "mu": "friction", "stiffness": "balloon stiffness", "stiffness_ratio": "stiffness ratio k_t/k_n", "placement": "module placement",
}
"""How reports name each uncertainty group."""


@dataclass(frozen=True)
class RobustScrew:
    """One screw: nominal against worst case."""

    id: str
    """Screw id."""
    nominal_n: float
    """First-limit press at the nominal point (N; inf: never)."""
    nominal_limit: str
    """What limits it ('peel at cup 2', ...)."""
    worst_n: float
    """Worst-case first-limit press over the set (N): a lower bound over the load vertices, the minimum over the grid."""
    worst_limit: str
    """What limits the worst case."""
    upper_n: float
    """The worst found among actual members of the set (N): the exact worst over the grid lies in [worst_n, upper_n]."""
    driver: str
    """The group (see :data:`~vacfix.robust.uncertainty.GROUPS`) that alone lowers the press most; '' when none lowers it."""
    by_group: dict[str, float]
    """Worst-case press when only that group varies (N), for every active group."""
    worst_case: dict[str, Any]
    """The member (vertex) of the set where the worst case occurs: mass, COM shift, press shift and tilt, mu, stiffness, placement."""
    press_n: float
    """The required press (N)."""

    @property
    def holds_nominal(self) -> bool:
        """Holds the required press at the nominal point."""
        return bool(holds(self.nominal_n, self.press_n))

    @property
    def holds_worst(self) -> bool:
        """Holds the required press over the whole set."""
        return bool(holds(self.worst_n, self.press_n))

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view (inf as None)."""
        return {
            "id": self.id, "nominal_threshold_n": _num(self.nominal_n), "nominal_limit": self.nominal_limit,
            "nominal_holds": self.holds_nominal, "worst_threshold_n": _num(self.worst_n), "worst_limit": self.worst_limit,
            "worst_holds": self.holds_worst, "worst_found_n": _num(self.upper_n), "driver": self.driver,
            "by_group_n": {k: _num(v) for k, v in self.by_group.items()}, "worst_case": self.worst_case,
        }


def _num(v: float) -> float | None:
    return None if not math.isfinite(v) else round(float(v), 6)


@dataclass(frozen=True)
class RobustAssessment:
    """Nominal and worst-case verdicts of one configuration over an uncertainty set."""

    kind: str
    """The judge: 'compliance' or 'point'."""
    press_n: float
    """The required press (N)."""
    uncertainty: UncertaintySet
    """The set."""
    screws: tuple[RobustScrew, ...]
    """One per screw, in screw-file order."""
    samples: dict[str, Any]
    """How the set was discretised: load cases per screw, polygon sides, grid sizes."""
    polygon: ComPolygon | None = None
    """The COM robustness polygon with the other quantities at their worst (None when not asked for):
    the COM region holds when it lies inside (``polygon.com_scale >= 1``)."""
    polygon_nominal: ComPolygon | None = None
    """The COM robustness polygon with everything else nominal: how far the COM alone may move."""
    time_s: float = 0.0
    """Wall time of the assessment (s)."""
    notes: tuple[str, ...] = field(default_factory=tuple)
    """What the reader should know about how the worst case was computed."""

    @property
    def holds_nominal(self) -> bool:
        """Every screw holds at the nominal point."""
        return all(s.holds_nominal for s in self.screws)

    @property
    def holds_worst(self) -> bool:
        """Every screw holds over the whole set: the configuration is robust."""
        return all(s.holds_worst for s in self.screws)

    @property
    def worst_n(self) -> float:
        """The worst screw's worst-case press (N): the robust search's key (over the load vertices)."""
        return min(s.worst_n for s in self.screws)

    @property
    def failing(self) -> tuple[RobustScrew, ...]:
        """Screws whose worst case fails."""
        return tuple(s for s in self.screws if not s.holds_worst)

    def message(self, n: int | None = None) -> str:
        """One sentence: is the configuration robust, and if not, what fails where."""
        what = f"the {n}-module configuration" if n else "the configuration"
        if self.holds_worst:
            return f"{what} holds every screw at {self.press_n:g} N over the whole uncertainty set ({self.uncertainty.describe()})"
        parts = []
        for s in self.failing[:4]:
            wc = s.worst_case
            where = f"{GROUP_NAMES.get(s.driver, s.driver)}" if s.driver else "the combination"
            parts.append(f"{s.id} ({s.worst_limit or 'fails'} at {fmt_press(s.worst_n)} N, driven by {where}; "
                         f"mass {wc.get('mass_kg', 0):.3g} kg, COM shift {_vec(wc.get('com_shift_mm', [0, 0]))} mm)")
        more = f" and {len(self.failing) - 4} more" if len(self.failing) > 4 else ""
        nominal = "holds at the nominal point but " if self.holds_nominal else ""
        return f"{what} {nominal}fails within the tolerances: screw(s) {'; '.join(parts)}{more}{self.margin_text()}"

    def margin_text(self) -> str:
        """'; COM margin: ...' from the polygon (empty without one)."""
        poly = self.polygon
        if poly is None:
            return ""
        if not poly.holds_at_nominal:
            return "; it fails even with the COM at its nominal position, with the other quantities at their worst"
        u = poly.worst_direction
        dx, dy, _ = self.uncertainty.com_mm
        reach = dx * abs(u[0]) + dy * abs(u[1]) if self.uncertainty.com_shape == "box" else math.hypot(dx * u[0], dy * u[1])
        r = poly.min_radius_mm
        text = (f"; COM margin: the COM may move {fmt_press(r)} mm towards ({u[0]:+.2f}, {u[1]:+.2f}) before a screw fails"
                f" (the tolerance reaches {reach:.3g} mm there)")
        if math.isfinite(poly.com_scale):
            text += f", the COM region would have to be {poly.com_scale:.2f} x its size to hold"
        return text

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view for plan.json (``robustness.configurations[n]``)."""
        return {
            "judge": self.kind, "press_n": self.press_n, "uncertainty": self.uncertainty.to_dict(), "samples": self.samples,
            "holds_nominal": self.holds_nominal, "holds_worst": self.holds_worst, "worst_threshold_n": _num(self.worst_n),
            "screws": [s.to_dict() for s in self.screws], "polygon": None if self.polygon is None else self.polygon.to_dict(),
            "polygon_nominal": None if self.polygon_nominal is None else self.polygon_nominal.to_dict(),
            "notes": list(self.notes), "time_s": round(self.time_s, 3),
        }


def _vec(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{float(x):+.3g}" for x in v[:2]) + ")"
