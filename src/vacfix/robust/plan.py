"""A whole plan over the uncertainty set: whether the nominal plan is robust, and ``--robust``, the plan chosen by its worst case.

* :func:`assess_plan` (what every ``vacfix plan`` does): each best
  configuration of a nominal plan assessed over the set (nominal and
  worst-case first-limit press per screw, the driver; the COM polygons of the
  chosen one), and :func:`~vacfix.robust.choose.choose_robust`'s sentences:
  is the plan robust, and if not, how many modules are.
* :func:`plan_robust` (``vacfix plan --robust``): the nominal pipeline
  (:func:`vacfix.pipeline.plan`, unchanged), then the robust search
  (:func:`~vacfix.robust.search.search_robust`) of each n on the very search
  space the nominal search used, the configurations it finds verdicted and
  access-checked as the pipeline does, and the plan chosen by the worst case
  over the set: the fewest modules whose worst case holds every screw.

Both return a :class:`Robustness`, the record plan.json's ``robustness``
section holds (:mod:`vacfix.io.plan_file` writes and reads it).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.config import Config
from vacfix.errors import ConfigError
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import PosedMesh
from vacfix.inputs.screws import Screw
from vacfix.robust.cases import robust_params, vertex_loads
from vacfix.robust.choose import choose_robust
from vacfix.robust.polygon import com_polygon
from vacfix.robust.search import RobustSearch, search_robust
from vacfix.robust.uncertainty import UncertaintySet
from vacfix.robust.worst import RobustAssessment, assess_robust
from vacfix.search.exact import SearchSpace
from vacfix.search.key import holds

Progress = Callable[[str], None]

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
            return f"the {n}-module plan is robust: every screw holds {a.press_n:g} N over the whole uncertainty set (worst screw {_fmt(a.worst_n)} N)"
        if a.holds_nominal:
            return (f"the {n}-module plan holds only at the nominal point: its worst screw over the uncertainty set holds "
                    f"{_fmt(a.worst_n)} N of the {a.press_n:g} N")
        return f"the {n}-module plan does not hold even at the nominal point; over the uncertainty set its worst screw holds {_fmt(a.worst_n)} N"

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


def _fmt(v: float) -> str:
    return "never" if not math.isfinite(v) else f"{v:.2f}"


def _kind(config: Config) -> str:
    return "point" if config.profile == "paper" else "compliance"


def check_uncertainty(uset: UncertaintySet, cup: CupModel, config: Config) -> None:
    """Refuse a set the judge cannot take (the plan's mu outside mu_range, a COM region that alone uses the 'moves'
    tolerance) before any work.

    Raises:
        ConfigError: naming the flag and the fix.
    """
    if _kind(config) == "compliance":
        from vacfix.assess import compliance_params

        robust_params(compliance_params(cup, config), uset)


def fit_mu_range(uset: UncertaintySet, mu: float) -> UncertaintySet:
    """The set with its mu_range widened to hold the plan's mu (for the default set under a --mu outside it)."""
    if uset.mu_range is None or uset.mu_range[0] <= mu <= uset.mu_range[1]:
        return uset
    return dataclasses.replace(uset, mu_range=(min(uset.mu_range[0], mu), max(uset.mu_range[1], mu)))


def _assess_all(configs: dict[int, Any], part: PosedMesh, screws: Sequence[Screw], cup: CupModel, config: Config, uset: UncertaintySet,
                seed: int) -> dict[int, RobustAssessment | None]:
    return {n: (None if c is None else assess_robust(c.points, c.normals, part.com, part.mass_kg, screws, cup, config, uset,
                                                     polygon=False, seed=seed))
            for n, c in configs.items()}


