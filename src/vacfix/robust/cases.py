"""The uncertainty set as load cases and judge parameters: what the robust judge sees.

**Why vertices are enough.** For a fixed press f every limit of the judge
(and of the point model) is convex in the load wrench W, and W(f) = W0 + f W1
is affine in each uncertain load quantity for the others fixed: in (m, m Δ)
(gravity m g at c + Δ, written about the *nominal* COM c as
(0, 0, -m g; Δ x (0, 0, -m g)), so the stiffness K about c, and the search's
speed, are unchanged), in the press point shift δs and in the (unnormalised)
press direction. So "holds at f for every member of the set" is "holds at f
at every vertex of the product of their polytopes", for every f, and the
worst first-limit press over the set is the smallest over the vertices: exact
for the box, for mass and for the press point.

* Mass and COM: m in {m (1 - e), m (1 + e)} times the box's corners in x, y
  (the z half-width moves no load: gravity is vertical). An ellipsoid's x-y
  ellipse is replaced by the polygon circumscribing it (``ellipse_sides``),
  a sound outer bound; its vertices' thresholds are lower bounds.
* Press point: the four corners of the +- e square in the plane normal to the
  axis (a shift along the axis does not move the press line).
* Press direction: a unit direction a' within theta of a is cos(phi)(a + t)
  with |t| = tan(phi) <= tan(theta), t normal to a. The factor cos(phi) only
  scales the press (W(f; c a') = W(c f; a')), which can only raise the
  first-limit press, so the cone is covered by a + t for t on the polygon
  circumscribing the disk of radius tan(theta) (``cone_sides``), and a tool
  torque tau by c tau (a + t) for c in {cos(theta), 1}. Sound; the polygon's
  corners overstate the cone by 1 / cos(pi / sides).

Exact parameters (:func:`robust_params`): the friction limits only loosen with
mu, so its smallest value is the worst; scaling both stiffnesses by s scales
the twist by 1 / s and leaves every cup wrench unchanged, so the smallest s is
the worst (only 'moves' and 'tilts' change). The 'moves' limit is measured at
the nominal COM; the true COM c + Δ moves by delta + theta x Δ, at most
|delta| + tilt_tol |Δ| while the part does not tilt, so the robust judge
lowers move_tol by tilt_tol x max |Δ| (sound, slightly conservative).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from vacfix.config import G
from vacfix.errors import ConfigError
from vacfix.inputs.screws import Screw
from vacfix.models.compliance import ComplianceParams
from vacfix.models.frames import tangent_basis
from vacfix.models.loads import LoadCases
from vacfix.robust.uncertainty import UncertaintySet


@dataclass(frozen=True)
class VertexLoads:
    """The load cases of an uncertainty set, and which member of the set each one is."""

    loads: LoadCases
    """(L,) the load cases, about the nominal COM; ``loads.screw`` maps them to screws."""
    mass_kg: NDArray[np.float64]
    """(L,) the case's mass (kg)."""
    com_shift: NDArray[np.float64]
    """(L, 3) its COM shift Δ from the nominal COM (mm; z is 0: it moves no load)."""
    press_shift: NDArray[np.float64]
    """(L, 3) its press-point shift δs (mm, normal to the axis)."""
    axis: NDArray[np.float64]
    """(L, 3) its press direction per newton (a + t: not unit length at the cone polygon's vertices)."""
    tilt_deg: NDArray[np.float64]
    """(L,) angle of that direction from the screw axis (degrees)."""
    torque_scale: NDArray[np.float64]
    """(L,) factor on the tool torque (cos(theta) or 1)."""
    nominal: NDArray[np.bool_]
    """(L,) the case is its screw's nominal load (always first among its screw's cases)."""
    sound: bool
    """The cases are vertices of a polytope containing the set (their worst is a lower bound on the set's worst)."""

    @property
    def n_cases(self) -> int:
        """Number of load cases L."""
        return self.loads.n_cases

    def cases_per_screw(self) -> NDArray[np.int64]:
        """(S,) number of load cases of each screw."""
        return np.bincount(self.loads.screw, minlength=self.loads.n_screws).astype(np.int64)

    def subset(self, rows: NDArray[np.int64]) -> VertexLoads:
        """The cases ``rows`` (in that order)."""
        lc = self.loads
        return VertexLoads(
            loads=LoadCases(lc.w0[rows], lc.w1[rows], lc.screw[rows], lc.n_screws, lc.arm[rows]),
            mass_kg=self.mass_kg[rows], com_shift=self.com_shift[rows], press_shift=self.press_shift[rows],
            axis=self.axis[rows], tilt_deg=self.tilt_deg[rows], torque_scale=self.torque_scale[rows],
            nominal=self.nominal[rows], sound=self.sound,
        )

    def describe(self, k: int) -> dict[str, object]:
        """Case k's member of the set, for plan.json and messages."""
        return {
            "mass_kg": float(self.mass_kg[k]),
            "com_shift_mm": [round(float(v), 6) for v in self.com_shift[k]],
            "press_shift_mm": [round(float(v), 6) for v in self.press_shift[k]],
            "press_tilt_deg": round(float(self.tilt_deg[k]), 6),
            "press_direction": [round(float(v), 9) for v in self.axis[k] / np.linalg.norm(self.axis[k])],
        }


