"""The paper's experiments, simulated: repeatability per screw, balloons vs a rigid clamp.

Both run on :meth:`vacfix.sim.run.Simulator.press`, the one press-and-measure
loop. These are simulations, not the paper's hardware results.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.io.plan_file import PlanFile
from vacfix.sim.run import PressLoad, Segment, Simulator, default_params
from vacfix.sim.scene import MM, Scene, SimParams, scene_from_plan

CYCLE = ((0.15, 1.0, 0.0), (0.2, 1.0, 1.0), (0.2, 1.0, -1.0), (0.15, 0.0, 0.0))
"""One press-and-turn cycle: (duration s, press as a fraction of the cycle's press
at the segment's end, torque sign): press up, loosen, tighten, release."""


def clamp_scene(base: Scene, bounds_mm: NDArray[np.float64], force_n: float = 50.0, mu: float = 0.3, axis: int = 1) -> Scene:
    """The same part held by a two-jaw parallel clamp instead of balloons.

    The jaws grip the two opposite side faces across ``axis`` (default y, the
    casing's width) at the COM's x and height, each pressed by a constant
    ``force_n``; friction ``mu`` (a rigid jaw on plastic). A jaw touches the
    part on a 10 x 10 mm patch.
    """
    lo, hi = np.asarray(bounds_mm, float) * MM
    c = base.com
    half = 0.005
    thick = 0.0005
    collide = 'contype="1" conaffinity="1" condim="3"'
    part_geoms, bodies, acts = [], [], []
    for k, (side, sign) in enumerate(((lo[axis], -1.0), (hi[axis], 1.0))):
        pos = c.copy()
        pos[axis] = side - sign * thick  # the patch's outer face on the side face
        size = [half, half, half]
        size[axis] = thick
        part_geoms.append(f'      <geom name="clamp_patch{k}" type="box" size="{size[0]:.6g} {size[1]:.6g} {size[2]:.6g}" '
                          f'pos="{pos[0]:.9g} {pos[1]:.9g} {pos[2]:.9g}" friction="{mu} 0.005 0.0001" {collide} rgba="0.9 0.5 0.2 1"/>')
        jaw = c.copy()
        jaw[axis] = side + sign * 0.006  # jaw centre 6 mm outside the face (jaw half-thickness)
        jsize = [0.008, 0.008, 0.008]
        jsize[axis] = 0.006
        ax = [0, 0, 0]
        ax[axis] = 1
        bodies.append(
            f'    <body name="jaw{k}" pos="{jaw[0]:.9g} {jaw[1]:.9g} {jaw[2]:.9g}">\n'
            f'      <joint name="jaw{k}" type="slide" axis="{ax[0]} {ax[1]} {ax[2]}" damping="50"/>\n'
            f'      <geom type="box" size="{jsize[0]:.6g} {jsize[1]:.6g} {jsize[2]:.6g}" mass="0.2" friction="{mu} 0.005 0.0001" {collide} '
            'rgba="0.4 0.4 0.4 1"/>\n'
            "    </body>"
        )
        acts.append(f'    <motor name="clamp{k}" joint="jaw{k}" gear="{-sign:g}" ctrlrange="0 {force_n:g}"/>')
    return Scene(mass=base.mass, com=base.com, inertia=base.inertia, contacts=np.zeros((0, 3)), normals=np.zeros((0, 3)),
                 radius=base.radius, f_max=0.0, k_normal=base.k_normal, k_tangential=base.k_tangential, mesh_file=base.mesh_file,
                 extra_xml="\n".join(bodies), extra_actuators="\n".join(acts), extra_part_geoms="\n".join(part_geoms), extra_ctrl=force_n)


def run_cycles(sim: Simulator, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], press: float, torque_nmm: float,
               cycles: int, sigma_mm: float, rng: np.random.Generator, clamp_force: float = 0.0) -> list[bool]:
    """Press-and-turn cycles (loosen, then tighten) without re-alignment; success per cycle.

    Settle once, then per cycle (:data:`CYCLE`): ramp the press up (0.15 s),
    turn one way (0.2 s), the other way (0.2 s), release (0.15 s), the tool's
    contact point jittered by a normal sample of ``sigma_mm`` per axis in the
    plane normal to the screw axis. A cycle succeeds when the part stays
    within tolerance of its settled pose throughout it, and every cycle after
    a failed one fails (no re-alignment). ``clamp_force`` is unused (kept for
    callers; the clamp's force is its scene's).
    """
    p = sim.params
    ref = sim.settle()
    a_world = np.asarray(axis, float) / np.linalg.norm(axis)
    u = np.cross(a_world, [1.0, 0, 0]) if abs(a_world[0]) < 0.9 else np.cross(a_world, [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(a_world, u)
    profile = [Segment(dur, frac * press, sign) for dur, frac, sign in CYCLE]
    results: list[bool] = []
    failed = False
    for _ in range(cycles):
        jitter = rng.normal(0.0, sigma_mm, 2)
        point = np.asarray(screw_mm, float) + jitter[0] * u + jitter[1] * v
        tr = sim.press(PressLoad(point, a_world, torque_nmm), profile, ref)
        ok = not bool(np.any(tr.exceeds(p.tol_mm, p.tol_deg)))
        failed = failed or not ok
        results.append(not failed)
    return results


def experiments(plan: PlanFile, mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None, cycles: int = 10,
                sigma_mm: float = 1.0, presses: tuple[float, ...] = (18.0, 25.0), torque_nmm: float = 300.0, clamp_force: float = 50.0,
                seed: int = 0, params: SimParams | None = None) -> dict[str, Any]:
    """The paper's experiments, simulated: repeatability per screw at each press, balloons vs a rigid clamp."""
    p = params or default_params(plan)
    base = scene_from_plan(plan, None, mesh)
    balloons = Simulator(base, p)
    clamp = Simulator(clamp_scene(base, np.asarray(plan.mesh.bounds, float), clamp_force), p)
    rows: list[dict[str, Any]] = []
    for s in plan.screws:
        row: dict[str, Any] = {"id": s.id}
        for press in presses:
            for name, sim in (("balloons", balloons), ("clamp", clamp)):
                rng = np.random.default_rng([seed, int(press * 10), len(rows)])
                ok = run_cycles(sim, np.asarray(s.position, float), np.asarray(s.axis, float), press, torque_nmm, cycles, sigma_mm, rng)
                row[f"{name}_{press:g}N"] = sum(ok) / len(ok)
        rows.append(row)
    return {
        "note": "simulated in MuJoCo, not the paper's hardware results",
        "cycles": cycles, "sigma_mm": sigma_mm, "torque_nmm": torque_nmm, "clamp_force_n": clamp_force, "seed": seed,
        "presses_n": list(presses), "rows": rows,
    }