def with_polygons(a: RobustAssessment, points: NDArray[np.float64], normals: NDArray[np.float64], part: PosedMesh,
                  screws: Sequence[Screw], cup: CupModel, config: Config) -> RobustAssessment:
    """The assessment with its COM robustness polygons (others at their worst, others nominal)."""
    from vacfix.assess import compliance_params

    kind = _kind(config)
    prm = compliance_params(cup, config)
    args = (kind, points, normals, part.com, part.mass_kg, screws, prm, cup.f_max_n, config.press_n, a.uncertainty)
    t0 = time.perf_counter()
    poly, poly_nominal = com_polygon(*args, others="worst"), com_polygon(*args, others="nominal")
    samples = {**a.samples, "polygon_directions": a.uncertainty.polygon_directions}
    notes = (*a.notes, "COM polygons: at the plan's placement and the nominal stiffness ratio")
    return dataclasses.replace(a, polygon=poly, polygon_nominal=poly_nominal, samples=samples, notes=notes,
                               time_s=a.time_s + time.perf_counter() - t0)


def _hints(robust_n: int | None, config: Config, mode: str, found: bool) -> list[str]:
    out = []
    if robust_n is None and found:
        if config.n_max < 4:
            out.append(f"more modules may hold over the set: rerun with --nmax {config.n_max + 1}"
                       + (" and --robust" if mode == "report" else ""))
        out.append("or narrow the tolerances that drive the worst case (--uncertainty FILE, --com-tol, --mass-tol, ...) "
                   "where the part is known better")
    return out


def robustness_warnings(chosen: RobustAssessment | None, messages: Sequence[str]) -> list[str]:
    """The sentence for the plan's warnings when its configuration fails within the tolerances (none when it is robust)."""
    if chosen is None or chosen.holds_worst or not messages:
        return []
    return [messages[0]]


def assess_plan(plan: Any, uset: UncertaintySet | None = None, *, seed: int = 0, progress: Progress | None = None) -> Robustness:
    """Whether a nominal plan is robust: each of its configurations over the set, the chosen one with its COM polygons.

    Args:
        plan: a :class:`vacfix.results.Plan`.
        uset: the set (default: :class:`UncertaintySet`'s defaults, mu_range widened to the plan's mu if needed).
        seed: for the placement draws.
        progress: called with a message.
    """
    t0 = time.perf_counter()
    u = uset if uset is not None else fit_mu_range(UncertaintySet(), plan.config.mu)
    if progress is not None:
        progress(f"robustness: the plan's configurations over the uncertainty set ({u.describe()})")
    by = _assess_all(plan.by_n, plan.part, plan.screws, plan.cup, plan.config, u, seed)
    n = plan.chosen_n
    if n is not None and by.get(n) is not None:
        c = plan.by_n[n]
        by[n] = with_polygons(by[n], c.points, c.normals, plan.part, plan.screws, plan.cup, plan.config)  # type: ignore[arg-type]
    choice = choose_robust(by, n)
    robust_n = min((k for k, a in by.items() if a is not None and a.holds_worst), default=None)
    messages = list(choice.messages)
    chosen = by.get(n) if n is not None else None
    if chosen is not None and not chosen.holds_worst:
        if robust_n is None or robust_n > (n or 0):
            messages.append("rerun with --robust to choose the configuration by its worst case over the set")
        messages += _hints(robust_n, plan.config, "report", True)
    return Robustness(uncertainty=u, mode="report", assessments=by, chosen_n=n, robust_n=robust_n, nominal_n=n,
                      messages=tuple(messages), time_s=time.perf_counter() - t0)


# --- --robust -----------------------------------------------------------------------------------------


