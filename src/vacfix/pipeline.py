"""The one function that knows the stage order: ``vacfix.plan``.

inputs (mesh, screws, cup) -> Steps 1-3 (candidates, the stage record) ->
cup seats -> admissible configurations (spacing, COM in the support region,
reach) -> the exact search per number of modules, by the profile's judge
-> all three models on each best configuration -> the fewest modules that
hold -> placement.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.access import (
    AccessSettings,
    CandidateAccess,
    FixtureCheck,
    TriangleSoup,
    candidate_filters,
    centred_table_z,
    check_configuration,
    inside_by_parity,
    module_for_cup,
)
from vacfix.assess import assess, compliance_params
from vacfix.candidates import find_candidates
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.seat import Seats, fit_seats
from vacfix.config import Config
from vacfix.errors import ConfigError, NoCandidates
from vacfix.inputs.cups import CupModel, load_cup
from vacfix.inputs.mesh import PosedMesh, load_mesh
from vacfix.inputs.screws import Screw, load_screws
from vacfix.models.loads import LoadCases, screw_loads
from vacfix.results import Configuration, Module, Plan, fmt_press
from vacfix.search.constraints import cell_of
from vacfix.search.exact import Judge, SearchOutcome, SearchSpace, search
from vacfix.search.key import holds

Progress = Callable[[str], None]


def profile_config(config: Config) -> Config:
    """The parameters a profile implies: ``paper`` uses SPEC's index tie rule for the 50-NN normals."""
    if config.profile == "paper" and config.knn_ties != "index":
        return config.replace(knn_ties="index")
    return config


def _inputs(mesh: str | Path | trimesh.Trimesh | PosedMesh, screws: str | Path | Sequence[Screw], cup: str | Path | CupModel,
            pose: dict[str, object], say: Progress) -> tuple[PosedMesh, tuple[Screw, ...], CupModel]:
    cup_model = load_cup(cup)
    mass_kg = pose.get("mass_kg")
    if isinstance(screws, (str, Path)):
        sf = load_screws(screws)
        screw_list = tuple(sf.screws)
        if mass_kg is None and sf.mass_kg is not None:
            mass_kg = sf.mass_kg
    else:
        screw_list = tuple(screws)
    if not screw_list:
        raise ConfigError("no screws given: pass --screws FILE with at least one screw")
    if isinstance(mesh, PosedMesh):
        return mesh, screw_list, cup_model
    say(f"loading {mesh if not isinstance(mesh, trimesh.Trimesh) else 'mesh'}")
    com = pose.get("com")
    part = load_mesh(mesh, units=str(pose["units"]), up=str(pose["up"]), transform=pose.get("transform"),  # type: ignore[arg-type]
                     mass_kg=mass_kg, com=None if com is None else np.asarray(com, dtype=np.float64),  # type: ignore[arg-type]
                     density_g_cm3=float(pose["density_g_cm3"]))  # type: ignore[arg-type]
    return part, screw_list, cup_model


def _screw_warnings(part: PosedMesh, screws: Sequence[Screw]) -> list[str]:
    lo, hi = part.bounds
    span = np.maximum(hi - lo, 1e-9)
    return [
        f"screw {s.id!r} at {np.round(s.position, 1).tolist()} is far outside the part's bounding box: "
        "check that screw positions are in the posed frame (after --units/--up)"
        for s in screws
        if np.any(s.position < lo - 0.25 * span) or np.any(s.position > hi + 0.25 * span)
    ]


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


class _Stage:
    """Wall time of the pipeline's stages, and the progress messages."""

    def __init__(self, say: Progress) -> None:
        self.say = say
        self.times: dict[str, float] = {}
        self._name = ""
        self._t = 0.0

    def start(self, name: str, message: str) -> None:
        self.stop()
        self._name, self._t = name, time.perf_counter()
        self.say(message)

    def stop(self) -> None:
        if self._name:
            self.times[self._name] = self.times.get(self._name, 0.0) + time.perf_counter() - self._t
            self._name = ""


