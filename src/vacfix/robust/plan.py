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

Both return a :class:`~vacfix.robust.robustness.Robustness`, the record
plan.json's ``robustness`` section holds (:mod:`vacfix.io.plan_file` writes
and reads it). The search space, the time share of each n, and the verdicts
and access checks of what the robust search finds are the nominal
pipeline's own (:mod:`vacfix.selection`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.config import Config
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import PosedMesh
from vacfix.inputs.screws import Screw
from vacfix.results import fmt_press
from vacfix.robust.cases import robust_params, vertex_loads
from vacfix.robust.choose import choose_robust
from vacfix.robust.configs import add_polygons, assess_configurations, judge_kind, polygons, with_polygons
from vacfix.robust.robustness import MODES, Robustness
from vacfix.robust.search import RobustSearch, search_robust
from vacfix.robust.uncertainty import UncertaintySet
from vacfix.robust.worst import RobustAssessment, assess_robust
from vacfix.search.exact import SearchSpace

if TYPE_CHECKING:
    from vacfix.selection import Selection

Progress = Callable[[str], None]

__all__ = ["MODES", "Robustness", "assess_plan", "check_uncertainty", "fit_mu_range", "plan_robust", "robustness_warnings",
           "search_space", "with_polygons"]


def check_uncertainty(uset: UncertaintySet, cup: CupModel, config: Config) -> None:
    """Refuse a set the judge cannot take (the plan's mu outside mu_range, a COM region that alone uses the 'moves'
    tolerance) before any work.

    Raises:
        ConfigError: naming the flag and the fix.
    """
    if judge_kind(config) == "compliance":
        from vacfix.assess import compliance_params

        robust_params(compliance_params(cup, config), uset)


def fit_mu_range(uset: UncertaintySet, mu: float) -> UncertaintySet:
    """The set with its mu_range widened to hold the plan's mu (for the default set under a --mu outside it)."""
    if uset.mu_range is None or uset.mu_range[0] <= mu <= uset.mu_range[1]:
        return uset
    return dataclasses.replace(uset, mu_range=(min(uset.mu_range[0], mu), max(uset.mu_range[1], mu)))


def _robust_n(by: dict[int, RobustAssessment | None]) -> int | None:
    """Fewest modules whose configuration holds every screw over the set."""
    return min((k for k, a in by.items() if a is not None and a.holds_worst), default=None)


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
    n = plan.chosen_n
    by = assess_configurations(plan.by_n, plan, u, seed, polygons_of=n)
    choice = choose_robust(by, n)
    robust_n = _robust_n(by)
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
    """The search space :func:`vacfix.pipeline.plan` searched, from its plan (both build it with
    :func:`vacfix.selection.search_space`).

    Returns:
        The space, ``sub`` (its candidates as indices into the final candidates) and the judge's normals of every final candidate.
    """
    from vacfix import selection

    sel = selection.Selection.of_plan(plan)
    space, sub = selection.search_space(sel)
    return space, sub, sel.normals


