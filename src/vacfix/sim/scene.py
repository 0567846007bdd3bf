"""Dynamic check in MuJoCo: the planned fixture under a ramped press, per screw.

Needs the optional ``mujoco`` package (``pip install vacfix[sim]``).

Scene (SI units inside MuJoCo: m, kg, N):

* The part is a free body with its mass, COM and an inertia from the mesh
  (trimesh's mass properties scaled to the mass for a watertight mesh; for a
  non-watertight shell, the inertia of its surface treated as a thin shell of
  that mass — documented approximation).
* Each balloon hand is a static body at its planned contact with a compliant
  pad: a centre sphere and a ring of spheres at 0.7 r, so a cup resists
  tilting through several contact points. Contacts use direct stiffness and
  damping (``solref="-k -b"``): by default 50 N/mm per cup — the balloon is
  fully compressed under the tool, as the paper observes — critically damped
  for the part's mass.
* An ``adhesion`` actuator on each balloon body, gain = f_max (N): MuJoCo
  spreads that force over the body's active contacts, pulling the part onto
  the pad (the vacuum). It acts only through touching contacts: a pad that
  lifts off loses its suction, as a balloon that loses its seal does.
* On the part, a thin square pad geom (half-side r) at each planned contact, aligned
  with the local surface normal, is what touches the pad; the part's mesh is
  only visual. Friction mu on every contact (elliptic cones).
* The press f·a (and torque tau·a) is applied at the screw point through
  ``xfrc_applied``, following the part as it moves.

Verdict per screw: settle under gravity with suction on, ramp the press to the
required force, hold, and compare the part's pose with the settled one: it
holds when it moved less than ``tol_mm`` and turned less than ``tol_deg``.
The dynamic threshold is the press at which a longer ramp first exceeds them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError

MM = 1e-3


def require_mujoco() -> Any:
    """Import mujoco or say how to get it."""
    try:
        import mujoco
    except ImportError:
        raise ConfigError("the dynamic check needs MuJoCo: pip install 'vacfix[sim]' (or pip install mujoco)") from None
    return mujoco


@dataclass(frozen=True)
class SimParams:
    """Parameters of the MuJoCo scene and the ramps."""

    mu: float = 0.5
    """Friction coefficient on the pads."""
    pad_stiffness_n_mm: float = 50.0
    """Normal stiffness of one compressed balloon (N/mm), shared over its pad spheres."""
    pad_spheres: int = 8
    """Spheres on each pad's ring (plus one at the centre)."""
    timestep: float = 0.0005
    """Simulation step (s)."""
    settle_s: float = 0.4
    """Time to settle under gravity with suction on (s)."""
    ramp_s: float = 0.6
    """Ramp from 0 to the required press (s)."""
    hold_s: float = 0.3
    """Hold at the required press (s)."""
    tol_mm: float = 1.0
    """Displacement tolerance (mm)."""
    tol_deg: float = 1.0
    """Tilt tolerance (degrees)."""
    threshold_max_n: float = 80.0
    """Largest press of the threshold ramp (N)."""
    threshold_rate_n_s: float = 40.0
    """Press rate of the threshold ramp (N/s)."""
    adhesion: bool = True
    """Suction on (the adhesion actuators)."""
    noslip_iterations: int = 10
    """MuJoCo's no-slip solver passes: without them, soft friction creeps
    (a clamped part would slide down at a fraction of a mm/s)."""


@dataclass(frozen=True)
class Scene:
    """What the MJCF is built from (SI units)."""

    mass: float
    com: NDArray[np.float64]
    """(3,) m."""
    inertia: NDArray[np.float64]
    """(3, 3) kg m^2 about the COM, world axes."""
    contacts: NDArray[np.float64]
    """(n, 3) m."""
    normals: NDArray[np.float64]
    """(n, 3) into the part."""
    radius: float
    """Cup radius (m)."""
    f_max: float
    """Adhesion per cup (N)."""
    mesh_file: str | None = None
    """Visual mesh (STL, metres) referenced by the MJCF."""
    extra_xml: str = ""
    """Additional worldbody XML (e.g. a clamp)."""
    extra_actuators: str = ""
    extra_part_geoms: str = ""
    extra_ctrl: float = 0.0
    """Control of the extra actuators (the clamp force, N)."""


