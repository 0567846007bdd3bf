"""From the final candidates to configurations: what the nominal plan and ``--robust`` share.

:func:`vacfix.pipeline.plan` and :func:`vacfix.robust.plan.plan_robust` search
the same space (:func:`search_space`), share the time limit among the numbers
of modules the same way (:func:`search_each_n`), and give what their searches
find the same verdicts and access checks (:func:`verdicts`, :func:`with_access`).
Each of those exists here once; the two plans only call it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import work_clock
from vacfix.access import (
    AccessSettings,
    CandidateAccess,
    FixtureCheck,
    TriangleSoup,
    centred_table_z,
    check_configuration,
    inside_by_parity,
)
from vacfix.access.tool import InsideTest
from vacfix.assess import assess
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.record import StageRecord
from vacfix.candidates.seat import Seats
from vacfix.config import Config
from vacfix.errors import NoCandidates
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import PosedMesh
from vacfix.inputs.screws import Screw
from vacfix.models.loads import LoadCases, screw_loads
from vacfix.results import Configuration, Module
from vacfix.search.constraints import cell_of
from vacfix.search.exact import SearchOutcome, SearchSpace
from vacfix.search.key import holds

T = TypeVar("T")

SHARE_WEIGHTS: dict[int, float] = {1: 0.5, 2: 1.0, 3: 2.5, 4: 2.5}
"""Each n's weight in the time limit: more modules, more configurations, a larger share."""
LEND = 0.5
"""Part of the larger n's time a smaller n's search may borrow once its best found holds."""


@dataclass(frozen=True)
class TimeShare:
    """What :func:`search_each_n` gives one n's search.

    Attributes:
        seconds: its time limit (0: run to proof).
        decided_below: stop once the bound is below this press (a larger n follows and none of
            this n can hold); None to proof and for the largest n.
        lent_s: more time it may take when its own is up and its best found holds at
            ``decided_below``: the fewest modules that hold are the plan, so this n's search
            then decides it and the larger n's, whose time it is, no longer do.
    """

    seconds: float
    decided_below: float | None = None
    lent_s: float = 0.0


@dataclass(frozen=True, eq=False)
class Selection:
    """The final candidates and what every search of a plan, and every configuration it finds, needs of them."""

    part: PosedMesh
    screws: tuple[Screw, ...]
    cup: CupModel
    config: Config
    seats: Seats
    """The cup seat of each final candidate."""
    index: NDArray[np.int64]
    """(C,) the final candidates as indices into the stage record."""
    points: NDArray[np.float64]
    """(C, 3) their contact points (mm)."""
    normals: NDArray[np.float64]
    """(C, 3) the judge's normals: the record's in the paper profile, the seats' otherwise."""
    access: CandidateAccess
    """The per-candidate access checks."""
    settings: AccessSettings
    """The module solids, table and tool."""

    @classmethod
    def of(cls, part: PosedMesh, screws: tuple[Screw, ...], cup: CupModel, config: Config, record: StageRecord, seats: Seats,
           access: CandidateAccess, settings: AccessSettings) -> Selection:
        """The selection of the record's final candidates."""
        idx = record.candidate_index
        normals = record.normals[idx] if config.profile == "paper" else seats.normals
        return cls(part=part, screws=screws, cup=cup, config=config, seats=seats, index=idx, points=record.points[idx], normals=normals,
                   access=access, settings=settings)

    @classmethod
    def of_plan(cls, plan: Any) -> Selection:
        """The selection a :class:`vacfix.results.Plan` was searched on."""
        return cls.of(plan.part, plan.screws, plan.cup, plan.config, plan.record, plan.seats, plan.access, plan.access_settings)

    @property
    def constrained(self) -> bool:
        """The access checks are constraints of the search (default profile, access not turned off)."""
        return self.config.profile != "paper" and self.settings is not None and self.settings.constrain

    @cached_property
    def loads(self) -> LoadCases:
        """The nominal load cases of the screws."""
        return screw_loads(self.part.mass_kg, self.part.com, self.screws)


