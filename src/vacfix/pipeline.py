"""The one function that knows the stage order: ``vacfix.plan``.

inputs (mesh, screws, cup) -> Steps 1-3 (candidates, the stage record) ->
cup seats -> admissible configurations (spacing, COM in the support region,
reach) -> the exact search per number of modules, by the profile's judge
-> all three models on each best configuration -> the fewest modules that
hold -> placement.

The steps from the final candidates on (the search space, the time share of
each n, verdicts and access checks) are :mod:`vacfix.selection`'s, which
``--robust`` (:mod:`vacfix.robust.plan`) uses as well.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.access import AccessSettings, candidate_filters, module_for_cup
from vacfix.assess import compliance_params
from vacfix.candidates import find_candidates
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.record import StageRecord
from vacfix.candidates.seat import fit_seats
from vacfix.config import Config
from vacfix.errors import ConfigError, NoCandidates
from vacfix.inputs.cups import CupModel, load_cup
from vacfix.inputs.mesh import PosedMesh, load_mesh
from vacfix.inputs.screws import Screw, load_screws
from vacfix.results import Configuration, Plan, fmt_press
from vacfix.search.exact import Judge, SearchOutcome, SearchSpace, search
from vacfix.search.key import holds
from vacfix.selection import (
    Selection,
    Solids,
    TimeShare,
    map_outcome,
    screw_warnings,
    search_each_n,
    search_space,
    verdicts,
    with_access,
)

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
    warnings = list(part.warnings) + screw_warnings(part, screw_list)
    record, sel, solids = _candidates(part, screw_list, cup_model, cfg, access, stage)
    space, sub = search_space(sel)
    judge = Judge("point" if cfg.profile == "paper" else "compliance", sel.loads, compliance_params(cup_model, cfg), cup_model.f_max_n)
    searches = _searches(space, sub, judge, cfg, stage)
    by_n = _configurations(sel, searches, solids, warnings, stage)
    stage.stop()
    chosen_n = _choose(by_n)
    warnings += _search_warnings(searches, by_n, chosen_n, cfg, cup_model, space, judge)
    warnings += _chosen_warnings(by_n.get(chosen_n) if chosen_n is not None else None, cfg, sel.constrained)
    return Plan(part=part, screws=screw_list, cup=cup_model, config=cfg, record=record, seats=sel.seats, by_n=by_n, searches=searches,
                chosen_n=chosen_n, warnings=tuple(warnings), timings=stage.times, access=sel.access, access_settings=sel.settings,
                searched=int(sub.size))


def _candidates(part: PosedMesh, screws: tuple[Screw, ...], cup: CupModel, cfg: Config, access: AccessSettings | None,
                stage: _Stage) -> tuple[StageRecord, Selection, Solids]:
    """Steps 1-3, the cup seats of the final candidates and their access checks."""
    stage.start("candidates", "steps 1-3: candidates")
    caster = VerticalRayCaster(part.mesh.vertices, part.mesh.faces)
    record = find_candidates(part, cfg, cup, caster=caster, progress=stage.say)
    idx = record.candidate_index
    if idx.size == 0:
        raise NoCandidates(
            f"{part.source}: no contact candidate survives Steps 1-3 ({', '.join(f'{k} {v:,}' for k, v in record.counts().items())}): "
            "the underside has no sealable, level region below the COM; check --up, or relax --theta/--seal-ratio/--delta"
        )
    stage.start("seats", f"cup seats of {idx.size:,} candidates")
    visible = record.points[record.hit_order == 0]
    seats = fit_seats(record.points[idx], visible, cup.radius_mm, cfg.continuity_delta_mm, record.normals[idx])
    settings = access or AccessSettings(module=module_for_cup(cup, cup.module, f"cup {cup.name!r}, module"))
    stage.start("access", "access: columns, bases, table and tool paths per candidate")
    solids = Solids.of(part, caster)
    acc = candidate_filters(record.points[idx], solids.soup, screws, settings.module, settings.table, settings.tool, inside=solids.inside)
    return record, Selection.of(part, screws, cup, cfg, record, seats, acc, settings), solids


def _searches(space: SearchSpace, sub: NDArray[np.int64], judge: Judge, cfg: Config, stage: _Stage) -> dict[int, SearchOutcome]:
    """The exact search of each n, its configuration as indices into all final candidates."""

    def one(n: int, share: TimeShare) -> SearchOutcome:
        stage.start(f"search_{n}", f"{n}-module search over {sub.size:,} candidates ({judge.kind} judge)")
        res = search(space, judge, n, share.seconds, progress=stage.say, max_expansions=cfg.search_budget,
                     decided_below=share.decided_below, lent_s=share.lent_s)
        return map_outcome(res, sub)

    return search_each_n(cfg, one, lambda s: s.worst)


def _configurations(sel: Selection, searches: dict[int, SearchOutcome], solids: Solids, warnings: list[str],
                    stage: _Stage) -> dict[int, Configuration | None]:
    """Each search's configuration with all three models' verdicts, then its fixture and tool checks."""
    stage.start("verdicts", "all three models on the best configurations")
    by_n: dict[int, Configuration | None] = {}
    for n, res in searches.items():
        by_n[n] = None if res.config is None else verdicts(sel, res)
    stage.start("access_checks", "access: the best configurations' modules and the tool paths")
    for n, conf in by_n.items():
        if conf is not None:
            by_n[n] = with_access(sel, conf, solids, warnings)
    return by_n


def _chosen_warnings(chosen: Configuration | None, cfg: Config, constrained: bool) -> list[str]:
    """The chosen configuration's blocked tool paths, and its collisions when the search did not avoid them."""
    if chosen is None or chosen.access is None:
        return []
    out = [t.message for t in chosen.access.tools if not t.clear]
    if not constrained and chosen.access.collides:
        who = "the paper profile plans" if cfg.profile == "paper" else "--no-access planned"
        fix = "the default profile avoids that" if cfg.profile == "paper" else "drop --no-access to avoid it"
        out.append(f"{who} collision-blind, and the plan collides (see the access section): {fix}")
    return out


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
    free = search(_beyond_reach(space), judge, n, 2.0)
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
        free = search(_beyond_reach(space), judge, n, 2.0)
        if free.config is not None:
            zs = space.points[free.config, 2]
            return (f"no {n}-module configuration is within the actuators' reach: the only ones that put the COM inside their "
                    f"support region span {np.ptp(zs):.1f} mm in height, more than the {cup.stroke_mm:g} mm stroke; "
                    "use longer actuators (a cup file with a larger stroke_mm) or fewer modules")
    return f"no {n}-module configuration puts the COM inside its support region at this spacing"


def _beyond_reach(space: SearchSpace) -> SearchSpace:
    """The space without the actuators' reach (any z-spread; the bases' rule at its default), for the notes on reach."""
    return SearchSpace(points=space.points, normals=space.normals, cells=space.cells, com=space.com, radius=space.radius,
                       hull_rule=space.hull_rule, spacing=space.spacing, footprint=space.footprint, stroke=math.inf)