def inertia_from_mesh(vertices: NDArray[np.float64], faces: NDArray[np.int64], mass_kg: float, com_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, 3) inertia about the COM in kg m^2: solid if watertight, else a thin shell of that mass."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=True)
    if mesh.is_watertight and mesh.volume > 0:
        inertia = np.asarray(mesh.moment_inertia) * (mass_kg / mesh.volume)  # kg mm^2 about the volume centroid
        shift = np.asarray(mesh.center_mass) - com_mm
    else:
        areas = mesh.area_faces
        c = mesh.triangles_center
        w = areas / areas.sum() * mass_kg
        d = c - com_mm
        inertia = np.einsum("k,kij->ij", w, np.einsum("ki,ki->k", d, d)[:, None, None] * np.eye(3) - np.einsum("ki,kj->kij", d, d))
        shift = np.zeros(3)
    # Parallel-axis shift if the given COM differs from the volume centroid.
    inertia = inertia + mass_kg * (shift @ shift * np.eye(3) - np.outer(shift, shift))
    return inertia * MM * MM


def _frame(n: NDArray[np.float64]) -> str:
    return " ".join(f"{v:.9g}" for v in n / np.linalg.norm(n))


def scene_xml(scene: Scene, p: SimParams) -> str:
    """The MJCF text of a scene."""
    n_pads = scene.contacts.shape[0]
    spheres = p.pad_spheres + 1
    k_contact = p.pad_stiffness_n_mm * 1000.0 / spheres  # N/m per pad sphere
    b_total = 2.0 * math.sqrt(p.pad_stiffness_n_mm * 1000.0 * max(n_pads, 1) * scene.mass)
    b_contact = b_total / (spheres * max(n_pads, 1))
    sphere_r = 0.18 * scene.radius
    parts = [
        '<mujoco model="vacfix fixture">',
        '  <compiler angle="radian"/>',
        f'  <option timestep="{p.timestep}" cone="elliptic" impratio="10" integrator="implicitfast" noslip_iterations="{p.noslip_iterations}"/>',
        '  <size memory="20M"/>',
        '  <visual><headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6"/><rgba haze="1 1 1 1"/></visual>',
        "  <default>",
        f'    <geom friction="{p.mu} 0.005 0.0001" condim="3" solref="{-k_contact:.6g} {-b_contact:.6g}" solimp="0.95 0.99 0.001"/>',
        '    <default class="pad"><geom rgba="0.13 0.4 0.67 1"/></default>',
        "  </default>",
    ]
    if scene.mesh_file:
        parts += ["  <asset>", f'    <mesh name="part" file="{escape(scene.mesh_file)}"/>', "  </asset>"]
    inertia = scene.inertia
    full = " ".join(f"{v:.9g}" for v in (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]))
    parts += ["  <worldbody>", '    <light pos="0 0 1" dir="0 0 -1"/>', '    <body name="part" pos="0 0 0">', "      <freejoint/>",
              f'      <inertial pos="{" ".join(f"{v:.9g}" for v in scene.com)}" mass="{scene.mass:.9g}" fullinertia="{full}"/>']
    if scene.mesh_file:
        parts.append('      <geom name="part_mesh" type="mesh" mesh="part" contype="0" conaffinity="0" group="1" rgba="0.8 0.8 0.8 0.5"/>')
    pad_half = 0.0005
    for j in range(n_pads):
        c, n = scene.contacts[j], scene.normals[j] / np.linalg.norm(scene.normals[j])
        centre = c + n * pad_half  # the disk's lower face at the contact
        parts.append(f'      <geom name="part_pad{j + 1}" type="box" size="{scene.radius:.6g} {scene.radius:.6g} {pad_half}" '
                     f'pos="{" ".join(f"{v:.9g}" for v in centre)}" zaxis="{_frame(n)}" rgba="0.9 0.5 0.2 1"/>')
    parts.append(scene.extra_part_geoms)
    parts.append("    </body>")
    for j in range(n_pads):
        c, n = scene.contacts[j], scene.normals[j] / np.linalg.norm(scene.normals[j])
        parts.append(f'    <body name="cup{j + 1}" pos="{" ".join(f"{v:.9g}" for v in c)}" zaxis="{_frame(n)}" childclass="pad">')
        parts.append(f'      <geom name="cup{j + 1}_c" type="sphere" size="{sphere_r:.6g}" pos="0 0 {-sphere_r:.6g}"/>')
        for k in range(p.pad_spheres):
            t = 2 * math.pi * k / p.pad_spheres
            x, y = 0.7 * scene.radius * math.cos(t), 0.7 * scene.radius * math.sin(t)
            parts.append(f'      <geom name="cup{j + 1}_{k}" type="sphere" size="{sphere_r:.6g}" pos="{x:.6g} {y:.6g} {-sphere_r:.6g}"/>')
        parts.append("    </body>")
    parts.append(scene.extra_xml)
    parts += ["  </worldbody>", "  <actuator>"]
    for j in range(n_pads):
        parts.append(f'    <adhesion name="suction{j + 1}" body="cup{j + 1}" ctrlrange="0 1" gain="{scene.f_max:.6g}"/>')
    parts.append(scene.extra_actuators)
    parts += ["  </actuator>", "</mujoco>", ""]
    return "\n".join(x for x in parts if x != "")