def search_space(plan: Any) -> tuple[SearchSpace, NDArray[np.int64], NDArray[np.float64]]:
    """The search space :func:`vacfix.pipeline.plan` searched, rebuilt from its plan (the test
    ``test_search_space_is_the_pipelines`` holds the two together).

    Returns:
        The space, ``sub`` (its candidates as indices into the final candidates) and the judge's normals of every final candidate.
    """
    from vacfix.search.constraints import cell_of

    cfg, cup, part, record, seats = plan.config, plan.cup, plan.part, plan.record, plan.seats
    idx = record.candidate_index
    judge_normals = record.normals[idx] if cfg.profile == "paper" else seats.normals
    pts = record.points[idx]
    settings = plan.access_settings
    constrained = cfg.profile != "paper" and settings is not None and settings.constrain
    acc = plan.access
    usable = acc.keep.copy() if constrained else np.ones(idx.size, dtype=bool)
    stroke = cup.stroke_mm
    if cfg.table_z_mm is not None:
        ext = pts[:, 2] - cfg.table_z_mm - cup.base_height_mm
        usable &= (ext >= -1e-9) & (ext <= cup.stroke_mm + 1e-9)
        if constrained:
            usable &= (acc.table_lo <= cfg.table_z_mm + 1e-9) & (cfg.table_z_mm <= acc.table_hi + 1e-9)
        stroke = math.inf
    sub = np.flatnonzero(usable).astype(np.int64)
    cells_xy = cell_of(pts[sub, :2], part.bounds[0][:2], cfg.cell_side_mm)
    cells = cells_xy[:, 0] * (int(cells_xy[:, 1].max()) + 1) + cells_xy[:, 1]
    base_side = float(max(settings.module.base_pitch)) if constrained else 0.0
    space = SearchSpace(points=pts[sub], normals=judge_normals[sub], cells=cells.astype(np.int64), com=np.asarray(part.com, dtype=np.float64),
                        radius=cup.radius_mm, hull_rule=cfg.hull, spacing=cfg.spacing, footprint=cfg.footprint_mm or cup.footprint_mm,
                        stroke=stroke, base_side=base_side)
    return space, sub, judge_normals


def _robust_searches(space: SearchSpace, plan: Any, uset: UncertaintySet, say: Progress) -> dict[int, RobustSearch]:
    """Each n's robust search, sharing the time limit as the nominal searches do (four modules only where fewer do not hold)."""
    from vacfix.assess import compliance_params

    cfg, cup, part = plan.config, plan.cup, plan.part
    kind = _kind(cfg)
    params = compliance_params(cup, cfg)
    prm = robust_params(params, uset) if kind == "compliance" else params
    vl = vertex_loads(part.mass_kg, part.com, plan.screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))
    ns = list(range(cfg.n_min, cfg.n_max + 1))
    weights = {1: 0.5, 2: 1.0, 3: 2.5, 4: 2.5}
    out: dict[int, RobustSearch] = {}
    start = time.perf_counter()
    for k, n in enumerate(ns):
        if n == 4 and any(holds(s.outcome.worst, cfg.press_n) for s in out.values()):
            continue
        left = cfg.time_limit_s - (time.perf_counter() - start) if cfg.time_limit_s > 0 else 0.0
        share = 0.0 if cfg.time_limit_s <= 0 else max(0.2, left * weights[n] / sum(weights[m] for m in ns[k:]))
        say(f"robust {n}-module search over {space.points.shape[0]:,} candidates and {vl.n_cases:,} load cases")
        # As the nominal searches: under a time limit an n whose bound falls below the press is decided (none holds over the set).
        decided = cfg.press_n if cfg.time_limit_s > 0 and n < ns[-1] else None
        out[n] = search_robust(space, kind, vl, prm, cup.f_max_n, n, share, say, max_expansions=cfg.search_budget, decided_below=decided)
    return out


def _search_warnings(searches: dict[int, RobustSearch], cfg: Config) -> list[str]:
    out = []
    for n, rs in searches.items():
        o = rs.outcome
        if o.config is None and o.proven:
            out.append(f"no {n}-module configuration is admissible for the robust search")
        elif o.config is None:
            why = "search budget" if cfg.search_budget is not None and cfg.time_limit_s <= 0 else "time limit"
            out.append(f"the robust {n}-module search found no configuration within its {why}: the {n}-module configuration "
                       "assessed is the nominal search's; rerun with a larger --time-limit (or --search-budget)")
        elif not o.proven and cfg.time_limit_s > 0 and o.bound < cfg.press_n and n < max(searches):
            out.append(f"the robust {n}-module search stopped once no {n}-module configuration could hold {cfg.press_n:g} N over the set "
                       f"(bound {_fmt(o.bound)} N at its load vertices): {n} modules are ruled out")
        elif not o.proven:
            out.append(f"the robust {n}-module search stopped before its proof: the best found holds {_fmt(o.worst)} N at every load "
                       f"vertex of the set and no {n}-module configuration holds more than {_fmt(o.bound)} N there; rerun with "
                       "--time-limit 0 (and no --search-budget) to prove the optimum")
    return out