def plan(
    mesh: str | Path | trimesh.Trimesh | PosedMesh,
    screws: str | Path | Sequence[Screw],
    *,
    config: Config | None = None,
    cup: str | Path | CupModel = "sgb10",
    units: str = "mm",
    up: str = "+Z",
    transform: NDArray[np.float64] | None = None,
    mass_kg: float | None = None,
    com: Sequence[float] | NDArray[np.float64] | None = None,
    density_g_cm3: float = 1.05,
    access: AccessSettings | None = None,
    progress: Progress | None = None,
) -> Plan:
    """Plan the fixture for one part: candidates, the exact search by the profile's judge, all verdicts.

    Args:
        mesh: a mesh file, an in-memory mesh (file units), or an already posed part.
        screws: a screw file or a sequence of :class:`~vacfix.inputs.screws.Screw`.
        config: parameters (defaults when None); ``config.profile`` picks the judge.
        cup: catalogue name, YAML file or :class:`~vacfix.inputs.cups.CupModel`.
        units, up, transform, mass_kg, com, density_g_cm3: see :func:`vacfix.load_mesh`.
        access: the modules' solids, the table and the screwdriver (defaults when None). In the
            default profile their collisions are constraints of the search; the paper profile
            plans collision-blind, as the paper does, and reports them.
        progress: called with a message as each stage starts and during the search.

    Returns:
        The plan; ``plan.chosen`` is the configuration to deploy.
    """
    cfg = profile_config(config or Config())
    stage = _Stage(progress or (lambda _m: None))
    part, screw_list, cup_model = _inputs(mesh, screws, cup, {"units": units, "up": up, "transform": transform, "mass_kg": mass_kg,
                                                              "com": com, "density_g_cm3": density_g_cm3}, stage.say)
    warnings = list(part.warnings) + _screw_warnings(part, screw_list)

    stage.start("candidates", "steps 1-3: candidates")
    caster = VerticalRayCaster(part.mesh.vertices, part.mesh.faces)
    record = find_candidates(part, cfg, cup_model, caster=caster, progress=stage.say)
    idx = record.candidate_index
    if idx.size == 0:
        raise NoCandidates(
            f"{part.source}: no contact candidate survives Steps 1-3 ({', '.join(f'{k} {v:,}' for k, v in record.counts().items())}): "
            "the underside has no sealable, level region below the COM; check --up, or relax --theta/--seal-ratio/--delta"
        )
    stage.start("seats", f"cup seats of {idx.size:,} candidates")
    visible = record.points[record.hit_order == 0]
    seats = fit_seats(record.points[idx], visible, cup_model.radius_mm, cfg.continuity_delta_mm, record.normals[idx])
    judge_normals = record.normals[idx] if cfg.profile == "paper" else seats.normals

    pts = record.points[idx]
    settings = access or AccessSettings(module=module_for_cup(cup_model, cup_model.module, f"cup {cup_model.name!r}, module"))
    constrained = cfg.profile != "paper" and settings.constrain
    stage.start("access", "access: columns, bases, table and tool paths per candidate")
    soup = TriangleSoup.of(part)
    inside = inside_by_parity(caster) if part.watertight else None
    acc = candidate_filters(pts, soup, screw_list, settings.module, settings.table, settings.tool, inside=inside)
    usable = acc.keep.copy() if constrained else np.ones(idx.size, dtype=bool)
    if constrained and not usable.any():
        raise NoCandidates(f"{part.source}: no candidate is left where a module fits ({', '.join(f'{k} {v:,}' for k, v in acc.counts().items())}): "
                           "check --table and the module geometry in the cup file")
    stroke = cup_model.stroke_mm
    if cfg.table_z_mm is not None:
        ext = pts[:, 2] - cfg.table_z_mm - cup_model.base_height_mm
        usable &= (ext >= -1e-9) & (ext <= cup_model.stroke_mm + 1e-9)
        if constrained:
            usable &= (acc.table_lo <= cfg.table_z_mm + 1e-9) & (cfg.table_z_mm <= acc.table_hi + 1e-9)
        stroke = math.inf
        if not usable.any():
            raise NoCandidates(
                f"with the table at z = {cfg.table_z_mm:g} mm no candidate is within the actuators' reach "
                f"(extension 0-{cup_model.stroke_mm:g} mm above a {cup_model.base_height_mm:g} mm base): "
                "drop --table-z to let vacfix place the table, or give another height"
            )
    sub = np.flatnonzero(usable)
    lo = part.bounds[0]
    cells_xy = cell_of(pts[sub, :2], lo[:2], cfg.cell_side_mm)
    cells = cells_xy[:, 0] * (int(cells_xy[:, 1].max()) + 1) + cells_xy[:, 1]
    footprint = cfg.footprint_mm or cup_model.footprint_mm
    # Square bases are kept apart by the kernel; a rectangular one by its longer pitch (conservative).
    base_side = float(max(settings.module.base_pitch)) if constrained else 0.0
    space = SearchSpace(points=pts[sub], normals=judge_normals[sub], cells=cells.astype(np.int64), com=np.asarray(part.com, dtype=np.float64),
                        radius=cup_model.radius_mm, hull_rule=cfg.hull, spacing=cfg.spacing, footprint=footprint, stroke=stroke,
                        base_side=base_side)
    loads = screw_loads(part.mass_kg, part.com, screw_list)
    judge = Judge("point" if cfg.profile == "paper" else "compliance", loads, compliance_params(cup_model, cfg), cup_model.f_max_n)

    searches: dict[int, SearchOutcome] = {}
    ns = list(range(cfg.n_min, cfg.n_max + 1))
    start = time.perf_counter()
    weights = {1: 0.5, 2: 1.0, 3: 2.5, 4: 2.5}  # more modules, more configurations: a larger share of the time limit
    for k, n in enumerate(ns):
        if n == 4 and any(holds(s.worst, cfg.press_n) for s in searches.values()):
            continue  # four modules only where fewer cannot hold
        left = cfg.time_limit_s - (time.perf_counter() - start) if cfg.time_limit_s > 0 else 0.0
        share = 0.0 if cfg.time_limit_s <= 0 else max(0.2, left * weights[n] / sum(weights[m] for m in ns[k:]))
        stage.start(f"search_{n}", f"{n}-module search over {sub.size:,} candidates ({judge.kind} judge)")
        # Under a time limit, an n that cannot hold is decided once its bound is below the press;
        # its time goes to the larger n. To proof (time limit 0) every n runs to the end.
        decided = cfg.press_n if cfg.time_limit_s > 0 and n < ns[-1] else None
        res = search(space, judge, n, share, progress=stage.say, max_expansions=cfg.search_budget, decided_below=decided)
        searches[n] = _map_outcome(res, sub)
    stage.start("verdicts", "all three models on the best configurations")
    by_n: dict[int, Configuration | None] = {}
    for n, res in searches.items():
        by_n[n] = None if res.config is None else _configuration(res, idx, pts, judge_normals, seats, part, screw_list, loads, cup_model, cfg)
    stage.start("access_checks", "access: the best configurations' modules and the tool paths")
    for n, conf in by_n.items():
        if conf is not None:
            by_n[n] = _with_access(conf, acc, seats, cup_model, cfg, soup, screw_list, settings, inside, constrained, warnings)
    stage.stop()
    chosen_n = _choose(by_n)
    warnings += _search_warnings(searches, by_n, chosen_n, cfg, cup_model, space, judge)
    chosen = by_n.get(chosen_n) if chosen_n is not None else None
    if chosen is not None and chosen.access is not None:
        warnings += [t.message for t in chosen.access.tools if not t.clear]
        if not constrained and chosen.access.collides:
            who = "the paper profile plans" if cfg.profile == "paper" else "--no-access planned"
            fix = "the default profile avoids that" if cfg.profile == "paper" else "drop --no-access to avoid it"
            warnings.append(f"{who} collision-blind, and the plan collides (see the access section): {fix}")
    return Plan(part=part, screws=screw_list, cup=cup_model, config=cfg, record=record, seats=seats, by_n=by_n, searches=searches,
                chosen_n=chosen_n, warnings=tuple(warnings), timings=stage.times, access=acc, access_settings=settings,
                searched=int(sub.size))