def scene_from_plan(data: dict[str, Any], n: int | None = None, mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None,
                    mesh_file: str | None = None) -> Scene:
    """A scene for configuration n of a plan.json (default: the plan's)."""
    n = n or data["plan"]["n"]
    c = data["configurations"][str(n)]
    part = data["inputs"]["part"]
    cup = data["inputs"]["cup"]
    com = np.array(part["com_mm"], float)
    mass = float(part["mass_kg"])
    if mesh is not None:
        inertia = inertia_from_mesh(mesh[0], mesh[1], mass, com)
    else:
        lo, hi = np.array(data["inputs"]["mesh"]["bounds_mm"], float)
        e = (hi - lo) * MM
        inertia = mass / 12.0 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    return Scene(
        mass=mass,
        com=com * MM,
        inertia=inertia,
        contacts=np.array(c["points"], float) * MM,
        normals=np.array(c["normals"], float),
        radius=float(cup["radius_mm"]) * MM,
        f_max=float(cup["f_max_n"]),
        mesh_file=mesh_file,
    )


@dataclass
class Trace:
    """One simulated ramp."""

    press: NDArray[np.float64]
    """(T,) applied press (N)."""
    displacement_mm: NDArray[np.float64]
    """(T,) COM displacement from the settled pose (mm)."""
    tilt_deg: NDArray[np.float64]
    """(T,) rotation from the settled pose (degrees)."""