def com_vertices(uset: UncertaintySet, inscribed: bool) -> NDArray[np.float64]:
    """(V, 2) the COM shifts in x, y whose hull covers the set's (or, inscribed, that lie in it)."""
    dx, dy, _ = uset.com_mm
    if dx == 0 and dy == 0:
        return np.zeros((1, 2))
    if uset.com_shape == "box":
        xs, ys = sorted({-dx, dx}), sorted({-dy, dy})
        return np.array([(x, y) for x in xs for y in ys], dtype=np.float64)
    k = uset.ellipse_sides
    phi = 2 * np.pi * np.arange(k) / k
    grow = 1.0 if inscribed else 1.0 / math.cos(math.pi / k)
    v = np.column_stack([dx * np.cos(phi), dy * np.sin(phi)]) * grow
    if dx == 0 or dy == 0:  # a segment
        v = np.unique(np.round(v, 12), axis=0)
    return np.asarray(v, dtype=np.float64)


def _cone_vertices(theta_deg: float, sides: int, inscribed: bool) -> tuple[NDArray[np.float64], float]:
    """(V, 2) tangential parts t of the press directions a + t (in the axis's tangent basis), and cos(theta).

    Circumscribed (sound): the polygon around the disk of radius tan(theta).
    Inscribed: unit directions on the cone's rim, returned as their
    tangential components of a unit vector (the caller normalises).
    """
    if theta_deg == 0:
        return np.zeros((1, 2)), 1.0
    th = math.radians(theta_deg)
    phi = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    if inscribed:
        r = math.tan(th)  # a + tan(theta) e normalised is a rim direction
    else:
        r = math.tan(th) / math.cos(math.pi / sides)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)]), math.cos(th)


def vertex_loads(mass_kg: float, com: NDArray[np.float64], screws: Sequence[Screw], uset: UncertaintySet,
                 tolerances: tuple[float, float] = (1.0, 1.0), *, inscribed: bool = False) -> VertexLoads:
    """The load cases of the set for each screw: its nominal case first, then the vertices.

    Args:
        mass_kg: nominal mass.
        com: (3,) nominal COM (mm), the reference point of every wrench.
        screws: the screws.
        uset: the uncertainty set (its stiffness, mu and placement parts are not loads).
        tolerances: the judge's (move_tol_mm, tilt_tol_deg), for the arm bound (see below).
        inscribed: members of the set on the ellipse and the cone's rim instead of
            the circumscribing polygons: their worst is an upper bound on the set's.

    ``loads.arm`` bounds what the search's energy bound needs,
    |W1 . u| <= move_tol + arm tilt_tol for any twist within the tolerances:
    |a'| |s' - c| + (|a'| - 1) move_tol / tilt_tol (the distance |s - c| when |a'| = 1).
    """
    c = np.asarray(com, dtype=np.float64)
    if not (math.isfinite(mass_kg) and mass_kg > 0):
        raise ConfigError(f"mass must be a positive number of kg, got {mass_kg!r}")
    masses = sorted({mass_kg * (1 - uset.mass_rel), mass_kg * (1 + uset.mass_rel)})
    com_v = com_vertices(uset, inscribed)
    tan_v, cos_th = _cone_vertices(uset.press_cone_deg, uset.cone_sides, inscribed)
    e = uset.press_point_mm
    shifts = np.array([(u, v) for u in sorted({-e, e}) for v in sorted({-e, e})], dtype=np.float64)
    move_tol, tilt_tol = tolerances
    ratio = move_tol / math.radians(tilt_tol)
    per_screw: list[dict[str, NDArray[np.float64]]] = []
    for k, screw in enumerate(screws):
        a = np.asarray(screw.axis, dtype=np.float64)
        t1, t2 = tangent_basis(a[None, :])
        basis = np.stack([t1[0], t2[0]])  # (2, 3) the plane normal to the axis
        scales = sorted({cos_th, 1.0}) if (screw.torque != 0 and not inscribed) else [1.0]
        grid = np.array(list(itertools.product(range(len(masses)), range(len(com_v)), range(len(tan_v)), range(len(shifts)),
                                               range(len(scales)))), dtype=np.int64).reshape(-1, 5)  # (V, 5)
        dirs = a + tan_v[grid[:, 2]] @ basis  # (V, 3)
        if inscribed:
            dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        per_screw.append({
            "screw": np.full(grid.shape[0] + 1, float(k)),
            "mass": np.concatenate([[mass_kg], np.asarray(masses)[grid[:, 0]]]),
            "dcom": np.vstack([np.zeros(2), com_v[grid[:, 1]]]),
            "dpress": np.vstack([np.zeros(3), shifts[grid[:, 3]] @ basis]),
            "axis": np.vstack([a, dirs]),
            "tscale": np.concatenate([[1.0], np.asarray(scales)[grid[:, 4]]]),
        })
    cat = {key: np.concatenate([p[key] for p in per_screw]) for key in per_screw[0]} if per_screw else {}
    if not cat:
        raise ConfigError("no screws: the robust judge needs at least one screw")
    screw_of = cat["screw"].astype(np.int64)
    nominal = np.zeros(screw_of.size, dtype=bool)
    nominal[np.flatnonzero(np.diff(np.concatenate([[-1], screw_of])) != 0)] = True  # the first case of each screw
    pos = np.array([np.asarray(s.position, dtype=np.float64) for s in screws])[screw_of]  # (L, 3)
    unit = np.array([np.asarray(s.axis, dtype=np.float64) for s in screws])[screw_of]
    torque = np.array([s.torque for s in screws], dtype=np.float64)[screw_of]
    weight = cat["mass"] * G
    dxy = cat["dcom"]
    axes = cat["axis"]
    w0 = np.zeros((screw_of.size, 6))
    w0[:, 2] = -weight
    w0[:, 3] = -weight * dxy[:, 1]  # (Δx, Δy, 0) x (0, 0, -m g)
    w0[:, 4] = weight * dxy[:, 0]
    w0[:, 3:] += (cat["tscale"] * torque)[:, None] * axes
    r = pos + cat["dpress"] - c
    w1 = np.concatenate([axes, np.cross(r, axes)], axis=1)
    norm_a = np.linalg.norm(axes, axis=1)
    arm = norm_a * np.linalg.norm(r, axis=1) + (norm_a - 1.0) * ratio
    tilt = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", axes, unit) / norm_a, -1.0, 1.0)))
    keep = _unique_rows(w0, w1, screw_of, nominal)
    loads = LoadCases(w0=w0[keep], w1=w1[keep], screw=screw_of[keep], n_screws=len(screws), arm=arm[keep])
    dcom = np.zeros((screw_of.size, 3))
    dcom[:, :2] = dxy
    return VertexLoads(loads=loads, mass_kg=cat["mass"][keep], com_shift=dcom[keep], press_shift=cat["dpress"][keep], axis=axes[keep],
                       tilt_deg=tilt[keep], torque_scale=cat["tscale"][keep], nominal=nominal[keep], sound=not inscribed)


