"""How far the COM may move before some screw fails: the robustness polygon in the plan's top view.

Along each of K directions u in x-y, the largest shift d such that every
screw still holds the required press with the COM at c + d u, the other
uncertain quantities at their worst (``others="worst"``: the load vertices
of mass, press point and direction, mu and the stiffness scale at their
worst, see :mod:`vacfix.robust.cases`) or at their nominal values.

**Exact at its vertices.** For a fixed press the judge's limits are convex in
the load wrench, which is affine in the COM shift (gravity about the nominal
COM), so the COM positions that hold form a convex region R containing c
(when c holds). Along a ray "holds" is then one interval [0, d*], found by
bisection to ``tol_mm``; the polygon through the K boundary points lies
inside R (R is convex), so every COM inside the polygon holds. 'moves' is
taken as in the robust judge: the motion at the nominal COM within move_tol
less tilt_tol x |Δ| (with the set's z half-width in |Δ|).

``com_scale`` is the largest factor s by which the set's own COM region can
be grown (s = 1: the set itself) with every corner, hence every point, still
holding: s >= 1 is "the COM tolerance holds".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.config import G
from vacfix.models.compliance import ComplianceParams, evaluate
from vacfix.models.loads import LoadCases
from vacfix.robust.cases import VertexLoads, com_vertices, robust_params, vertex_loads
from vacfix.robust.judge import case_thresholds, holds_all
from vacfix.robust.uncertainty import UncertaintySet

MAX_SHIFT_MM = 1000.0
"""Largest COM shift looked at (mm); a direction that holds that far is reported as unbounded."""

POLYGON_NOTE = "COM polygons: at the plan's placement and the nominal stiffness ratio"
"""What an assessment's notes say about its COM polygons (:func:`com_polygons`)."""