@dataclass
class Simulator:
    """A compiled scene that runs press ramps."""

    scene: Scene
    params: SimParams = field(default_factory=SimParams)

    def __post_init__(self) -> None:
        mj = require_mujoco()
        self.mj = mj
        self.model = mj.MjModel.from_xml_string(scene_xml(self.scene, self.params))
        self.data = mj.MjData(self.model)
        self.body = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, "part")
        self.n_cups = self.scene.contacts.shape[0]

    def _reset(self) -> None:
        self.mj.mj_resetData(self.model, self.data)
        self.data.ctrl[: self.n_cups] = 1.0 if self.params.adhesion else 0.0
        self.data.ctrl[self.n_cups :] = self.scene.extra_ctrl
        self.mj.mj_forward(self.model, self.data)

    def _pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.data.xipos[self.body].copy(), self.data.xmat[self.body].reshape(3, 3).copy()

    def run(self, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], torque_nmm: float, profile: list[tuple[float, float]],
            jitter_mm: NDArray[np.float64] | None = None, torque_sign: list[float] | None = None) -> Trace:
        """Settle, then follow a press profile [(duration s, press at its end N), ...] linearly."""
        p = self.params
        self._reset()
        mj, m, d = self.mj, self.model, self.data
        for _ in range(int(p.settle_s / p.timestep)):
            mj.mj_step(m, d)
        com0, rot0 = self._pose()
        # The screw point in the part's body frame (it moves with the part).
        s_world = screw_mm * MM + (jitter_mm * MM if jitter_mm is not None else 0.0)
        s_local = rot0.T @ (s_world - com0)
        a_local = rot0.T @ (axis / np.linalg.norm(axis))
        press_log, disp_log, tilt_log = [], [], []
        f_prev = 0.0
        for seg, (dur, f_end) in enumerate(profile):
            steps = max(1, int(dur / p.timestep))
            sign = torque_sign[seg] if torque_sign else 1.0
            for k in range(steps):
                f = f_prev + (f_end - f_prev) * (k + 1) / steps
                com, rot = self._pose()
                a = rot @ a_local
                s = com + rot @ s_local
                force = f * a
                torque = np.cross(s - com, force) + sign * torque_nmm * MM * a
                d.xfrc_applied[self.body, :3] = force
                d.xfrc_applied[self.body, 3:] = torque
                mj.mj_step(m, d)
                if k % 10 == 0 or k == steps - 1:
                    com, rot = self._pose()
                    r = rot0.T @ rot
                    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2)))) if np.all(np.isfinite(r)) else math.nan
                    disp = float(np.linalg.norm(com - com0)) / MM
                    if not (math.isfinite(disp) and math.isfinite(angle)):  # the simulation blew up: the part is gone
                        disp, angle = math.inf, 180.0
                    press_log.append(f)
                    disp_log.append(disp)
                    tilt_log.append(angle)
            f_prev = f_end
        d.xfrc_applied[self.body] = 0.0
        return Trace(np.array(press_log), np.array(disp_log), np.array(tilt_log))

    def verdict(self, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], torque: float, press: float) -> dict[str, Any]:
        """Ramp to the required press and hold: did the part stay put? Then the dynamic threshold."""
        p = self.params
        tr = self.run(screw_mm, axis, torque, [(p.ramp_s, press), (p.hold_s, press)])
        moved = float(tr.displacement_mm.max())
        tilted = float(tr.tilt_deg.max())
        holds = bool(math.isfinite(moved) and moved < p.tol_mm and tilted < p.tol_deg)
        ramp = self.run(screw_mm, axis, torque, [(p.threshold_max_n / p.threshold_rate_n_s, p.threshold_max_n)])
        bad = np.flatnonzero((ramp.displacement_mm >= p.tol_mm) | (ramp.tilt_deg >= p.tol_deg))
        threshold = float(ramp.press[bad[0]]) if bad.size else math.inf
        return {"holds": holds, "max_displacement_mm": moved, "max_tilt_deg": tilted, "threshold_n": threshold}


