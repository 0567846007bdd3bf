"""Nominal and worst-case verdicts per screw of one configuration, and what drives the worst case.

The worst case of a screw is the smallest first-limit press over

* the load cases of :func:`vacfix.robust.cases.vertex_loads` (mass, COM,
  press point and direction: vertices of a polytope containing the set) at
  the parameters of :func:`vacfix.robust.cases.robust_params` (mu and the
  common stiffness scale at their exact worst) — the robust search's key —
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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.models.compliance import ComplianceParams
from vacfix.robust.cases import VertexLoads, robust_params, vertex_loads
from vacfix.robust.judge import case_thresholds, true_com_thresholds
from vacfix.robust.polygon import ComPolygon, com_polygon
from vacfix.robust.uncertainty import GROUPS, UncertaintySet
from vacfix.search.key import holds

GROUP_NAMES: dict[str, str] = {
    "mass": "mass", "com": "COM position", "press_point": "press point", "press_direction": "press direction",
    "mu": "friction", "stiffness": "balloon stiffness", "stiffness_ratio": "stiffness ratio k_t/k_n", "placement": "module placement",
}
"""How reports name each uncertainty group."""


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
            parts.append(f"{s.id} ({s.worst_limit or 'fails'} at {_fmt(s.worst_n)} N, driven by {where}; "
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
        text = (f"; COM margin: the COM may move {_fmt(r)} mm towards ({u[0]:+.2f}, {u[1]:+.2f}) before a screw fails"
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


def _fmt(v: float) -> str:
    return "never" if not math.isfinite(v) else f"{v:.2f}"


def _vec(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{float(x):+.3g}" for x in v[:2]) + ")"


@dataclass(frozen=True)
class _Grid:
    """What the worst case over the grid found, per screw."""

    worst: NDArray[np.float64]  # (S,)
    limit: list[str]
    case: NDArray[np.int64]  # (S,) load case index
    ratio: NDArray[np.float64]  # (S,) ratio factor of the worst
    place: NDArray[np.int64]  # (S,) placement draw of the worst


def _over_grid(kind: str, pts: NDArray[np.float64], nrm: NDArray[np.float64], com: NDArray[np.float64], vl: VertexLoads,
               params: ComplianceParams, f_max: float, uset: UncertaintySet, ratios: Sequence[float], draws: NDArray[np.float64]) -> _Grid:
    s = vl.loads.n_screws
    worst = np.full(s, math.inf)
    limit = [""] * s
    case = np.zeros(s, dtype=np.int64)
    ratio = np.ones(s)
    place = np.zeros(s, dtype=np.int64)
    first = True
    for r in ratios:
        prm = robust_params(params, uset, r) if kind == "compliance" else params
        for p in range(draws.shape[0]):
            thr, lim = case_thresholds(kind, draws[p], nrm, com, vl.loads, prm, f_max)
            best, which = _per_screw(thr, vl.loads.screw, s)
            for k in range(s):
                if first or best[k] < worst[k] - 1e-9:
                    worst[k], limit[k], case[k], ratio[k], place[k] = best[k], lim[int(which[k])], which[k], r, p
            first = False
    return _Grid(worst, limit, case, ratio, place)


def assess_robust_params(kind: str, points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64],
                         mass_kg: float, screws: Sequence[Any], params: ComplianceParams, f_max: float, press_n: float,
                         uset: UncertaintySet, *, polygon: bool = True, seed: int = 0) -> RobustAssessment:
    """:func:`assess_robust` from the judge's parameters (the search's and the tests' entry)."""
    import time

    t0 = time.perf_counter()
    pts = np.asarray(points, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    c = np.asarray(com, dtype=np.float64)
    tol = (params.move_tol_mm, params.tilt_tol_deg)
    ids = [str(s.id) for s in screws]
    nominal = vertex_loads(mass_kg, c, screws, uset.only(), tol)
    nom_thr, nom_lim = case_thresholds(kind, pts, nrm, c, nominal.loads, params, f_max)

    full = vertex_loads(mass_kg, c, screws, uset, tol)
    draws, shifts = placements(pts, nrm, uset, seed)
    ratios = uset.ratio_grid() if kind == "compliance" else (1.0,)
    grid = _over_grid(kind, pts, nrm, c, full, params, f_max, uset, ratios, draws)

    by_group: list[dict[str, float]] = [{} for _ in screws]
    for g in uset.active():
        if kind == "point" and g in ("mu", "stiffness", "stiffness_ratio"):
            continue
        sub = uset.only(g)
        vl = vertex_loads(mass_kg, c, screws, sub, tol)
        d, _ = placements(pts, nrm, sub, seed)
        gg = _over_grid(kind, pts, nrm, c, vl, params, f_max, sub, sub.ratio_grid() if kind == "compliance" else (1.0,), d)
        for k in range(len(screws)):
            by_group[k][g] = float(gg.worst[k])

    upper = grid.worst.copy()
    if full.sound:
        inner = vertex_loads(mass_kg, c, screws, uset, tol, inscribed=True)
        for k in range(len(screws)):
            p = draws[grid.place[k]]
            if kind == "compliance":
                prm = robust_params(params, uset, float(grid.ratio[k]))
                thr = true_com_thresholds(p, nrm, c, inner, replace(prm, move_tol_mm=params.move_tol_mm), uset.com_mm[2])
            else:
                thr, _ = case_thresholds(kind, p, nrm, c, inner.loads, params, f_max)
            mine = inner.loads.screw == k
            upper[k] = float(thr[mine].min())

    out = []
    mu_w = (uset.mu_range[0] if uset.mu_range is not None else params.mu) if kind == "compliance" else None
    for k in range(len(screws)):
        groups = by_group[k]
        lower = {g: v for g, v in groups.items() if v < nom_thr[k] - 1e-6 * (1.0 + abs(v))}
        driver = min(lower, key=lambda g: (lower[g], GROUPS.index(g))) if lower else ""
        case = int(grid.case[k])
        wc: dict[str, Any] = full.describe(case)
        if kind == "compliance":
            wc.update({"mu": mu_w, "stiffness_scale": uset.stiffness_scale[0], "stiffness_ratio": float(grid.ratio[k])})
        wc["placement_shift_mm"] = np.round(shifts[grid.place[k]], 6).tolist()
        out.append(RobustScrew(
            id=ids[k], nominal_n=float(nom_thr[k]), nominal_limit=nom_lim[k], worst_n=float(grid.worst[k]), worst_limit=grid.limit[k],
            upper_n=float(max(upper[k], grid.worst[k])), driver=driver, by_group=groups, worst_case=wc, press_n=press_n,
        ))
    samples: dict[str, Any] = {
        "load_cases_per_screw": full.cases_per_screw().tolist(),
        "load_cases": full.n_cases,
        "cone_sides": uset.cone_sides if uset.press_cone_deg > 0 else 0,
        "ellipse_sides": uset.ellipse_sides if uset.com_shape == "ellipsoid" else 0,
        "ratio_grid": list(ratios),
        "placement_draws": int(draws.shape[0]),
        "grid_evaluations": int(len(ratios) * draws.shape[0]),
    }
    notes = [
        "mass, COM and press point: vertices of the set (exact for a box); press cone"
        + (" and COM ellipse" if uset.com_shape == "ellipsoid" else "")
        + ": circumscribing polygons (sound, conservative); mu and the stiffness scale at their exact worst",
        f"stiffness ratio and module placement: sampled ({len(ratios)} x {draws.shape[0]} grid), not bounded",
    ]
    if kind == "compliance" and uset.com_radius_mm > 0:
        notes.append(f"'moves' is checked at the nominal COM with the tolerance lowered by tilt_tol x {uset.com_radius_mm:.3g} mm "
                     "(the farthest COM of the set)")
    poly = poly_nominal = None
    if polygon:
        poly = com_polygon(kind, pts, nrm, c, mass_kg, screws, params, f_max, press_n, uset, others="worst")
        poly_nominal = com_polygon(kind, pts, nrm, c, mass_kg, screws, params, f_max, press_n, uset, others="nominal")
        samples["polygon_directions"] = uset.polygon_directions
        notes.append("COM polygons: at the plan's placement and the nominal stiffness ratio")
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
    return assess_robust_params(kind, points, normals, com, mass_kg, screws, compliance_params(cup, config), cup.f_max_n,
                                config.press_n, uset, polygon=polygon, seed=seed)
