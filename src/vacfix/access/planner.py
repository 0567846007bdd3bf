"""A stand-in for ``pipeline.plan`` with the access constraints, until the pipeline takes them.

It runs the pipeline's own pieces in the pipeline's order (inputs, Steps 1-3,
cup seats, the exact search per n, all three models on each best
configuration, the fewest modules that hold) and adds, where the pipeline will:

- after the seats: :func:`candidate_filters` (the keep-mask), so the search never
  sees a candidate whose module collides on its own;
- in the search: the base-overlap rule (``SearchSpace.base_side``);
- after the search: the table height centred in the configuration's admissible
  interval, and :func:`check_configuration` on each best configuration.

With ``constrained=False`` it is the collision-blind planner (what
``pipeline.plan`` does today), with the same checks run on its result so the two
can be compared. It uses private helpers of :mod:`vacfix.pipeline`; delete it
once ``pipeline.plan`` takes the access settings.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix import pipeline as pl
from vacfix.access.check import FixtureCheck, check_configuration
from vacfix.access.filters import CandidateAccess, candidate_filters
from vacfix.access.fixture import centred_table_z
from vacfix.access.geometry import AccessSettings
from vacfix.access.solids import TriangleSoup
from vacfix.access.tool import inside_by_parity
from vacfix.assess import compliance_params
from vacfix.candidates import find_candidates
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.seat import fit_seats
from vacfix.config import Config
from vacfix.errors import ConfigError, NoCandidates
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import PosedMesh
from vacfix.inputs.screws import Screw
from vacfix.models.loads import screw_loads
from vacfix.results import Configuration, Plan
from vacfix.search.constraints import cell_of
from vacfix.search.exact import Judge, SearchOutcome, SearchSpace, search
from vacfix.search.key import holds


@dataclass(frozen=True)
class AccessPlan:
    """A plan with (or, for comparison, without) the access constraints, and its checks."""

    plan: Plan
    """The plan, as ``pipeline.plan`` returns it."""
    settings: AccessSettings
    """Module, table and tool."""
    constrained: bool
    """The access constraints were applied (False: the collision-blind plan, checked afterwards)."""
    access: CandidateAccess
    """The per-candidate checks over the final candidates (P4, record order)."""
    checks: dict[int, FixtureCheck | None]
    """Per n searched: the best configuration checked at its table height."""
    n_searched: int
    """Candidates the search saw."""
    access_s: float
    """Wall time of the access checks (filters and configuration checks), s."""
    base_side: float
    """The square the search kept bases apart with (mm; 0: not applied)."""

    @property
    def chosen_check(self) -> FixtureCheck | None:
        n = self.plan.chosen_n
        return None if n is None else self.checks.get(n)


def plan_with_access(
    mesh: str | Path | trimesh.Trimesh | PosedMesh,
    screws: str | Path | Sequence[Screw],
    *,
    config: Config | None = None,
    cup: str | Path | CupModel = "sgb10",
    settings: AccessSettings | None = None,
    constrained: bool = True,
    mass_kg: float | None = None,
    units: str = "mm",
    up: str = "+Z",
    com: Sequence[float] | NDArray[np.float64] | None = None,
) -> AccessPlan:
    """Plan as ``vacfix.plan`` does, with the access constraints (see the module docstring)."""
    cfg = pl.profile_config(config or Config())
    settings = settings or AccessSettings()
    module = settings.module
    stage = pl._Stage(lambda _m: None)
    part, screw_list, cup_model = pl._inputs(mesh, screws, cup, {"units": units, "up": up, "transform": None, "mass_kg": mass_kg,
                                                                 "com": com, "density_g_cm3": 1.05}, stage.say)
    if not (math.isclose(module.stroke_mm, cup_model.stroke_mm) and math.isclose(module.zero_height_mm, cup_model.base_height_mm)):
        raise ConfigError(f"module geometry (stroke {module.stroke_mm:g}, zero height {module.zero_height_mm:g} mm) contradicts the cup "
                          f"(stroke {cup_model.stroke_mm:g}, base height {cup_model.base_height_mm:g} mm)")
    warnings = list(part.warnings) + pl._screw_warnings(part, screw_list)
    stage.start("candidates", "steps 1-3")
    caster = VerticalRayCaster(part.mesh.vertices, part.mesh.faces)
    record = find_candidates(part, cfg, cup_model, caster=caster)
    idx = record.candidate_index
    if idx.size == 0:
        raise NoCandidates(f"{part.source}: no contact candidate survives Steps 1-3")
    stage.start("seats", "seats")
    visible = record.points[record.hit_order == 0]
    seats = fit_seats(record.points[idx], visible, cup_model.radius_mm, cfg.continuity_delta_mm, record.normals[idx])
    judge_normals = record.normals[idx] if cfg.profile == "paper" else seats.normals
    pts = record.points[idx]

    stage.start("access_filters", "access: per-candidate checks")
    t_access = time.perf_counter()
    soup = TriangleSoup.of(part)
    inside = inside_by_parity(caster) if part.watertight else None
    access = candidate_filters(pts, soup, screw_list, module, settings.table, settings.tool, inside=inside)
    access_s = time.perf_counter() - t_access
    stage.stop()

    usable = np.ones(idx.size, dtype=bool)
    stroke = cup_model.stroke_mm
    if cfg.table_z_mm is not None:
        ext = pts[:, 2] - cfg.table_z_mm - cup_model.base_height_mm
        usable = (ext >= -1e-9) & (ext <= cup_model.stroke_mm + 1e-9)
        stroke = math.inf
    if constrained:
        usable &= access.keep
        if cfg.table_z_mm is not None:
            usable &= (access.table_lo <= cfg.table_z_mm + 1e-9) & (cfg.table_z_mm <= access.table_hi + 1e-9)
    if not usable.any():
        raise NoCandidates(f"{part.source}: no candidate is left where a module fits ({access.counts()})")
    sub = np.flatnonzero(usable)
    lo = part.bounds[0]
    cells_xy = cell_of(pts[sub, :2], lo[:2], cfg.cell_side_mm)
    cells = cells_xy[:, 0] * (int(cells_xy[:, 1].max()) + 1) + cells_xy[:, 1]
    footprint = cfg.footprint_mm or cup_model.footprint_mm
    # The kernel keeps square bases apart; a rectangular base is kept apart by its longer pitch (conservative).
    base_side = float(max(module.base_pitch)) if constrained else 0.0
    space = SearchSpace(points=pts[sub], normals=judge_normals[sub], cells=cells.astype(np.int64), com=np.asarray(part.com, dtype=np.float64),
                        radius=cup_model.radius_mm, hull_rule=cfg.hull, spacing=cfg.spacing, footprint=footprint, stroke=stroke,
                        base_side=base_side)
    loads = screw_loads(part.mass_kg, part.com, screw_list)
    judge = Judge("point" if cfg.profile == "paper" else "compliance", loads, compliance_params(cup_model, cfg), cup_model.f_max_n)

    searches: dict[int, SearchOutcome] = {}
    ns = list(range(cfg.n_min, cfg.n_max + 1))
    start = time.perf_counter()
    for k, n in enumerate(ns):
        if n == 4 and any(holds(s.worst, cfg.press_n) for s in searches.values()):
            continue
        left = cfg.time_limit_s - (time.perf_counter() - start) if cfg.time_limit_s > 0 else 0.0
        share = 0.0 if cfg.time_limit_s <= 0 else max(0.2, left / (len(ns) - k))
        stage.start(f"search_{n}", f"{n}-module search")
        searches[n] = pl._map_outcome(search(space, judge, n, share), sub)
    stage.start("verdicts", "verdicts")
    by_n: dict[int, Configuration | None] = {}
    checks: dict[int, FixtureCheck | None] = {}
    t_checks = 0.0
    for n, res in searches.items():
        if res.config is None:
            by_n[n], checks[n] = None, None
            continue
        conf = pl._configuration(res, idx, pts, judge_normals, seats, part, screw_list, loads, cup_model, cfg)
        if constrained and cfg.table_z_mm is None:
            tz = centred_table_z(access.table_lo[res.config], access.table_hi[res.config])
            if not math.isfinite(tz):
                warnings.append(f"the best {n}-module configuration has no table height that clears every base: the search "
                                "checks the z-spread within the stroke, not the caps that parts over the bases set")
            if math.isfinite(tz) and not math.isclose(tz, conf.table_z_mm):
                conf = dataclasses.replace(conf, table_z_mm=tz, modules=pl._modules(conf.points, conf.normals, conf.record_index,
                                                                                     seats.flatness_mm[res.config], cup_model, tz))
        by_n[n] = conf
        t0 = time.perf_counter()
        checks[n] = check_configuration(conf.points, conf.table_z_mm, soup, screw_list, module, settings.table, settings.tool, inside,
                                        access.tools)
        t_checks += time.perf_counter() - t0
    stage.stop()
    stage.times["access_checks"] = t_checks
    chosen_n = pl._choose(by_n)
    warnings += pl._search_warnings(searches, by_n, chosen_n, cfg, cup_model, space, judge)
    chosen = checks.get(chosen_n) if chosen_n is not None else None
    if chosen is not None:
        warnings += [t.message for t in chosen.tools if not t.clear]
    result = Plan(part=part, screws=screw_list, cup=cup_model, config=cfg, record=record, seats=seats, by_n=by_n, searches=searches,
                  chosen_n=chosen_n, warnings=tuple(warnings), timings=stage.times)
    return AccessPlan(result, settings, constrained, access, checks, int(sub.size), access_s + t_checks, base_side)