@dataclass(frozen=True)
class ComPolygon:
    """The COM robustness polygon of one configuration (top view)."""

    com_xy: NDArray[np.float64]
    """(2,) nominal COM, x and y (mm)."""
    directions: NDArray[np.float64]
    """(K, 2) unit directions, counter-clockwise from +x."""
    radius_mm: NDArray[np.float64]
    """(K,) largest COM shift along each direction that still holds (mm; inf: beyond MAX_SHIFT_MM; 0: fails at c)."""
    com_scale: float
    """Largest factor on the set's COM region that still holds (inf: unbounded; 0: fails at the nominal COM)."""
    others: str
    """'worst' or 'nominal': the other uncertain quantities."""
    tol_mm: float
    """Bisection tolerance of each radius (mm)."""

    @property
    def holds_at_nominal(self) -> bool:
        """The nominal COM holds (with the others as stated)."""
        return bool(np.all(self.radius_mm > 0))

    @property
    def min_radius_mm(self) -> float:
        """How far the COM may move in its worst direction (mm)."""
        return float(self.radius_mm.min())

    @property
    def worst_direction(self) -> NDArray[np.float64]:
        """(2,) the direction of the smallest radius."""
        return np.asarray(self.directions[int(np.argmin(self.radius_mm))], dtype=np.float64)

    def vertices(self, cap_mm: float = MAX_SHIFT_MM) -> NDArray[np.float64]:
        """(K, 2) polygon vertices in the top view (mm), unbounded radii drawn at ``cap_mm``."""
        r = np.minimum(self.radius_mm, cap_mm)
        return np.asarray(self.com_xy[None, :] + r[:, None] * self.directions, dtype=np.float64)

    def contains(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(P,) whether points (P, 2) lie in the polygon (so hold: it is inside the convex region that does)."""
        p = np.atleast_2d(np.asarray(xy, dtype=np.float64)) - self.com_xy
        ang = np.mod(np.arctan2(p[:, 1], p[:, 0]), 2 * np.pi)
        phi = np.mod(np.arctan2(self.directions[:, 1], self.directions[:, 0]), 2 * np.pi)
        k = self.directions.shape[0]
        step = 2 * np.pi / k
        i = np.floor((ang - phi[0]) / step).astype(np.int64) % k
        j = (i + 1) % k
        a = np.minimum(self.radius_mm[i], MAX_SHIFT_MM)[:, None] * self.directions[i]
        b = np.minimum(self.radius_mm[j], MAX_SHIFT_MM)[:, None] * self.directions[j]
        cross = (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])
        return np.asarray(cross >= -1e-9, dtype=bool)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view (inf as None)."""
        return {
            "com_xy_mm": [float(v) for v in self.com_xy],
            "directions": np.round(self.directions, 9).tolist(),
            "radius_mm": [None if not math.isfinite(r) else round(float(r), 4) for r in self.radius_mm],
            "min_radius_mm": None if not math.isfinite(self.min_radius_mm) else round(self.min_radius_mm, 4),
            "com_scale": None if not math.isfinite(self.com_scale) else round(self.com_scale, 4),
            "others": self.others, "tol_mm": self.tol_mm,
        }


class _Shifted:
    """Does every screw hold with the COM moved by given x-y shifts? Batched over shifts."""

    def __init__(self, kind: str, points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64],
                 base: VertexLoads, params: ComplianceParams, f_max: float, press: float, com_z: float) -> None:
        self.kind, self.points, self.normals, self.com = kind, points, normals, com
        self.base, self.f_max, self.press, self.com_z = base, f_max, press, com_z
        self.params = dataclasses.replace(params, move_tol_mm=1e12)  # 'moves' is checked here, with the shift's own tolerance
        self.tol_mm, self.tilt_rad = params.move_tol_mm, math.radians(params.tilt_tol_deg)
        self.speed = np.zeros(base.n_cases)
        if kind == "compliance":
            res = evaluate(points, normals, com, base.loads.w0, base.loads.w1, self.params)
            self.speed = np.linalg.norm(res.twist1[:, :3], axis=1)  # mm per newton at the nominal COM

    def holds(self, shifts: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(P,) for COM shifts (P, 2) in x-y (mm)."""
        p = shifts.shape[0]
        lc = self.base.loads
        nb = lc.n_cases
        w0 = np.tile(lc.w0, (p, 1))
        weight = np.tile(self.base.mass_kg * G, p)
        d = np.repeat(shifts, nb, axis=0)  # (P nb, 2)
        w0[:, 3] += -weight * d[:, 1]
        w0[:, 4] += weight * d[:, 0]
        cases = LoadCases(w0, np.tile(lc.w1, (p, 1)), np.tile(lc.screw, p), lc.n_screws, np.tile(lc.arm, p))
        thr, _ = case_thresholds(self.kind, self.points, self.normals, self.com, cases, self.params, self.f_max)
        ok = holds_all(thr, self.press).reshape(p, nb).all(axis=1)
        if self.kind == "compliance":
            reach = np.hypot(np.hypot(shifts[:, 0], shifts[:, 1]), self.com_z)  # (P,) farthest true COM
            budget = self.tol_mm - self.tilt_rad * reach
            ok &= (self.press * self.speed.max(initial=0.0) <= budget + 1e-12)
        return np.asarray(ok, dtype=bool)


def _bisect(test: Any, directions: NDArray[np.float64], hi: float, tol: float) -> NDArray[np.float64]:
    """(K,) the largest t in [0, hi] with test(t u_k) true along each direction (inf if true at hi, 0 if false at 0)."""
    k = directions.shape[0]
    at0 = test(np.zeros((1, 2)))[0]
    if not at0:
        return np.zeros(k)
    far = test(hi * directions)
    lo = np.zeros(k)
    up = np.full(k, hi)
    while np.any(~far & (up - lo > tol)):
        mid = 0.5 * (lo + up)
        active = ~far & (up - lo > tol)
        ok = test(mid[active, None] * directions[active])
        idx = np.flatnonzero(active)
        lo[idx[ok]] = mid[idx[ok]]
        up[idx[~ok]] = mid[idx[~ok]]
    return np.where(far, math.inf, lo)


def com_polygon(kind: str, points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], mass_kg: float,
                screws: Sequence[Any], params: ComplianceParams, f_max: float, press_n: float, uset: UncertaintySet,
                *, others: str = "worst", tol_mm: float = 1e-3) -> ComPolygon:
    """The COM robustness polygon of one configuration (see the module docstring).

    Args:
        kind: 'compliance' or 'point'.
        points, normals: (n, 3) the configuration's contacts and normals.
        com: (3,) nominal COM (mm).
        mass_kg: nominal mass.
        screws: the screws.
        params: the judge's nominal parameters.
        f_max: the point judge's suction limit (N).
        press_n: the required press (N).
        uset: the set: its COM region for ``com_scale``, its other quantities for ``others="worst"``,
            its ``polygon_directions``.
        others: 'worst' or 'nominal'.
        tol_mm: bisection tolerance (mm).
    """
    if others not in ("worst", "nominal"):
        raise ValueError("others must be 'worst' or 'nominal'")
    pts = np.asarray(points, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    c = np.asarray(com, dtype=np.float64)
    rest = dataclasses.replace(uset, com_mm=(0.0, 0.0, 0.0)) if others == "worst" else uset.only()
    tol = (params.move_tol_mm, params.tilt_tol_deg)
    base = vertex_loads(mass_kg, c, screws, rest.only("mass", "press_point", "press_direction"), tol)
    prm = robust_params(params, rest) if kind == "compliance" else params
    test = _Shifted(kind, pts, nrm, c, base, params=prm, f_max=f_max, press=press_n, com_z=uset.com_mm[2] if others == "worst" else 0.0)
    k = uset.polygon_directions
    phi = 2 * np.pi * np.arange(k) / k
    dirs = np.column_stack([np.cos(phi), np.sin(phi)])
    radius = _bisect(test.holds, dirs, MAX_SHIFT_MM, tol_mm)

    corners = com_vertices(uset, inscribed=False)  # (V, 2) the set's COM region (its polygon for an ellipse)
    scale = math.inf
    if np.any(corners != 0):
        z = uset.com_mm[2]

        def grown(s: float) -> bool:
            test.com_z = s * z
            return bool(test.holds(s * corners).all())

        size = float(np.abs(corners).max())
        top = MAX_SHIFT_MM / size
        if not grown(0.0):
            scale = 0.0
        elif grown(top):
            scale = math.inf
        else:
            lo, hi = 0.0, top
            while (hi - lo) * size > tol_mm:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if grown(mid) else (lo, mid)
            scale = lo
    return ComPolygon(com_xy=c[:2].copy(), directions=dirs, radius_mm=radius, com_scale=scale, others=others, tol_mm=tol_mm)


def com_polygons(kind: str, points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], mass_kg: float,
                 screws: Sequence[Any], *, params: ComplianceParams, f_max: float, press_n: float,
                 uset: UncertaintySet) -> tuple[ComPolygon, ComPolygon]:
    """Both COM robustness polygons of one configuration: the other quantities at their worst, then nominal
    (:func:`com_polygon`'s arguments; an assessment's notes say :data:`POLYGON_NOTE` of them)."""
    worst = com_polygon(kind, points, normals, com, mass_kg, screws, params=params, f_max=f_max, press_n=press_n, uset=uset,
                        others="worst")
    nominal = com_polygon(kind, points, normals, com, mass_kg, screws, params=params, f_max=f_max, press_n=press_n, uset=uset,
                          others="nominal")
    return worst, nominal
