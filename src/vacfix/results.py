"""What a plan says: frozen results, one per module, screw, configuration and part."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.record import StageRecord
from vacfix.candidates.seat import Seats
from vacfix.config import Config
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import PosedMesh
from vacfix.inputs.screws import Screw
from vacfix.search.exact import SearchOutcome

MODELS: tuple[str, ...] = ("compliance", "lp", "point")
"""The three models every plan reports: the compliance judge, the LP bound, the paper's point model."""


@dataclass(frozen=True)
class Module:
    """One balloon hand as the person setting up the cell places it."""

    id: int
    """Module number, 1-based, in the order of the configuration."""
    x: float
    """Table x of the cup axis (mm, posed frame)."""
    y: float
    """Table y of the cup axis (mm, posed frame)."""
    contact_z: float
    """Height of the contact point (mm, posed frame)."""
    normal: tuple[float, float, float]
    """The judge's contact normal (the cup seat, or the paper's 50-NN normal), into the part."""
    tilt_deg: float
    """Angle of that normal from +Z (degrees)."""
    seat_flatness_mm: float
    """Largest distance of the covered surface from the seat plane (mm)."""
    extension_mm: float
    """Actuator extension above its zero position (mm), within [0, stroke] by construction."""
    candidate: int
    """Index of the contact in the stage record."""


@dataclass(frozen=True)
class ModelVerdict:
    """One model's answer for one screw."""

    holds: bool
    """The part stays put at the required press by this model."""
    threshold: float
    """Press at which it first stops holding (N); inf if never, 0 if not even under gravity.
    For the LP: the most any distribution holds."""
    limit: str = ""
    """What gives way first ('peel at cup 3', 'overload at contact 2', ...)."""


@dataclass(frozen=True)
class ScrewVerdict:
    """One screw under one configuration, by all three models."""

    screw: Screw
    """The screw."""
    judge: str
    """Which model is the verdict: 'compliance' (default profile) or 'point' (paper profile)."""
    compliance: ModelVerdict
    """What compliant balloons do (the default judge)."""
    lp: ModelVerdict
    """Upper bound: whether any admissible distribution holds."""
    point: ModelVerdict
    """The paper's point model."""
    cup_forces: NDArray[np.float64]
    """(n,) net normal force of each cup at the required press, compliance (N; push > 0)."""
    point_forces: NDArray[np.float64]
    """(n,) the point model's contact forces at the required press (N; negative = suction)."""
    residual_force: float
    """|force residual| of the point model's least squares at the required press (N)."""
    residual_moment: float
    """|moment residual| (N·mm)."""
    in_equilibrium: bool
    """The point model's solution is a true equilibrium (residuals within tolerance)."""
    displacement_mm: float
    """COM displacement at the required press, compliance (mm, from the settled pose)."""
    tilt_deg: float
    """Rotation at the required press, compliance (degrees)."""

    @property
    def verdict(self) -> ModelVerdict:
        """The judge's verdict."""
        return self.compliance if self.judge == "compliance" else self.point

    @property
    def holds(self) -> bool:
        """The judge says the screw holds."""
        return self.verdict.holds

    @property
    def threshold(self) -> float:
        """The judge's first-limit press (N)."""
        return self.verdict.threshold


@dataclass(frozen=True)
class Configuration:
    """The best configuration of n modules and everything known about it."""

    n: int
    """Number of modules."""
    record_index: NDArray[np.int64]
    """(n,) indices of the contacts in the stage record, sorted."""
    points: NDArray[np.float64]
    """(n, 3) contact points (mm)."""
    normals: NDArray[np.float64]
    """(n, 3) the judge's contact normals."""
    margin: float
    """COM margin: signed XY distance to the support region's boundary (mm, positive inside)."""
    table_z_mm: float
    """Height of the table plane for this configuration (mm, posed frame)."""
    modules: tuple[Module, ...]
    """Placement of each module."""
    verdicts: tuple[ScrewVerdict, ...]
    """One per screw, in screw-file order."""
    point_alpha: NDArray[np.float64]
    """(S, n) point-model forces at zero press; forces(f) = alpha + f beta."""
    point_beta: NDArray[np.float64]
    """(S, n) per newton of press."""
    cup_alpha: NDArray[np.float64]
    """(S, n) compliance cup normal forces at zero press."""
    cup_beta: NDArray[np.float64]
    """(S, n) per newton of press."""
    search: SearchOutcome
    """How the search found it, and how sure it is."""
    access: Any = None
    """Its fixture and tool checks (:class:`vacfix.access.FixtureCheck`): modules against the part
    and each other, bases on the table, each screw's tool path."""

    @property
    def holds_all(self) -> bool:
        """The judge holds every screw at the required press."""
        return all(v.holds for v in self.verdicts)

    @property
    def worst_threshold(self) -> float:
        """The judge's worst screw's first-limit press (N)."""
        return min(v.threshold for v in self.verdicts)

    @property
    def failing(self) -> tuple[ScrewVerdict, ...]:
        """The screws the judge says fail."""
        return tuple(v for v in self.verdicts if not v.holds)

    def holds_all_by(self, model: str) -> bool:
        """Every screw held by the named model ('compliance', 'lp' or 'point')."""
        return all(getattr(v, model).holds for v in self.verdicts)

    def worst_by(self, model: str) -> float:
        """The named model's worst screw threshold (N)."""
        return min(getattr(v, model).threshold for v in self.verdicts)


@dataclass(frozen=True)
class Plan:
    """The whole answer for one part."""

    part: PosedMesh
    """The posed part with its mass and COM."""
    screws: tuple[Screw, ...]
    """The screws, in file order."""
    cup: CupModel
    """The balloon-hand model."""
    config: Config
    """The parameters used (after the profile's settings)."""
    record: StageRecord
    """Steps 1-3: every sampled point and its fate."""
    seats: Seats
    """The cup seat of each final candidate (P4, in record order)."""
    by_n: dict[int, Configuration | None]
    """Best configuration for each n searched (None where no configuration is admissible)."""
    searches: dict[int, SearchOutcome]
    """The search of each n."""
    chosen_n: int | None
    """The n of the plan: the fewest modules the judge holds at every screw, else the best."""
    warnings: tuple[str, ...] = field(default_factory=tuple)
    """Everything the user should know."""
    timings: dict[str, float] = field(default_factory=dict)
    """Wall time of each stage (s)."""
    access: Any = None
    """The per-candidate access checks (:class:`vacfix.access.CandidateAccess`)."""
    access_settings: Any = None
    """The module solids, table and tool used (:class:`vacfix.access.AccessSettings`)."""
    searched: int = 0
    """Candidates the search saw: the final candidates the access filters and the table kept."""

    @property
    def judge(self) -> str:
        """'compliance' (default profile) or 'point' (paper profile)."""
        return "point" if self.config.profile == "paper" else "compliance"

    @property
    def chosen(self) -> Configuration | None:
        """The configuration to deploy."""
        return None if self.chosen_n is None else self.by_n[self.chosen_n]

    @property
    def holds_all(self) -> bool:
        """The chosen configuration holds every screw, by the judge."""
        c = self.chosen
        return bool(c is not None and c.holds_all)

    @property
    def proven(self) -> bool:
        """Every search ran to proof."""
        return all(s.proven for s in self.searches.values())


def fmt_press(v: float) -> str:
    """A press for people: 'never' for inf, two decimals otherwise."""
    return "never" if not math.isfinite(v) else f"{v:.2f}"