@dataclass(frozen=True)
class Solids:
    """The part as the access checks see it: its triangles and, when it is closed, a point-in-part test."""

    soup: TriangleSoup
    inside: InsideTest | None

    @classmethod
    def of(cls, part: PosedMesh, caster: VerticalRayCaster | None = None) -> Solids:
        """The part's solids (``caster``: the part's ray caster, when there is one already)."""
        soup = TriangleSoup.of(part)
        if not part.watertight:
            return cls(soup, None)
        return cls(soup, inside_by_parity(caster or VerticalRayCaster(part.mesh.vertices, part.mesh.faces)))


def screw_warnings(part: PosedMesh, screws: Sequence[Screw]) -> list[str]:
    """A warning per screw far outside the part's bounding box (positions in the wrong frame)."""
    lo, hi = part.bounds
    span = np.maximum(hi - lo, 1e-9)
    return [
        f"screw {s.id!r} at {np.round(s.position, 1).tolist()} is far outside the part's bounding box: "
        "check that screw positions are in the posed frame (after --units/--up)"
        for s in screws
        if np.any(s.position < lo - 0.25 * span) or np.any(s.position > hi + 0.25 * span)
    ]


def search_space(sel: Selection) -> tuple[SearchSpace, NDArray[np.int64]]:
    """The space every search of the plan runs on, and ``sub``: its candidates as indices into the final candidates.

    The usable candidates (where a module fits, when access constrains the search; within the
    actuators' reach of a fixed table), their cells, and the spacing, reach and base rules.

    Raises:
        NoCandidates: no candidate is usable.
    """
    cfg, cup, part, acc, pts = sel.config, sel.cup, sel.part, sel.access, sel.points
    constrained = sel.constrained
    usable = acc.keep.copy() if constrained else np.ones(sel.index.size, dtype=bool)
    if constrained and not usable.any():
        raise NoCandidates(f"{part.source}: no candidate is left where a module fits ({', '.join(f'{k} {v:,}' for k, v in acc.counts().items())}): "
                           "check --table and the module geometry in the cup file")
    stroke = cup.stroke_mm
    if cfg.table_z_mm is not None:
        ext = pts[:, 2] - cfg.table_z_mm - cup.base_height_mm
        usable &= (ext >= -1e-9) & (ext <= cup.stroke_mm + 1e-9)
        if constrained:
            usable &= (acc.table_lo <= cfg.table_z_mm + 1e-9) & (cfg.table_z_mm <= acc.table_hi + 1e-9)
        stroke = math.inf
        if not usable.any():
            raise NoCandidates(
                f"with the table at z = {cfg.table_z_mm:g} mm no candidate is within the actuators' reach "
                f"(extension 0-{cup.stroke_mm:g} mm above a {cup.base_height_mm:g} mm base): "
                "drop --table-z to let vacfix place the table, or give another height"
            )
    sub = np.flatnonzero(usable).astype(np.int64)
    cells_xy = cell_of(pts[sub, :2], part.bounds[0][:2], cfg.cell_side_mm)
    cells = cells_xy[:, 0] * (int(cells_xy[:, 1].max()) + 1) + cells_xy[:, 1]
    # Square bases are kept apart by the kernel; a rectangular one by its longer pitch (conservative).
    base_side = float(max(sel.settings.module.base_pitch)) if constrained else 0.0
    space = SearchSpace(points=pts[sub], normals=sel.normals[sub], cells=cells.astype(np.int64), com=np.asarray(part.com, dtype=np.float64),
                        radius=cup.radius_mm, hull_rule=cfg.hull, spacing=cfg.spacing, footprint=cfg.footprint_mm or cup.footprint_mm,
                        stroke=stroke, base_side=base_side)
    return space, sub


def search_each_n(config: Config, one: Callable[[int, TimeShare], T], worst: Callable[[T], float]) -> dict[int, T]:
    """Each n's search, ``one(n, share)``, n_min to n_max, sharing the time limit.

    Four modules only where fewer do not hold (``worst`` of a search's result: its best worst
    screw); once fewer hold, the time is shared among the searches still to run. Under a time
    limit, an n that cannot hold is decided once its bound is below the press, and its time goes
    to the larger n; an n whose best found holds may take up to :data:`LEND` of the larger n's
    time (it is the plan's n, they are for comparison); to proof (time limit 0) every n runs to
    the end.
    """
    out: dict[int, T] = {}
    ns = list(range(config.n_min, config.n_max + 1))
    start = work_clock()  # compiling kernels on a first run does not use up the time limit
    for k, n in enumerate(ns):
        held = any(holds(worst(s), config.press_n) for s in out.values())
        if n == 4 and held:
            continue
        rest = [m for m in ns[k:] if m != 4 or not held]  # the searches still to run, this one first
        left = config.time_limit_s - (work_clock() - start) if config.time_limit_s > 0 else 0.0
        share = 0.0 if config.time_limit_s <= 0 else max(0.2, left * SHARE_WEIGHTS[n] / sum(SHARE_WEIGHTS[m] for m in rest))
        decided = config.press_n if config.time_limit_s > 0 and n < rest[-1] else None
        out[n] = one(n, TimeShare(share, decided, LEND * max(left - share, 0.0) if decided is not None else 0.0))
    return out