def _with_access(conf: Configuration, acc: CandidateAccess, seats: Seats, cup: CupModel, cfg: Config, soup: TriangleSoup,
                 screws: tuple[Screw, ...], settings: AccessSettings, inside: object, constrained: bool, warnings: list[str]) -> Configuration:
    """The configuration at the table height its bases allow, with its fixture and tool checks."""
    rows = conf.search.config
    assert rows is not None
    if constrained and cfg.table_z_mm is None:
        tz = centred_table_z(acc.table_lo[rows], acc.table_hi[rows])
        if not math.isfinite(tz):
            warnings.append(f"the best {conf.n}-module configuration has no table height that clears every base under the part")
        elif not math.isclose(tz, conf.table_z_mm):
            conf = dataclasses.replace(conf, table_z_mm=tz, modules=_modules(conf.points, conf.normals, conf.record_index,
                                                                             seats.flatness_mm[rows], cup, tz))
    check: FixtureCheck = check_configuration(conf.points, conf.table_z_mm, soup, screws, settings.module, settings.table, settings.tool,
                                              inside, acc.tools)  # type: ignore[arg-type]
    return dataclasses.replace(conf, access=check)


def _map_outcome(res: SearchOutcome, sub: NDArray[np.int64]) -> SearchOutcome:
    """The outcome with its configuration as indices into all candidates (not the usable subset)."""
    if res.config is None:
        return res
    return SearchOutcome(res.n, np.sort(sub[res.config]), res.worst, res.margin, res.bound, res.proven, res.time_s, res.counts)