def _robust_searches(space: SearchSpace, plan: Any, uset: UncertaintySet, say: Progress) -> dict[int, RobustSearch]:
    """Each n's robust search, sharing the time limit as the nominal searches do (four modules only where fewer do not hold)."""
    from vacfix.assess import compliance_params
    from vacfix.selection import TimeShare, search_each_n

    cfg, cup, part = plan.config, plan.cup, plan.part
    kind = judge_kind(cfg)
    params = compliance_params(cup, cfg)
    prm = robust_params(params, uset) if kind == "compliance" else params
    vl = vertex_loads(part.mass_kg, part.com, plan.screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))

    def one(n: int, share: TimeShare) -> RobustSearch:
        say(f"robust {n}-module search over {space.points.shape[0]:,} candidates and {vl.n_cases:,} load cases")
        # As the nominal searches: under a time limit an n whose bound falls below the press is decided (none holds over
        # the set). Its rounds take no lent time: each round's search ends at the robust search's own deadline.
        return search_robust(space, kind, vl, prm, cup.f_max_n, n, share.seconds, say, max_expansions=cfg.search_budget,
                             decided_below=share.decided_below)

    return search_each_n(cfg, one, lambda s: s.outcome.worst)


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
                       f"(bound {fmt_press(o.bound)} N at its load vertices): {n} modules are ruled out")
        elif not o.proven:
            out.append(f"the robust {n}-module search stopped before its proof: the best found holds {fmt_press(o.worst)} N at every load "
                       f"vertex of the set and no {n}-module configuration holds more than {fmt_press(o.bound)} N there; rerun with "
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
    from vacfix.selection import Selection, screw_warnings
    from vacfix.selection import search_space as space_of

    uset = uncertainty or UncertaintySet()
    say = progress or (lambda _m: None)
    nominal = pipeline.plan(mesh, screws, config=config, cup=cup, units=units, up=up, transform=transform, mass_kg=mass_kg, com=com,
                            density_g_cm3=density_g_cm3, access=access, progress=progress)
    check_uncertainty(uset, nominal.cup, nominal.config)
    t0 = time.perf_counter()
    sel = Selection.of_plan(nominal)
    space, sub = space_of(sel)
    searches = _robust_searches(space, nominal, uset, say)

    say("robust: the configurations found, verdicts and access checks")
    warnings = list(nominal.part.warnings) + screw_warnings(nominal.part, nominal.screws)
    by_n, outcomes = _robust_configurations(nominal, sel, sub, searches, warnings)
    say("robust: every configuration over the uncertainty set")
    by = assess_configurations(by_n, nominal, uset, seed)
    choice = choose_robust(by)
    pick = choice.n
    if pick is not None and (c := by_n.get(pick)) is not None and (a := by.get(pick)) is not None:
        by[pick] = add_polygons(a, polygons(c, nominal, uset))
    robust_n = _robust_n(by)

    nom, nom_points = _nominal_over_set(nominal, by_n, by, uset, seed)
    messages = list(choice.messages)
    messages += _versus_nominal(nom, nominal.chosen_n, by.get(pick) if pick is not None else None, pick)
    messages += _hints(robust_n, nominal.config, "robust", any(a is not None for a in by.values()))

    chosen = by_n.get(pick) if pick is not None else None
    warnings += _search_warnings(searches, nominal.config)
    if chosen is not None and chosen.access is not None:
        warnings += [t.message for t in chosen.access.tools if not t.clear]
    warnings += robustness_warnings(by.get(pick) if pick is not None else None, messages)
    elapsed = time.perf_counter() - t0
    timings = {**nominal.timings, "robust": elapsed}
    plan = dataclasses.replace(nominal, by_n=by_n, searches=outcomes, chosen_n=pick, warnings=tuple(warnings), timings=timings)
    rob = Robustness(uncertainty=uset, mode="robust", assessments=by, chosen_n=pick, robust_n=robust_n, nominal_n=nominal.chosen_n,
                     nominal=nom, nominal_points=nom_points, messages=tuple(messages), searches=_search_records(searches), time_s=elapsed)
    return plan, rob


def _robust_configurations(nominal: Any, sel: Selection, sub: NDArray[np.int64], searches: dict[int, RobustSearch],
                           warnings: list[str]) -> tuple[dict[int, Any], dict[int, Any]]:
    """Each robust search's configuration, verdicted and access-checked as the pipeline does, and its outcome.

    The nominal search's configuration where the robust search found the same one (already verdicted
    and checked), or stopped before finding any (it is admissible).
    """
    from vacfix.selection import Solids, map_outcome, verdicts, with_access

    solids = None
    by_n: dict[int, Any] = {}
    outcomes = {}
    for n, rs in searches.items():
        res = map_outcome(rs.outcome, sub)
        outcomes[n] = res
        if res.config is None:
            by_n[n] = None
            if not res.proven and nominal.by_n.get(n) is not None:  # stopped before finding one: the nominal search's is admissible
                by_n[n], outcomes[n] = nominal.by_n[n], nominal.searches[n]
            continue
        same = nominal.by_n.get(n)
        if same is not None and np.array_equal(same.record_index, sel.index[res.config]):
            by_n[n] = dataclasses.replace(same, search=res)  # the nominal search's configuration: already verdicted and checked
            continue
        conf = verdicts(sel, res)
        if solids is None:
            solids = Solids.of(nominal.part)
        by_n[n] = with_access(sel, conf, solids, warnings)
    return by_n, outcomes


def _nominal_over_set(nominal: Any, by_n: dict[int, Any], by: dict[int, RobustAssessment | None], uset: UncertaintySet,
                      seed: int) -> tuple[RobustAssessment | None, NDArray[np.float64] | None]:
    """The nominal plan's configuration over the set, and its contacts (None, None without one)."""
    nc = nominal.chosen
    if nominal.chosen_n is None or nc is None:
        return None, None
    found = [k for k, c in by_n.items() if c is not None and np.array_equal(c.record_index, nc.record_index)]
    if found:
        nom = by[found[0]]  # the robust search found the nominal configuration too: assessed already
    else:
        part = nominal.part
        nom = assess_robust(nc.points, nc.normals, part.com, part.mass_kg, nominal.screws, nominal.cup, nominal.config, uset,
                            polygon=False, seed=seed)
    return nom, np.asarray(nc.points, dtype=np.float64)


def _search_records(searches: dict[int, RobustSearch]) -> dict[int, dict[str, Any]]:
    """How each n's robust search went, for plan.json: its key, bound and proof, and :meth:`RobustSearch.to_dict`."""
    records = {}
    for k, rs in searches.items():
        o = rs.outcome
        records[k] = {"key_n": _num(o.worst), "bound_n": _num(o.bound), "proven": o.proven, "time_s": round(o.time_s, 3), **rs.to_dict()}
    return records


def _num(v: float) -> float | None:
    return None if not math.isfinite(v) else round(float(v), 6)


def _versus_nominal(nom: RobustAssessment | None, nominal_n: int | None, chosen: RobustAssessment | None, n: int | None) -> list[str]:
    """What the robust plan changes against the nominal one, in a sentence."""
    if nom is None or nominal_n is None or chosen is None or n is None:
        return []
    if nom is chosen:
        return ["the nominal plan's configuration is the robust search's too"]
    if nom.holds_worst:
        return [f"the nominal plan ({nominal_n} modules) holds over the set too (worst screw {fmt_press(nom.worst_n)} N); "
                f"the robust plan's worst screw holds {fmt_press(chosen.worst_n)} N"]
    state = "holds only at the nominal point" if nom.holds_nominal else "does not hold"
    if not chosen.holds_worst:
        return [f"the nominal plan ({nominal_n} modules) {state} (worst case {fmt_press(nom.worst_n)} N); the robust plan ({n} modules) "
                f"raises the worst screw to {fmt_press(chosen.worst_n)} N but does not reach {chosen.press_n:g} N either"]
    if n > nominal_n:
        return [f"the nominal plan ({nominal_n} modules) {state}: {nom.message(nominal_n)}; fewer modules are not worth a plan that "
                f"fails within the tolerances: the robust plan uses {n}"]
    return [f"the nominal plan's {nominal_n}-module configuration {state} (worst case {fmt_press(nom.worst_n)} N); the robust search "
            f"places the {n} modules so that every screw holds over the whole set"]
