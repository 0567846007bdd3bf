"""Monte-Carlo check in MuJoCo: random members of the uncertainty set, the fraction that hold per screw.

Each draw takes every uncertain quantity uniformly from its range (see
:class:`vacfix.robust.UncertaintySet`): the mass, the COM (in the box, or
uniformly in the ellipsoid), mu, the common stiffness scale and the ratio
factor, each module's base shift in x and y (its contact slides on its seat
plane), and per screw the press point (in the +- square normal to the axis)
and the press direction (uniform over the cone's spherical cap). The part's
inertia is the nominal one scaled with the mass. One scene is built per draw
and every screw is pressed on it by :meth:`vacfix.sim.simulator.Simulator.hold`
(settle, smooth ramp to the required press, hold), the same loop and pass
criterion as the plan's MuJoCo check. Seeded: the same seed gives the same
draws.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.models.frames import tangent_basis
from vacfix.robust.uncertainty import UncertaintySet
from vacfix.robust.worst import shift_contacts
from vacfix.sim.params import SimParams
from vacfix.sim.press import PressLoad
from vacfix.sim.scene import scene_from_contacts
from vacfix.sim.simulator import Simulator


@dataclass(frozen=True)
class Draws:
    """Members of the uncertainty set, one row per draw."""

    mass_kg: NDArray[np.float64]
    """(D,) mass (kg)."""
    com_shift: NDArray[np.float64]
    """(D, 3) COM shift from the nominal COM (mm)."""
    mu: NDArray[np.float64]
    """(D,) friction coefficient."""
    stiffness_scale: NDArray[np.float64]
    """(D,) factor on k_n and k_t."""
    stiffness_ratio: NDArray[np.float64]
    """(D,) further factor on k_t."""
    placement: NDArray[np.float64]
    """(D, n, 2) each module's base shift in x, y (mm)."""
    press_shift: NDArray[np.float64]
    """(D, S, 3) press-point shift per screw (mm, normal to its axis)."""
    press_axis: NDArray[np.float64]
    """(D, S, 3) unit press direction per screw."""

    @property
    def n_draws(self) -> int:
        """Number of draws D."""
        return int(self.mass_kg.shape[0])

    def row(self, d: int) -> dict[str, Any]:
        """Draw d as plain data."""
        return {"mass_kg": float(self.mass_kg[d]), "com_shift_mm": self.com_shift[d].round(4).tolist(), "mu": float(self.mu[d]),
                "stiffness_scale": float(self.stiffness_scale[d]), "stiffness_ratio": float(self.stiffness_ratio[d]),
                "placement_mm": self.placement[d].round(4).tolist()}


def draw_members(uset: UncertaintySet, n_draws: int, mass_kg: float, mu: float, n_modules: int, screws: Sequence[Screw],
                 rng: np.random.Generator | int | None = 0) -> Draws:
    """``n_draws`` uniform draws from the set (the plan's ``mu`` when the set leaves it exact)."""
    g = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    d = int(n_draws)
    s = len(screws)
    mass = mass_kg * (1.0 + uset.mass_rel * g.uniform(-1.0, 1.0, d))
    half = np.asarray(uset.com_mm, dtype=np.float64)
    if uset.com_shape == "box":
        com = g.uniform(-1.0, 1.0, (d, 3)) * half
    else:
        v = g.normal(size=(d, 3))
        v /= np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)
        com = v * g.uniform(0.0, 1.0, (d, 1)) ** (1.0 / 3.0) * half  # uniform in the ball, stretched to the ellipsoid
    mus = np.full(d, mu) if uset.mu_range is None else g.uniform(uset.mu_range[0], uset.mu_range[1], d)
    scale = g.uniform(*uset.stiffness_scale, d)
    ratio = g.uniform(*uset.stiffness_ratio, d)
    place = g.uniform(-1.0, 1.0, (d, n_modules, 2)) * uset.placement_mm
    shift = np.zeros((d, s, 3))
    axes = np.zeros((d, s, 3))
    cos_th = math.cos(math.radians(uset.press_cone_deg))
    for k, screw in enumerate(screws):
        a = np.asarray(screw.axis, dtype=np.float64)
        t1, t2 = tangent_basis(a[None, :])
        uv = g.uniform(-1.0, 1.0, (d, 2)) * uset.press_point_mm
        shift[:, k] = uv[:, :1] * t1 + uv[:, 1:] * t2
        c = g.uniform(cos_th, 1.0, d)  # uniform over the spherical cap
        sn = np.sqrt(np.maximum(0.0, 1.0 - c * c))
        psi = g.uniform(0.0, 2 * np.pi, d)
        axes[:, k] = c[:, None] * a + (sn * np.cos(psi))[:, None] * t1 + (sn * np.sin(psi))[:, None] * t2
    return Draws(mass_kg=mass, com_shift=com, mu=mus, stiffness_scale=scale, stiffness_ratio=ratio, placement=place,
                 press_shift=shift, press_axis=axes)