def _unique_rows(w0: NDArray[np.float64], w1: NDArray[np.float64], screw: NDArray[np.int64], nominal: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Rows of distinct cases, first occurrence kept, in order (a nominal case is never dropped)."""
    seen: set[tuple[object, ...]] = set()
    keep = []
    for i in range(w0.shape[0]):
        key = (int(screw[i]), *np.round(w0[i], 9).tolist(), *np.round(w1[i], 9).tolist())
        if key in seen and not nominal[i]:
            continue
        seen.add(key)
        keep.append(i)
    return np.array(keep, dtype=np.int64)


def robust_loads(mass_kg: float, com: NDArray[np.float64], screws: Sequence[Screw], uset: UncertaintySet,
                 tolerances: tuple[float, float] = (1.0, 1.0)) -> LoadCases:
    """The robust judge's load cases (the nominal case and the vertices of each screw); see :func:`vertex_loads`."""
    return vertex_loads(mass_kg, com, screws, uset, tolerances).loads


def robust_params(params: ComplianceParams, uset: UncertaintySet, ratio: float = 1.0) -> ComplianceParams:
    """The judge's parameters at the worst of the exact parameter groups.

    mu at its smallest, both stiffnesses at the smallest common scale (times
    ``ratio`` on k_t, a stiffness-ratio sample), and the 'moves' tolerance
    lowered by tilt_tol x the largest COM shift (see the module docstring).

    Raises:
        ConfigError: when the plan's mu lies outside ``mu_range``, or the COM
            region is so large that the tilt tolerance alone moves the COM by
            move_tol.
    """
    mu = params.mu
    if uset.mu_range is not None:
        lo, hi = uset.mu_range
        if not lo - 1e-12 <= params.mu <= hi + 1e-12:
            raise ConfigError(f"the plan's mu {params.mu:g} lies outside the uncertainty set's mu_range [{lo:g}, {hi:g}]: "
                              f"widen mu_range (e.g. --mu-range {min(lo, params.mu):g},{max(hi, params.mu):g}) or give --mu inside it")
        mu = lo
    scale = uset.stiffness_scale[0]
    shrink = math.radians(params.tilt_tol_deg) * uset.com_radius_mm
    move_tol = params.move_tol_mm - shrink
    if move_tol <= 0.0:
        raise ConfigError(f"a COM anywhere within {uset.com_radius_mm:g} mm of the nominal one moves by more than the "
                          f"{params.move_tol_mm:g} mm tolerance when the part turns by the {params.tilt_tol_deg:g} deg tilt "
                          "tolerance: give a smaller COM tolerance (--com-tol) or a larger --move-tol")
    return replace(params, mu=mu, k_normal=params.k_normal * scale, k_tangential=params.k_tangential * scale * ratio,
                   move_tol_mm=move_tol)