def simulate_plan(data: dict[str, Any], params: SimParams | None = None, screw_ids: list[str] | None = None,
                  mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None, n_values: list[int] | None = None) -> dict[str, Any]:
    """Per configuration and screw: MuJoCo verdict, threshold, and agreement with the point and area models."""
    p = params or SimParams(mu=float(data["inputs"]["config"].get("mu", 0.5)))
    press = float(data["inputs"]["config"]["press_n"])
    out: dict[str, Any] = {"params": p.__dict__.copy(), "press_n": press, "configurations": {}}
    ns = n_values or [int(k) for k, v in data["configurations"].items() if v is not None]
    agree_point = agree_area = total = 0
    for n in ns:
        cfg = data["configurations"][str(n)]
        if cfg is None:
            continue
        sim = Simulator(scene_from_plan(data, n, mesh), p)
        rows = []
        area = {a["id"]: a for a in cfg.get("area", [])}
        for s, sv in zip(data["inputs"]["screws"], cfg["screws"]):
            if screw_ids and s["id"] not in screw_ids:
                continue
            v = sim.verdict(np.array(s["position"], float), np.array(s["axis"], float), float(s.get("torque", 0.0)), press)
            a = area.get(s["id"], {})
            row = {
                "id": s["id"],
                "mujoco_holds": v["holds"],
                "mujoco_threshold_n": None if not math.isfinite(v["threshold_n"]) else round(v["threshold_n"], 3),
                "max_displacement_mm": round(v["max_displacement_mm"], 4),
                "max_tilt_deg": round(v["max_tilt_deg"], 4),
                "point_holds": sv["holds"],
                "point_threshold_n": sv["threshold_n"],
                "area_holds": a.get("lp_holds"),
                "area_capacity_n": a.get("lp_capacity_n"),
            }
            total += 1
            agree_point += int(row["point_holds"] == row["mujoco_holds"])
            agree_area += int(row["area_holds"] == row["mujoco_holds"]) if row["area_holds"] is not None else 0
            rows.append(row)
        out["configurations"][str(n)] = rows
    out["agreement"] = {"pairs": total, "point": agree_point, "area": agree_area}
    return out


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
    part_geoms, bodies, acts = [], [], []
    for k, (side, sign) in enumerate(((lo[axis], -1.0), (hi[axis], 1.0))):
        pos = c.copy()
        pos[axis] = side - sign * thick  # the patch's outer face on the side face
        size = [half, half, half]
        size[axis] = thick
        part_geoms.append(f'      <geom name="clamp_patch{k}" type="box" size="{size[0]:.6g} {size[1]:.6g} {size[2]:.6g}" '
                          f'pos="{pos[0]:.9g} {pos[1]:.9g} {pos[2]:.9g}" friction="{mu} 0.005 0.0001" rgba="0.9 0.5 0.2 1"/>')
        jaw = c.copy()
        jaw[axis] = side + sign * 0.006  # jaw centre 6 mm outside the face (jaw half-thickness)
        jsize = [0.008, 0.008, 0.008]
        jsize[axis] = 0.006
        ax = [0, 0, 0]
        ax[axis] = 1
        bodies.append(
            f'    <body name="jaw{k}" pos="{jaw[0]:.9g} {jaw[1]:.9g} {jaw[2]:.9g}">\n'
            f'      <joint name="jaw{k}" type="slide" axis="{ax[0]} {ax[1]} {ax[2]}" damping="50"/>\n'
            f'      <geom type="box" size="{jsize[0]:.6g} {jsize[1]:.6g} {jsize[2]:.6g}" mass="0.2" friction="{mu} 0.005 0.0001" rgba="0.4 0.4 0.4 1"/>\n'
            "    </body>"
        )
        acts.append(f'    <motor name="clamp{k}" joint="jaw{k}" gear="{-sign:g}" ctrlrange="0 {force_n:g}"/>')
    return Scene(mass=base.mass, com=base.com, inertia=base.inertia, contacts=np.zeros((0, 3)), normals=np.zeros((0, 3)),
                 radius=base.radius, f_max=0.0, mesh_file=base.mesh_file, extra_xml="\n".join(bodies),
                 extra_actuators="\n".join(acts), extra_part_geoms="\n".join(part_geoms), extra_ctrl=force_n)


def run_cycles(sim: Simulator, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], press: float, torque_nmm: float,
               cycles: int, sigma_mm: float, rng: np.random.Generator, clamp_force: float = 0.0) -> list[bool]:
    """Press-and-turn cycles (loosen, then tighten) without re-alignment; success per cycle.

    Each cycle: ramp the press up (0.15 s), turn one way (0.2 s), the other way
    (0.2 s), release (0.15 s), the tool's contact point jittered by a
    normal sample of sigma_mm per axis in the plane normal to the screw axis.
    A cycle succeeds when the part stays within tolerance of its settled pose
    throughout it.
    """
    mj, m, d, p = sim.mj, sim.model, sim.data, sim.params
    sim._reset()
    for _ in range(int(p.settle_s / p.timestep)):
        mj.mj_step(m, d)
    com0, rot0 = sim._pose()
    a_world = axis / np.linalg.norm(axis)
    u = np.cross(a_world, [1.0, 0, 0]) if abs(a_world[0]) < 0.9 else np.cross(a_world, [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(a_world, u)
    results = []
    failed = False
    for _ in range(cycles):
        jitter = rng.normal(0.0, sigma_mm, 2)
        s_world = screw_mm * MM + (jitter[0] * u + jitter[1] * v) * MM
        com, rot = sim._pose()
        s_local = rot.T @ (s_world - com)
        a_local = rot.T @ a_world
        ok = True
        for dur, f0, f1, tsign in ((0.15, 0.0, press, 0.0), (0.2, press, press, 1.0), (0.2, press, press, -1.0), (0.15, press, 0.0, 0.0)):
            steps = max(1, int(dur / p.timestep))
            for k in range(steps):
                f = f0 + (f1 - f0) * (k + 1) / steps
                com, rot = sim._pose()
                a = rot @ a_local
                s = com + rot @ s_local
                d.xfrc_applied[sim.body, :3] = f * a
                d.xfrc_applied[sim.body, 3:] = np.cross(s - com, f * a) + tsign * torque_nmm * MM * a
                mj.mj_step(m, d)
                if k % 20 == 0:
                    com, rot = sim._pose()
                    r = rot0.T @ rot
                    tilt = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2))))
                    moved = float(np.linalg.norm(com - com0)) / MM
                    if not (math.isfinite(moved) and moved < p.tol_mm and tilt < p.tol_deg):
                        ok = False
        d.xfrc_applied[sim.body] = 0.0
        failed = failed or not ok
        results.append(ok and not failed)
    return results