@dataclass(frozen=True)
class MonteCarloResult:
    """Per screw, how many draws of the set hold in MuJoCo."""

    screw_ids: tuple[str, ...]
    """Screw ids, in order."""
    holds: NDArray[np.bool_]
    """(D, S) draw d holds screw s."""
    press_n: float
    """The required press (N)."""
    seed: int | None
    """The seed of the draws."""
    draws: Draws
    """The draws themselves."""
    settled: NDArray[np.bool_]
    """(D, S) the part came to rest under gravity before the press."""
    blew_up: NDArray[np.bool_]
    """(D, S) the simulation diverged (counted as not holding)."""
    time_s: float = 0.0
    """Wall time (s)."""
    params: dict[str, Any] = field(default_factory=dict)
    """The simulation parameters of the nominal draw."""

    @property
    def n_draws(self) -> int:
        """Number of draws D."""
        return int(self.holds.shape[0])

    @property
    def fraction(self) -> NDArray[np.float64]:
        """(S,) fraction of draws that hold, per screw."""
        return np.asarray(self.holds.mean(axis=0) if self.n_draws else np.full(len(self.screw_ids), math.nan), dtype=np.float64)

    def lower_bound(self, confidence: float = 0.95) -> NDArray[np.float64]:
        """(S,) one-sided lower confidence bound of each hold fraction (Wilson score)."""
        z = {0.9: 1.2816, 0.95: 1.6449, 0.99: 2.3263}.get(confidence, 1.6449)
        n = max(self.n_draws, 1)
        p = self.fraction
        den = 1 + z * z / n
        centre = p + z * z / (2 * n)
        spread = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        return np.asarray(np.maximum(0.0, (centre - spread) / den), dtype=np.float64)

    def failures(self, screw: int, limit: int = 5) -> list[dict[str, Any]]:
        """The first draws in which screw ``screw`` fails (for diagnosis)."""
        rows = np.flatnonzero(~self.holds[:, screw])[:limit]
        out = []
        for d in rows:
            r = self.draws.row(int(d))
            r["press_shift_mm"] = self.draws.press_shift[d, screw].round(4).tolist()
            r["press_axis"] = self.draws.press_axis[d, screw].round(6).tolist()
            r["draw"] = int(d)
            out.append(r)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view (sim.json's ``monte_carlo``)."""
        frac, low = self.fraction, self.lower_bound()
        return {
            "draws": self.n_draws, "seed": self.seed, "press_n": self.press_n, "time_s": round(self.time_s, 2),
            "screws": [{"id": sid, "holds": int(self.holds[:, k].sum()), "fraction": round(float(frac[k]), 4),
                        "lower_95": round(float(low[k]), 4), "not_settled": int((~self.settled[:, k]).sum()),
                        "blew_up": int(self.blew_up[:, k].sum()), "failures": self.failures(k, 3)}
                       for k, sid in enumerate(self.screw_ids)],
            "note": "uniform draws from the uncertainty set, simulated in MuJoCo (not hardware)",
        }


def monte_carlo(points: NDArray[np.float64], normals: NDArray[np.float64], mass_kg: float, com: NDArray[np.float64],
                inertia: NDArray[np.float64], screws: Sequence[Screw], cup: CupModel, uset: UncertaintySet, press_n: float,
                n_draws: int, *, seed: int | None = 0, params: SimParams | None = None,
                progress: Callable[[str], None] | None = None) -> MonteCarloResult:
    """Simulate ``n_draws`` members of the set and say, per screw, how many hold the required press.

    Args:
        points: (n, 3) planned contacts (mm).
        normals: (n, 3) their normals (into the part).
        mass_kg: nominal mass.
        com: (3,) nominal COM (mm).
        inertia: (3, 3) nominal inertia about the COM (kg m^2), scaled with each draw's mass.
        screws: the screws.
        cup: the nominal cup (radius, f_max, stiffnesses).
        uset: the uncertainty set.
        press_n: the required press (N).
        n_draws: number of draws.
        seed: seed of the draws.
        params: simulation parameters (their mu is the nominal one; each draw sets its own).
        progress: called with a line every few draws.
    """
    t0 = time.perf_counter()
    base = params or SimParams()
    pts = np.asarray(points, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    c = np.asarray(com, dtype=np.float64)
    draws = draw_members(uset, n_draws, mass_kg, base.mu, pts.shape[0], screws, seed)
    s = len(screws)
    holds = np.zeros((draws.n_draws, s), dtype=bool)
    settled = np.zeros((draws.n_draws, s), dtype=bool)
    blew = np.zeros((draws.n_draws, s), dtype=bool)
    last = time.perf_counter()
    for d in range(draws.n_draws):
        k_n = cup.stiffness_normal_n_mm * float(draws.stiffness_scale[d])
        drawn_cup = replace(cup, stiffness_normal_n_mm=k_n,
                            stiffness_tangential_n_mm=cup.stiffness_tangential_n_mm * float(draws.stiffness_scale[d] * draws.stiffness_ratio[d]))
        m = float(draws.mass_kg[d])
        scene = scene_from_contacts(m, c + draws.com_shift[d], np.asarray(inertia, dtype=np.float64) * (m / mass_kg),
                                    shift_contacts(pts, nrm, draws.placement[d]), nrm, drawn_cup)
        sim = Simulator(scene, replace(base, mu=float(draws.mu[d])))
        for k, screw in enumerate(screws):
            v = sim.hold(PressLoad(np.asarray(screw.position, dtype=np.float64) + draws.press_shift[d, k], draws.press_axis[d, k],
                                   float(screw.torque)), press_n)
            holds[d, k], settled[d, k], blew[d, k] = v["holds"], v["settled"], v["blew_up"]
        if progress is not None and time.perf_counter() - last > 2.0:
            last = time.perf_counter()
            progress(f"Monte-Carlo: {d + 1}/{draws.n_draws} draws, {time.perf_counter() - t0:.0f} s")
    return MonteCarloResult(screw_ids=tuple(str(x.id) for x in screws), holds=holds, press_n=float(press_n), seed=seed, draws=draws,
                            settled=settled, blew_up=blew, time_s=time.perf_counter() - t0, params=dict(base.__dict__))


def monte_carlo_plan(plan: Any, uset: UncertaintySet, n_draws: int, *, n: int | None = None, seed: int | None = 0,
                     mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None, params: SimParams | None = None,
                     progress: Callable[[str], None] | None = None) -> MonteCarloResult:
    """:func:`monte_carlo` on configuration n (default: the chosen one) of a plan read by :func:`vacfix.io.plan_file.read_plan`.

    The inertia comes from the mesh (solid if watertight, else a shell) when given, else from the bounding box, as
    :func:`vacfix.sim.scene.scene_from_plan` does; mu and the tolerances from the plan's config unless ``params`` says.
    """
    from vacfix.sim.run import default_params
    from vacfix.sim.scene import scene_from_plan

    scene = scene_from_plan(plan, n, mesh)
    cfg = plan.configurations[n or plan.chosen_n]
    return monte_carlo(points=np.asarray(cfg.points, dtype=np.float64), normals=np.asarray(cfg.normals, dtype=np.float64),
                       mass_kg=float(plan.mass_kg), com=np.asarray(plan.com, dtype=np.float64), inertia=scene.inertia,
                       screws=plan.screws, cup=plan.cup, uset=uset, press_n=float(plan.config.press_n), n_draws=n_draws,
                       seed=seed, params=params or default_params(plan), progress=progress)