def map_outcome(res: SearchOutcome, sub: NDArray[np.int64]) -> SearchOutcome:
    """The outcome with its configuration as indices into all final candidates (not the searched subset)."""
    if res.config is None:
        return res
    return dataclasses.replace(res, config=np.sort(sub[res.config]))


def verdicts(sel: Selection, res: SearchOutcome) -> Configuration:
    """A search's configuration (indices into the final candidates) with all three models' verdicts, at its table height."""
    assert res.config is not None
    rows = res.config
    p, nrm = sel.points[rows], sel.normals[rows]
    verdict, curves = assess(p, nrm, sel.part.com, sel.screws, sel.loads, sel.cup, sel.config)
    table_z = _table_z(p, sel.cup, sel.config.table_z_mm)
    return Configuration(
        n=res.n, record_index=sel.index[rows], points=p, normals=nrm, margin=res.margin, table_z_mm=table_z,
        modules=_modules(p, nrm, sel.index[rows], sel.seats.flatness_mm[rows], sel.cup, table_z), verdicts=verdict,
        point_alpha=curves["point_alpha"], point_beta=curves["point_beta"], cup_alpha=curves["cup_alpha"], cup_beta=curves["cup_beta"],
        search=res,
    )


def with_access(sel: Selection, conf: Configuration, solids: Solids, warnings: list[str]) -> Configuration:
    """The configuration at the table height its bases allow, with its fixture and tool checks (``warnings`` gets what fails)."""
    rows = conf.search.config
    assert rows is not None
    acc, settings = sel.access, sel.settings
    if sel.constrained and sel.config.table_z_mm is None:
        tz = centred_table_z(acc.table_lo[rows], acc.table_hi[rows])
        if not math.isfinite(tz):
            warnings.append(f"the best {conf.n}-module configuration has no table height that clears every base under the part")
        elif not math.isclose(tz, conf.table_z_mm):
            conf = dataclasses.replace(conf, table_z_mm=tz, modules=_modules(conf.points, conf.normals, conf.record_index,
                                                                             sel.seats.flatness_mm[rows], sel.cup, tz))
    check: FixtureCheck = check_configuration(conf.points, conf.table_z_mm, solids.soup, sel.screws, settings.module, table=settings.table,
                                              tool=settings.tool, inside=solids.inside, part_results=acc.tools)
    return dataclasses.replace(conf, access=check)


def _table_z(points: NDArray[np.float64], cup: CupModel, fixed: float | None) -> float:
    """The table height: given, or centred so every extension has the most room within [0, stroke]."""
    if fixed is not None:
        return float(fixed)
    z = points[:, 2]
    return float(0.5 * (z.max() + z.min()) - cup.base_height_mm - 0.5 * cup.stroke_mm)


def _modules(points: NDArray[np.float64], normals: NDArray[np.float64], record_index: NDArray[np.int64], flatness: NDArray[np.float64],
             cup: CupModel, table_z: float) -> tuple[Module, ...]:
    return tuple(
        Module(
            id=k + 1, x=float(points[k, 0]), y=float(points[k, 1]), contact_z=float(points[k, 2]),
            normal=(float(normals[k, 0]), float(normals[k, 1]), float(normals[k, 2])),
            tilt_deg=float(np.degrees(np.arccos(np.clip(normals[k, 2], -1.0, 1.0)))),
            seat_flatness_mm=float(flatness[k]),
            extension_mm=float(points[k, 2] - table_z - cup.base_height_mm),
            candidate=int(record_index[k]),
        )
        for k in range(points.shape[0])
    )