def plan_robust(
    mesh: str | Path | trimesh.Trimesh | PosedMesh,
    screws: str | Path | Sequence[Screw],
    *,
    uncertainty: UncertaintySet | None = None,
    config: Config | None = None,
    cup: str | Path | CupModel = "sgb10",
    units: str = "mm",
    up: str = "+Z",
    transform: NDArray[np.float64] | None = None,
    mass_kg: float | None = None,
    com: Sequence[float] | NDArray[np.float64] | None = None,
    density_g_cm3: float = 1.05,
    access: Any = None,
    progress: Progress | None = None,
    seed: int = 0,
) -> tuple[Any, Robustness]:
    """``--robust``: the plan chosen by its worst case over the uncertainty set, and its :class:`Robustness`.

    Takes :func:`vacfix.pipeline.plan`'s arguments and the set. Runs the nominal
    plan first (its n is what the messages compare against), then the robust
    search of each n on the same search space, then picks the fewest modules
    whose worst case holds every screw (else the best worst case). The plan's
    ``by_n`` and ``searches`` are the robust search's, ``timings['robust']``
    its cost over the nominal plan.

    Raises:
        ConfigError: a set the judge cannot take (see :func:`check_uncertainty`).
    """
    from vacfix import pipeline
    from vacfix.access import TriangleSoup, inside_by_parity
    from vacfix.candidates.raycast import VerticalRayCaster
    from vacfix.models.loads import screw_loads

    uset = uncertainty or UncertaintySet()
    say = progress or (lambda _m: None)
    nominal = pipeline.plan(mesh, screws, config=config, cup=cup, units=units, up=up, transform=transform, mass_kg=mass_kg, com=com,
                            density_g_cm3=density_g_cm3, access=access, progress=progress)
    cfg, cup_model, part, scr = nominal.config, nominal.cup, nominal.part, nominal.screws
    check_uncertainty(uset, cup_model, cfg)
    t0 = time.perf_counter()
    space, sub, judge_normals = search_space(nominal)
    searches = _robust_searches(space, nominal, uset, say)

    say("robust: the configurations found, verdicts and access checks")
    idx = nominal.record.candidate_index
    pts = nominal.record.points[idx]
    loads = screw_loads(part.mass_kg, part.com, scr)
    settings = nominal.access_settings
    constrained = cfg.profile != "paper" and settings.constrain
    warnings = list(part.warnings) + pipeline._screw_warnings(part, scr)
    soup = inside = None
    by_n: dict[int, Any] = {}
    outcomes = {}
    for n, rs in searches.items():
        res = pipeline._map_outcome(rs.outcome, sub)
        outcomes[n] = res
        if res.config is None:
            by_n[n] = None
            if not res.proven and nominal.by_n.get(n) is not None:  # stopped before finding one: the nominal search's is admissible
                by_n[n], outcomes[n] = nominal.by_n[n], nominal.searches[n]
            continue
        same = nominal.by_n.get(n)
        if same is not None and np.array_equal(same.record_index, idx[res.config]):
            by_n[n] = dataclasses.replace(same, search=res)  # the nominal search's configuration: already verdicted and checked
            continue
        conf = pipeline._configuration(res, idx, pts, judge_normals, nominal.seats, part, scr, loads, cup_model, cfg)
        if soup is None:
            soup = TriangleSoup.of(part)
            inside = inside_by_parity(VerticalRayCaster(part.mesh.vertices, part.mesh.faces)) if part.watertight else None
        by_n[n] = pipeline._with_access(conf, nominal.access, nominal.seats, cup_model, cfg, soup, scr, settings, inside, constrained, warnings)
    say("robust: every configuration over the uncertainty set")
    by = _assess_all(by_n, part, scr, cup_model, cfg, uset, seed)
    choice = choose_robust(by)
    pick = choice.n
    if pick is not None and by.get(pick) is not None:
        c = by_n[pick]
        by[pick] = with_polygons(by[pick], c.points, c.normals, part, scr, cup_model, cfg)  # type: ignore[arg-type]
    robust_n = min((k for k, a in by.items() if a is not None and a.holds_worst), default=None)

    nominal_n = nominal.chosen_n
    nom = None
    nom_points = None
    if nominal_n is not None and nominal.chosen is not None:
        nc = nominal.chosen
        found = [k for k, c in by_n.items() if c is not None and np.array_equal(c.record_index, nc.record_index)]
        if found:
            nom = by[found[0]]  # the robust search found the nominal configuration too: assessed already
        else:
            nom = assess_robust(nc.points, nc.normals, part.com, part.mass_kg, scr, cup_model, cfg, uset, polygon=False, seed=seed)
        nom_points = np.asarray(nc.points, dtype=np.float64)
    messages = list(choice.messages)
    messages += _versus_nominal(nom, nominal_n, by.get(pick) if pick is not None else None, pick)
    messages += _hints(robust_n, cfg, "robust", any(a is not None for a in by.values()))

    chosen = by_n.get(pick) if pick is not None else None
    warnings += _search_warnings(searches, cfg)
    if chosen is not None and chosen.access is not None:
        warnings += [t.message for t in chosen.access.tools if not t.clear]
    warnings += robustness_warnings(by.get(pick) if pick is not None else None, messages)
    records = {}
    for k, rs in searches.items():
        o = rs.outcome
        records[k] = {"key_n": _num(o.worst), "bound_n": _num(o.bound), "proven": o.proven, "time_s": round(o.time_s, 3), **rs.to_dict()}
    elapsed = time.perf_counter() - t0
    timings = {**nominal.timings, "robust": elapsed}
    plan = dataclasses.replace(nominal, by_n=by_n, searches=outcomes, chosen_n=pick, warnings=tuple(warnings), timings=timings)
    rob = Robustness(uncertainty=uset, mode="robust", assessments=by, chosen_n=pick, robust_n=robust_n, nominal_n=nominal_n, nominal=nom,
                     nominal_points=nom_points, messages=tuple(messages), searches=records, time_s=elapsed)
    return plan, rob