def experiments(data: dict[str, Any], mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None, cycles: int = 10,
                sigma_mm: float = 1.0, presses: tuple[float, ...] = (18.0, 25.0), torque_nmm: float = 300.0, clamp_force: float = 50.0,
                seed: int = 0, params: SimParams | None = None) -> dict[str, Any]:
    """The paper's experiments, simulated: repeatability per screw at each press, balloons vs a rigid clamp."""
    p = params or SimParams(mu=float(data["inputs"]["config"].get("mu", 0.5)))
    base = scene_from_plan(data, None, mesh)
    balloons = Simulator(base, p)
    clamp = Simulator(clamp_scene(base, np.array(data["inputs"]["mesh"]["bounds_mm"], float), clamp_force), p)
    rows: list[dict[str, Any]] = []
    for s in data["inputs"]["screws"]:
        row: dict[str, Any] = {"id": s["id"]}
        for press in presses:
            for name, sim, cf in (("balloons", balloons, 0.0), ("clamp", clamp, clamp_force)):
                rng = np.random.default_rng([seed, int(press * 10), len(rows)])
                ok = run_cycles(sim, np.array(s["position"], float), np.array(s["axis"], float), press, torque_nmm, cycles, sigma_mm, rng, cf)
                row[f"{name}_{press:g}N"] = sum(ok) / len(ok)
        rows.append(row)
    return {
        "note": "simulated in MuJoCo, not the paper's hardware results",
        "cycles": cycles, "sigma_mm": sigma_mm, "torque_nmm": torque_nmm, "clamp_force_n": clamp_force, "seed": seed,
        "presses_n": list(presses), "rows": rows,
    }


def render_frames(sim: Simulator, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], press: float, folder: Path,
                  n_frames: int = 24, size: tuple[int, int] = (480, 360)) -> list[Path]:
    """PNG frames of one screw's ramp, rendered offscreen.

    Raises:
        ConfigError: when no OpenGL context can be made (set MUJOCO_GL=egl or osmesa).
    """
    import matplotlib.pyplot as plt

    mj = sim.mj
    try:
        renderer = mj.Renderer(sim.model, height=size[1], width=size[0])
    except Exception as exc:  # no display, no EGL/OSMesa
        raise ConfigError(f"no OpenGL context for offscreen rendering ({exc}); set MUJOCO_GL=egl or MUJOCO_GL=osmesa") from None
    p = sim.params
    sim._reset()
    for _ in range(int(p.settle_s / p.timestep)):
        mj.mj_step(sim.model, sim.data)
    folder.mkdir(parents=True, exist_ok=True)
    com0, rot0 = sim._pose()
    cam = mj.MjvCamera()
    cam.lookat[:] = com0
    cam.distance = 4.0 * float(np.max(np.ptp(sim.scene.contacts, axis=0))) + 0.15
    cam.elevation, cam.azimuth = -25.0, 120.0
    s_local = rot0.T @ (screw_mm * MM - com0)
    a_local = rot0.T @ (axis / np.linalg.norm(axis))
    total = int((p.ramp_s + p.hold_s) / p.timestep)
    every = max(1, total // n_frames)
    paths: list[Path] = []
    for k in range(total):
        f = press * min(1.0, (k + 1) * p.timestep / p.ramp_s)
        com, rot = sim._pose()
        a = rot @ a_local
        s = com + rot @ s_local
        sim.data.xfrc_applied[sim.body, :3] = f * a
        sim.data.xfrc_applied[sim.body, 3:] = np.cross(s - com, f * a)
        mj.mj_step(sim.model, sim.data)
        if k % every == 0:
            renderer.update_scene(sim.data, camera=cam)
            path = folder / f"frame_{len(paths):03d}.png"
            plt.imsave(path, renderer.render())
            paths.append(path)
    renderer.close()
    return paths
