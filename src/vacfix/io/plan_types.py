"""The plan.json contract: its schema name and version, and the typed objects :func:`vacfix.io.plan_file.read_plan` returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.raycast import GridSpec
from vacfix.candidates.record import StageRecord
from vacfix.candidates.seat import Seats
from vacfix.config import Config
from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.io.plan_record import read_stages
from vacfix.results import Configuration
from vacfix.robust.plan import Robustness

SCHEMA = "vacfix.plan"
SCHEMA_VERSION = 2


@dataclass(frozen=True)
class MeshInfo:
    """The mesh a plan was made from."""

    source: str
    sha256: str
    units: str
    up: str
    transform: NDArray[np.float64]
    """(4, 4) file -> posed frame."""
    n_faces: int
    watertight: bool
    bounds: NDArray[np.float64]
    """(2, 3) posed bounds (mm)."""


@dataclass(frozen=True)
class PlanFile:
    """A plan.json, checked and typed; what every consumer reads."""

    path: Path
    """The plan.json file."""
    created_utc: str
    software: dict[str, str]
    mesh: MeshInfo
    mass_kg: float
    mass_source: str
    com: NDArray[np.float64]
    """(3,) COM (mm)."""
    com_source: str
    screws: tuple[Screw, ...]
    cup: CupModel
    config: Config
    counts: dict[str, int]
    count_table: list[dict[str, Any]]
    grid: GridSpec
    record_file: str
    record_sha256: str
    n_points: int
    judge: str
    configurations: dict[int, Configuration | None]
    sweep: NDArray[np.float64]
    chosen_n: int | None
    holds_all: bool
    proven: bool
    warnings: tuple[str, ...]
    timings: dict[str, float] = field(default_factory=dict)
    access_settings: dict[str, Any] | None = None
    """inputs.access: the module solids, the table and the tool (as written)."""
    access_stage: dict[str, Any] | None = None
    """stages.access: what the per-candidate access checks dropped, and each screw's tool path against the part."""
    robustness: Robustness | None = None
    """The plan over the uncertainty set (None: a plan.json written without it)."""

    @property
    def chosen(self) -> Configuration | None:
        """The configuration to deploy."""
        return None if self.chosen_n is None else self.configurations.get(self.chosen_n)

    def load_record(self) -> tuple[StageRecord, Seats]:
        """The stage record and the candidates' seats from stages.npz, checked against plan.json."""
        return read_stages(self.path.parent / self.record_file, self)