def _num(v: float) -> float | None:
    return None if not math.isfinite(v) else round(float(v), 6)


def _versus_nominal(nom: RobustAssessment | None, nominal_n: int | None, chosen: RobustAssessment | None, n: int | None) -> list[str]:
    """What the robust plan changes against the nominal one, in a sentence."""
    if nom is None or nominal_n is None or chosen is None or n is None:
        return []
    if nom is chosen:
        return ["the nominal plan's configuration is the robust search's too"]
    if nom.holds_worst:
        return [f"the nominal plan ({nominal_n} modules) holds over the set too (worst screw {_fmt(nom.worst_n)} N); "
                f"the robust plan's worst screw holds {_fmt(chosen.worst_n)} N"]
    state = "holds only at the nominal point" if nom.holds_nominal else "does not hold"
    if not chosen.holds_worst:
        return [f"the nominal plan ({nominal_n} modules) {state} (worst case {_fmt(nom.worst_n)} N); the robust plan ({n} modules) "
                f"raises the worst screw to {_fmt(chosen.worst_n)} N but does not reach {chosen.press_n:g} N either"]
    if n > nominal_n:
        return [f"the nominal plan ({nominal_n} modules) {state}: {nom.message(nominal_n)}; fewer modules are not worth a plan that "
                f"fails within the tolerances: the robust plan uses {n}"]
    return [f"the nominal plan's {nominal_n}-module configuration {state} (worst case {_fmt(nom.worst_n)} N); the robust search "
            f"places the {n} modules so that every screw holds over the whole set"]