def _configuration(res: SearchOutcome, idx: NDArray[np.int64], pts: NDArray[np.float64], normals: NDArray[np.float64], seats: Seats,
                   part: PosedMesh, screws: tuple[Screw, ...], loads: LoadCases, cup: CupModel, cfg: Config) -> Configuration:
    assert res.config is not None
    rows = res.config
    p, nrm = pts[rows], normals[rows]
    verdicts, curves = assess(p, nrm, part.com, screws, loads, cup, cfg)
    table_z = _table_z(p, cup, cfg.table_z_mm)
    return Configuration(
        n=res.n, record_index=idx[rows], points=p, normals=nrm, margin=res.margin, table_z_mm=table_z,
        modules=_modules(p, nrm, idx[rows], seats.flatness_mm[rows], cup, table_z), verdicts=verdicts,
        point_alpha=curves["point_alpha"], point_beta=curves["point_beta"], cup_alpha=curves["cup_alpha"], cup_beta=curves["cup_beta"],
        search=res,
    )


def _choose(by_n: dict[int, Configuration | None]) -> int | None:
    """Fewest modules that hold every screw; otherwise the best worst screw, then margin, then fewer modules."""
    found = {n: c for n, c in by_n.items() if c is not None}
    holding = [n for n, c in sorted(found.items()) if c.holds_all]
    if holding:
        return holding[0]
    if not found:
        return None
    return max(found, key=lambda n: (found[n].worst_threshold, found[n].margin, -n))


