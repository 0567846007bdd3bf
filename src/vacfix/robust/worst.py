"""Nominal and worst-case verdicts per screw of one configuration, and what drives the worst case.

The worst case of a screw is the smallest first-limit press over

* the load cases of :func:`vacfix.robust.cases.vertex_loads` (mass, COM,
  press point and direction: vertices of a polytope containing the set) at
  the parameters of :func:`vacfix.robust.cases.robust_params` (mu and the
  common stiffness scale at their worst, the smallest) — the robust search's key —
* times a grid over what changes the fixture's stiffness: the stiffness-ratio
  factors of :meth:`UncertaintySet.ratio_grid` and up to ``placement_samples``
  placements (every module at a corner of its +- placement_mm square).

Over the first part the worst case is a lower bound on the set's (exact for
the box and the press point; the cone and the ellipse by circumscribing
polygons); the grid is a stated sample. The assessment also gives the worst
found among actual members of the set (the inscribed polygons, the true
COM's motion), so the exact worst over the sampled grid lies between the two.
The *driver* of a screw's worst case is the quantity that, varied alone over
its range, lowers the screw's first-limit press the most.

The records it gives, :class:`~vacfix.robust.assessment.RobustAssessment` and
:class:`~vacfix.robust.assessment.RobustScrew`, are :mod:`vacfix.robust.assessment`'s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.models.compliance import ComplianceParams
from vacfix.robust.assessment import GROUP_NAMES, RobustAssessment, RobustScrew
from vacfix.robust.cases import VertexLoads, robust_params, vertex_loads
from vacfix.robust.judge import case_thresholds, true_com_thresholds
from vacfix.robust.polygon import POLYGON_NOTE, com_polygons
from vacfix.robust.uncertainty import GROUPS, UncertaintySet

__all__ = ["GROUP_NAMES", "RobustAssessment", "RobustScrew", "assess_robust", "assess_robust_params", "placements", "shift_contacts"]


def placements(points: NDArray[np.float64], normals: NDArray[np.float64], uset: UncertaintySet, seed: int = 0
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The placement draws: (P, n, 3) contact points and (P, n, 2) base shifts; draw 0 is the plan's placement.

    Each module's base moves by (+-p, +-p) in x, y; its contact slides on its
    seat plane (z follows the plane; the normal is unchanged). All 4^n corner
    combinations when they are at most ``placement_samples``, else that many distinct
    ones drawn with ``seed``; the plan's placement comes first.
    """
    n = points.shape[0]
    p = uset.placement_mm
    if p == 0:
        return points[None].copy(), np.zeros((1, n, 2))
    corners = np.array([(-p, -p), (-p, p), (p, -p), (p, p)])
    total = 4**n
    if total <= uset.placement_samples:
        combos = np.array(list(product(range(4), repeat=n)), dtype=np.int64)
    else:
        rng = np.random.default_rng(seed)
        picked = rng.choice(total, size=uset.placement_samples, replace=False)
        combos = np.array([[(int(k) // 4**j) % 4 for j in range(n)] for k in np.sort(picked)], dtype=np.int64)
    shifts = np.concatenate([np.zeros((1, n, 2)), corners[combos]], axis=0)  # (P, n, 2)
    return shift_contacts(points, normals, shifts), shifts


def shift_contacts(points: NDArray[np.float64], normals: NDArray[np.float64], shifts: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., n, 3) contacts of modules whose bases moved by ``shifts`` (..., n, 2) in x, y.

    The cup rises vertically and meets the part on its seat plane (through the
    contact, normal to its normal): z follows the plane, the normal is unchanged.
    """
    nz = np.where(np.abs(normals[:, 2]) > 1e-9, normals[:, 2], 1e-9)
    dz = -(shifts[..., 0] * normals[:, 0] + shifts[..., 1] * normals[:, 1]) / nz
    return np.asarray(points + np.concatenate([shifts, dz[..., None]], axis=-1), dtype=np.float64)


def _per_screw(values: NDArray[np.float64], screw: NDArray[np.int64], n_screws: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """(S,) the smallest value of each screw's cases and (S,) which case."""
    best = np.full(n_screws, math.inf)
    which = np.full(n_screws, -1, dtype=np.int64)
    if values.size:
        order = np.lexsort((np.arange(values.size), values, screw))  # by screw, then value, then case: the first smallest first
        sorted_screw = screw[order]
        rows = order[np.flatnonzero(np.r_[True, sorted_screw[1:] != sorted_screw[:-1]])]
        which[screw[rows]] = rows
        best[screw[rows]] = values[rows]
    return best, which


@dataclass(frozen=True)
class _Judged:
    """One configuration under the judge: what every threshold here is computed from."""

    kind: str
    points: NDArray[np.float64]  # (n, 3)
    normals: NDArray[np.float64]  # (n, 3)
    com: NDArray[np.float64]  # (3,) nominal COM
    params: ComplianceParams  # the judge's nominal parameters
    f_max: float  # the point judge's suction limit (N)

    def ratios(self, uset: UncertaintySet) -> Sequence[float]:
        """The stiffness-ratio factors the grid takes (the point model has no stiffness)."""
        return uset.ratio_grid() if self.kind == "compliance" else (1.0,)


@dataclass(frozen=True)
class _Grid:
    """What the worst case over the grid found, per screw."""

    worst: NDArray[np.float64]  # (S,)
    limit: list[str]
    case: NDArray[np.int64]  # (S,) load case index
    ratio: NDArray[np.float64]  # (S,) ratio factor of the worst
    place: NDArray[np.int64]  # (S,) placement draw of the worst


def _over_grid(j: _Judged, vl: VertexLoads, uset: UncertaintySet, ratios: Sequence[float], draws: NDArray[np.float64]) -> _Grid:
    s = vl.loads.n_screws
    worst = np.full(s, math.inf)
    limit = [""] * s
    case = np.zeros(s, dtype=np.int64)
    ratio = np.ones(s)
    place = np.zeros(s, dtype=np.int64)
    first = True
    for r in ratios:
        prm = robust_params(j.params, uset, r) if j.kind == "compliance" else j.params
        for p in range(draws.shape[0]):
            thr, lim = case_thresholds(j.kind, draws[p], j.normals, j.com, vl.loads, prm, j.f_max)
            best, which = _per_screw(thr, vl.loads.screw, s)
            for k in range(s):
                if first or best[k] < worst[k] - 1e-9:
                    worst[k], limit[k], case[k], ratio[k], place[k] = best[k], lim[int(which[k])], which[k], r, p
            first = False
    return _Grid(worst, limit, case, ratio, place)


def _tolerances(j: _Judged) -> tuple[float, float]:
    return (j.params.move_tol_mm, j.params.tilt_tol_deg)


def _by_group(j: _Judged, mass_kg: float, screws: Sequence[Any], uset: UncertaintySet, seed: int) -> list[dict[str, float]]:
    """Per screw, its worst case when only one group varies, for every active group (the point model: no mu nor stiffness)."""
    by_group: list[dict[str, float]] = [{} for _ in screws]
    for g in uset.active():
        if j.kind == "point" and g in ("mu", "stiffness", "stiffness_ratio"):
            continue
        sub = uset.only(g)
        vl = vertex_loads(mass_kg, j.com, screws, sub, _tolerances(j))
        d, _ = placements(j.points, j.normals, sub, seed)
        gg = _over_grid(j, vl, sub, j.ratios(sub), d)
        for k in range(len(screws)):
            by_group[k][g] = float(gg.worst[k])
    return by_group


def _upper(j: _Judged, mass_kg: float, screws: Sequence[Any], uset: UncertaintySet, full: VertexLoads, grid: _Grid,
           draws: NDArray[np.float64]) -> NDArray[np.float64]:
    """(S,) per screw, the worst found among actual members of the set at its worst grid point (the grid's worst when unsound)."""
    upper = grid.worst.copy()
    if not full.sound:
        return upper
    inner = vertex_loads(mass_kg, j.com, screws, uset, _tolerances(j), inscribed=True)
    for k in range(len(screws)):
        p = draws[grid.place[k]]
        if j.kind == "compliance":
            prm = robust_params(j.params, uset, float(grid.ratio[k]))
            thr = true_com_thresholds(p, j.normals, j.com, inner, replace(prm, move_tol_mm=j.params.move_tol_mm), uset.com_mm[2])
        else:
            thr, _ = case_thresholds(j.kind, p, j.normals, j.com, inner.loads, j.params, j.f_max)
        mine = inner.loads.screw == k
        upper[k] = float(thr[mine].min())
    return upper


def _driver(groups: dict[str, float], nominal: float) -> str:
    """The group that alone lowers the screw's press most ('' when none lowers it)."""
    lower = {g: v for g, v in groups.items() if v < nominal - 1e-6 * (1.0 + abs(v))}
    return min(lower, key=lambda g: (lower[g], GROUPS.index(g))) if lower else ""


def _worst_case(j: _Judged, uset: UncertaintySet, full: VertexLoads, grid: _Grid, shifts: NDArray[np.float64], k: int) -> dict[str, Any]:
    """Screw k's worst case as a member of the set."""
    wc: dict[str, Any] = full.describe(int(grid.case[k]))
    if j.kind == "compliance":
        mu_w = uset.mu_range[0] if uset.mu_range is not None else j.params.mu
        wc.update({"mu": mu_w, "stiffness_scale": uset.stiffness_scale[0], "stiffness_ratio": float(grid.ratio[k])})
    wc["placement_shift_mm"] = np.round(shifts[grid.place[k]], 6).tolist()
    return wc


def _samples(uset: UncertaintySet, full: VertexLoads, ratios: Sequence[float], draws: NDArray[np.float64]) -> dict[str, Any]:
    """How the set was discretised."""
    return {
        "load_cases_per_screw": full.cases_per_screw().tolist(),
        "load_cases": full.n_cases,
        "cone_sides": uset.cone_sides if uset.press_cone_deg > 0 else 0,
        "ellipse_sides": uset.ellipse_sides if uset.com_shape == "ellipsoid" else 0,
        "ratio_grid": list(ratios),
        "placement_draws": int(draws.shape[0]),
        "grid_evaluations": int(len(ratios) * draws.shape[0]),
    }


def _notes(kind: str, uset: UncertaintySet, ratios: Sequence[float], draws: NDArray[np.float64]) -> list[str]:
    """How the worst case was computed, for the reader."""
    notes = [
        "mass, COM and press point: vertices of the set (exact for a box); press cone"
        + (" and COM ellipse" if uset.com_shape == "ellipsoid" else "")
        + ": circumscribing polygons (sound, conservative); mu and the stiffness scale at their worst",
        f"stiffness ratio and module placement: sampled ({len(ratios)} x {draws.shape[0]} grid), not bounded",
    ]
    if kind == "compliance" and uset.com_radius_mm > 0:
        notes.append(f"'moves' is checked at the nominal COM with the tolerance lowered by tilt_tol x {uset.com_radius_mm:.3g} mm "
                     "(the farthest COM of the set)")
    return notes


def assess_robust_params(kind: str, points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64],
                         mass_kg: float, screws: Sequence[Any], params: ComplianceParams, f_max: float, press_n: float,
                         uset: UncertaintySet, *, polygon: bool = True, seed: int = 0) -> RobustAssessment:
    """:func:`assess_robust` from the judge's parameters (the search's and the tests' entry)."""
    import time

    t0 = time.perf_counter()
    j = _Judged(kind, np.asarray(points, dtype=np.float64), np.asarray(normals, dtype=np.float64), np.asarray(com, dtype=np.float64),
                params, f_max)
    ids = [str(s.id) for s in screws]
    nominal = vertex_loads(mass_kg, j.com, screws, uset.only(), _tolerances(j))
    nom_thr, nom_lim = case_thresholds(kind, j.points, j.normals, j.com, nominal.loads, params, f_max)

    full = vertex_loads(mass_kg, j.com, screws, uset, _tolerances(j))
    draws, shifts = placements(j.points, j.normals, uset, seed)
    ratios = j.ratios(uset)
    grid = _over_grid(j, full, uset, ratios, draws)
    by_group = _by_group(j, mass_kg, screws, uset, seed)
    upper = _upper(j, mass_kg, screws, uset, full, grid, draws)
    out = [RobustScrew(
        id=ids[k], nominal_n=float(nom_thr[k]), nominal_limit=nom_lim[k], worst_n=float(grid.worst[k]), worst_limit=grid.limit[k],
        upper_n=float(max(upper[k], grid.worst[k])), driver=_driver(by_group[k], nom_thr[k]), by_group=by_group[k],
        worst_case=_worst_case(j, uset, full, grid, shifts, k), press_n=press_n,
    ) for k in range(len(screws))]
    samples = _samples(uset, full, ratios, draws)
    notes = _notes(kind, uset, ratios, draws)
    poly = poly_nominal = None
    if polygon:
        poly, poly_nominal = com_polygons(kind, j.points, j.normals, j.com, mass_kg, screws, params=params, f_max=f_max, press_n=press_n,
                                          uset=uset)
        samples["polygon_directions"] = uset.polygon_directions
        notes.append(POLYGON_NOTE)
    return RobustAssessment(kind=kind, press_n=press_n, uncertainty=uset, screws=tuple(out), samples=samples, polygon=poly,
                            polygon_nominal=poly_nominal, time_s=time.perf_counter() - t0, notes=tuple(notes))


def assess_robust(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], mass_kg: float,
                  screws: Sequence[Any], cup: Any, config: Any, uset: UncertaintySet, *, polygon: bool = True, seed: int = 0
                  ) -> RobustAssessment:
    """Nominal and worst-case verdict per screw of one configuration, the driver, the COM polygon.

    Args:
        points: (n, 3) contact points (mm).
        normals: (n, 3) the judge's contact normals.
        com: (3,) nominal COM (mm).
        mass_kg: nominal mass.
        screws: the screws (:class:`~vacfix.inputs.screws.Screw`).
        cup: the :class:`~vacfix.inputs.cups.CupModel`.
        config: the :class:`~vacfix.config.Config` (profile, press, mu, tolerances).
        uset: the uncertainty set.
        polygon: also compute the COM robustness polygon.
        seed: for the placement draws when not all corners are taken.
    """
    from vacfix.assess import compliance_params

    kind = "point" if config.profile == "paper" else "compliance"
    return assess_robust_params(kind, points, normals, com, mass_kg, screws, params=compliance_params(cup, config), f_max=cup.f_max_n,
                                press_n=config.press_n, uset=uset, polygon=polygon, seed=seed)