def _search_warnings(searches: dict[int, SearchOutcome], by_n: dict[int, Configuration | None], chosen_n: int | None, cfg: Config,
                     cup: CupModel, space: SearchSpace, judge: Judge) -> list[str]:
    out: list[str] = []
    for n, res in searches.items():
        if not res.proven and res.config is not None:
            by_budget = cfg.search_budget is not None and res.counts.get("expanded", 0) >= cfg.search_budget
            if cfg.time_limit_s > 0 and res.bound < cfg.press_n and not by_budget and n < max(searches):
                out.append(f"the {n}-module search stopped once no {n}-module configuration could hold at {cfg.press_n:g} N "
                           f"(bound {fmt_press(res.bound)} N; best found {fmt_press(res.worst)} N, after {res.time_s:.1f} s): "
                           f"{n} modules are ruled out; --time-limit 0 finds the exact best {n}-module configuration")
                continue
            why = (f"at its search budget of {cfg.search_budget:,} node tuples" if by_budget
                   else f"at its time limit after {res.time_s:.1f} s")
            fix = "without --search-budget and with --time-limit 0" if by_budget else "with --time-limit 0"
            if math.isinf(res.bound) and not math.isinf(res.worst):
                bound = f"the bound is still 'never fails' (some {n}-module configuration might hold at any press)"
            else:
                bound = f"no {n}-module configuration holds more than {fmt_press(res.bound)} N (gap {fmt_press(res.gap)} N)"
            out.append(f"the {n}-module search stopped {why}: the best found holds to {fmt_press(res.worst)} N and {bound}; "
                       f"rerun {fix} to prove the optimum")
        if res.config is None:
            out.append(_why_none(n, cfg, cup, space, judge) if res.proven else
                       f"the {n}-module search found no admissible configuration before it stopped, and proved none impossible: "
                       f"rerun with --time-limit 0 to decide")
    chosen = by_n.get(chosen_n) if chosen_n is not None else None
    if chosen is not None:
        for m, extra in ((n, r) for n, r in searches.items() if n < chosen.n):
            if not extra.proven and holds(extra.bound, cfg.press_n) and not holds(extra.worst, cfg.press_n):
                out.append(f"{m} modules might still hold: the {m}-module search stopped with a bound of {fmt_press(extra.bound)} N "
                           f">= {cfg.press_n:g} N; rerun with --time-limit 0 to decide")
        if not chosen.holds_all:
            out += _reach_note(chosen.n, cfg, cup, space, judge)
            detail = ", ".join(f"{v.screw.id} ({v.verdict.limit or 'fails'} at {fmt_press(v.threshold)} N)" for v in chosen.failing)
            out.append(f"no configuration of {cfg.n_min}-{cfg.n_max} modules holds every screw at {cfg.press_n:g} N "
                       f"({'point model' if judge.kind == 'point' else 'compliance judge'}); the best ({chosen.n} modules) fails screw(s) {detail}")
    return out


def _reach_note(n: int, cfg: Config, cup: CupModel, space: SearchSpace, judge: Judge) -> list[str]:
    """When nothing within the stroke holds: does a configuration beyond it? Say so."""
    if not math.isfinite(space.stroke) or space.points.size == 0 or float(np.ptp(space.points[:, 2])) <= space.stroke:
        return []
    free = search(SearchSpace(space.points, space.normals, space.cells, space.com, space.radius, space.hull_rule, space.spacing,
                              space.footprint, math.inf), judge, n, 2.0)
    if free.config is None or not holds(free.worst, cfg.press_n):
        return []
    spread = float(np.ptp(space.points[free.config, 2]))
    return [f"a {n}-module configuration that holds every screw exists, but its contacts span {spread:.1f} mm in height, beyond "
            f"the actuators' {cup.stroke_mm:g} mm stroke, so no table height reaches all of them: use longer actuators "
            "(stroke_mm in a cup file) to use it"]


def _why_none(n: int, cfg: Config, cup: CupModel, space: SearchSpace, judge: Judge) -> str:
    """Plain words for 'no admissible n-module configuration'."""
    if cfg.spacing == "cells":
        k = int(np.unique(space.cells).size)
        if k < n:
            return (f"no {n}-module configuration: the candidates occupy only {k} cell(s) of {cfg.cell_side_mm:.1f} mm "
                    f"(one module per cell), so at most {k} modules fit at this spacing")
    spread = float(np.ptp(space.points[:, 2])) if space.points.size else 0.0
    if math.isfinite(space.stroke) and spread > space.stroke:
        free = search(SearchSpace(space.points, space.normals, space.cells, space.com, space.radius, space.hull_rule, space.spacing,
                                  space.footprint, math.inf), judge, n, 2.0)
        if free.config is not None:
            zs = space.points[free.config, 2]
            return (f"no {n}-module configuration is within the actuators' reach: the only ones that put the COM inside their "
                    f"support region span {np.ptp(zs):.1f} mm in height, more than the {cup.stroke_mm:g} mm stroke; "
                    "use longer actuators (a cup file with a larger stroke_mm) or fewer modules")
    return f"no {n}-module configuration puts the COM inside its support region at this spacing"
