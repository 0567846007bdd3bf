"""The MuJoCo scene of a planned fixture: the part on sprung balloon pads.

Needs the optional ``mujoco`` package (``pip install vacfix[sim]``). SI units
inside MuJoCo (m, kg, N, N·m, rad); the plan's mm, N, N·mm outside.

The scene runs the judge's physics (the compliance model), so that "the
judge says holds" implies "MuJoCo holds" and MuJoCo's failures are limits the
judge names:

* **Part**: a free body with its mass, COM and inertia (:func:`inertia_from_mesh`).
* **Balloon j**: a *sprung pad body* at the contact p_j, its z axis the cup
  normal n_j (into the part), attached to the world by three slide and three
  hinge joints about its local axes (t1, t2, n) whose stiffnesses are the
  6-DOF linear spring of the judge::

      k_t, k_t, k_n  (N/m)     k_b = k_n r^2 / 2, k_b, k_tau = k_t r^2  (N·m/rad)

  k_n, k_t from the cup file (``stiffness_normal_n_mm``,
  ``stiffness_tangential_n_mm``), r its radius. The pad's weight is
  compensated (``gravcomp``), so the springs carry the part alone; its
  inertia (a small disk, :attr:`SimParams.pad_mass_ratio`, plus the joints'
  armature below) is numerical only: it moves with the part while the cup
  holds, and it sets how stiff the ring contacts are.
* **Damping** near-critical for the part's mass: each pad joint has
  c = 2 zeta sqrt(k M / n) (zeta = :attr:`SimParams.damping_ratio`, 1), M the
  part's mass for the slides and its inertia about the pad's axis through the
  COM for the hinges: each DOF critically damped as if it alone carried its
  1/n share of the part (the vertical mode of n equal cups is then exactly
  critical; a 2-cup part's rocking about the cup line, which only the bending
  springs hold, is damped too). Joint damping is integrated implicitly
  (``implicitfast``); each joint gets an armature c·dt
  (:attr:`SimParams.armature_steps`) so that the implicit damping changes a
  pad's velocity by at most its own size per step; without it light pads ring
  in a limit cycle against their contacts (measured: 6 µm peak to peak).
* **Ring**: the pad touches the part on the cup's ring: spheres on radius r
  (:attr:`SimParams.ring_spheres`, optionally one at the centre), their tops
  in the contact plane, against a thin square patch geom on the part at p_j
  (half-side 1.5 r, so the ring stays on it through a few mm of sliding).
  Only these explicit pairs collide. Contacts are soft constraints with the
  shortest safe time constant tc (2 timesteps) and impedance d
  (:attr:`SimParams.contact_impedance`): their static stiffness is about
  m_eff / ((1 - d) tc^2) per sphere (m_eff the contact's effective mass,
  mostly the pad's armature), hundreds of times a balloon's k_n (series
  compliance under 1 %, measured in ``tests/test_sim_stiffness.py``).
* **Vacuum**: one actuator per pad pulls pad and part together with f_max
  along the cup normal at the cup's centre (a ``general`` actuator on a site
  pair, ``SimParams.suction = "centre"``). It acts between pad and part, so
  the balloon's springs do not feel it (the pre-compression balancing the
  vacuum at rest), and the contact solver answers with ring normal forces
  larger by f_max: the cup's contact load is N + f_max, its friction budget
  mu (N + f_max) (elliptic cones, condim 3 per ring sphere, so torsion is
  carried by the ring's friction at radius r), and it pulls off when
  N < -f_max. MuJoCo's own ``adhesion`` actuator (``suction="adhesion"``)
  does the same through the contacts' normals, as its documentation says
  (the force is injected at the body's active contacts, split evenly, and
  the solver's normal forces grow by it), and passes the same tests; it is
  not the default because its resultant sits at the centroid of the
  touching spheres: when one ring sphere lifts, the pull moves towards the
  loaded side by r/(m - 1), a positive feedback that tears the whole ring
  off at the first lift, so any flicker of a sphere near peel releases the
  part. The centre pull stays where a vacuum over the sealed disk acts.
  Verified in ``tests/test_sim_known_answers.py`` (both modes) on a box on
  three vertical cups: the contact normal forces MuJoCo reports sum per cup
  to the spring force + f_max (within 2 %); a slow sideways push in the cups'
  plane slides the part at mu (m g + 3 f_max) with suction (11.09 N for
  11.00 N) and at mu m g without it (2.56 N for 2.45 N, the excess is the
  ramp's overshoot before the part has moved 1 mm); an upward pull at the
  COM lifts it at m g + 3 f_max (22.09 N for 22.00 N).
* **Seal**: a cup whose ring opens (a ring sphere out of contact for
  :attr:`SimParams.seal_loss_s`) loses its vacuum for the rest of the run
  (``vacfix.sim.run``), as does a cup no sphere of which touches: the judge's
  peel limit |M| > (r/2)(N + f_max) is where the first point of a continuous
  ring lifts (12 spheres lift between 1 and 1.035 times that). Measured:
  MuJoCo's first ring opens within 2 % of the judge's peel press, and the
  part then fails. Near peel the last sphere carries nm of penetration, so
  the solver runs at tolerance 1e-12 (:attr:`SimParams.solver_tolerance`).

Everything comes from the plan (cup file, part, config); :class:`SimParams`
(:mod:`vacfix.sim.params`) holds the numerical choices with documented
defaults, and :mod:`vacfix.sim.mjcf` writes the MJCF text (:func:`scene_xml`);
both stay importable from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError
from vacfix.inputs.cups import CupModel
from vacfix.io.plan_file import PlanFile
from vacfix.sim.mjcf import ring_sphere_names, scene_xml
from vacfix.sim.params import SimParams

MM = 1e-3
"""Metres per millimetre."""


def require_mujoco() -> Any:
    """Import mujoco or say how to get it."""
    try:
        import mujoco
    except ImportError:
        raise ConfigError("the dynamic check needs MuJoCo: pip install 'vacfix[sim]' (or pip install mujoco)") from None
    return mujoco


def _cup_default(key: str) -> float:
    """The catalogue's documented default of a CupModel field."""
    return float(CupModel.__dataclass_fields__[key].default)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Scene:
    """What the MJCF is built from (SI units)."""

    mass: float
    """Part mass (kg)."""
    com: NDArray[np.float64]
    """(3,) m, world frame."""
    inertia: NDArray[np.float64]
    """(3, 3) kg m^2 about the COM, world axes."""
    contacts: NDArray[np.float64]
    """(n, 3) m, cup contact points p_j."""
    normals: NDArray[np.float64]
    """(n, 3) unit cup normals n_j, into the part."""
    radius: float
    """Cup radius r (m)."""
    f_max: float
    """Suction limit per cup (N): the adhesion gain."""
    k_normal: float
    """Balloon normal stiffness k_n (N/m), the cup file's."""
    k_tangential: float
    """Balloon tangential stiffness k_t (N/m), the cup file's."""
    mesh_file: str | None = None
    """Visual mesh (STL, metres) referenced by the MJCF."""
    extra_xml: str = ""
    """Additional worldbody XML (e.g. a clamp)."""
    extra_actuators: str = ""
    """Additional actuator XML (after the adhesion actuators)."""
    extra_part_geoms: str = ""
    """Additional geoms of the part body."""
    extra_ctrl: float = 0.0
    """Control of the extra actuators (the clamp force, N)."""

    def __post_init__(self) -> None:
        n = np.asarray(self.normals, float).reshape(-1, 3)
        if np.asarray(self.contacts).reshape(-1, 3).shape != n.shape:
            raise ConfigError(f"scene: {len(self.contacts)} contacts but {len(n)} normals")
        if n.size and not np.all(np.linalg.norm(n, axis=1) > 1e-9):
            raise ConfigError("scene: a cup normal has zero length")
        for key in ("mass", "radius", "k_normal", "k_tangential"):
            if not (math.isfinite(getattr(self, key)) and getattr(self, key) > 0):
                raise ConfigError(f"scene: {key} must be a positive number, got {getattr(self, key)!r}")
        if not (math.isfinite(self.f_max) and self.f_max >= 0):
            raise ConfigError(f"scene: f_max must be >= 0, got {self.f_max!r}")

    @property
    def n_cups(self) -> int:
        """Number of balloon pads."""
        return int(np.asarray(self.contacts).reshape(-1, 3).shape[0])

    def cup_stiffness(self) -> NDArray[np.float64]:
        """(6,) the diagonal D of one balloon's spring in its local frame (t1, t2, n):
        k_t, k_t, k_n (N/m), k_b, k_b, k_tau (N·m/rad)."""
        r2 = self.radius**2
        return np.array([self.k_tangential, self.k_tangential, self.k_normal,
                         self.k_normal * r2 / 2.0, self.k_normal * r2 / 2.0, self.k_tangential * r2])

    def frames(self) -> NDArray[np.float64]:
        """(n, 3, 3) each pad's local frame, columns (t1, t2, n), world axes."""
        return cup_frames(self.normals)

    def pad_damping(self, damping_ratio: float) -> NDArray[np.float64]:
        """(n, 6) damping of each pad joint (N·s/m, N·m·s/rad), in the order of :meth:`cup_stiffness`.

        c = 2 zeta sqrt(k M / n): each pad DOF critically damped (zeta = 1) as if it
        alone carried its share of the part: M the part's mass for the slides, its
        inertia about the pad's axis through the COM for the hinges (the mean of
        the two tangent axes for both bending hinges, so that a pad stays
        symmetric about its normal and loads its ring evenly).
        """
        k = self.cup_stiffness()
        frames = self.frames()  # (n, 3, 3)
        inertia = np.einsum("nia,ij,nja->na", frames, self.inertia, frames)  # (n, 3) a^T I a per local axis
        inertia[:, :2] = inertia[:, :2].mean(axis=1, keepdims=True)
        share = np.concatenate([np.full((self.n_cups, 3), self.mass), inertia], axis=1) / max(self.n_cups, 1)  # (n, 6)
        return np.asarray(2.0 * damping_ratio * np.sqrt(k[None, :] * share), dtype=np.float64)


def cup_frames(normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 3, 3) local frames (columns t1, t2, n): the smallest rotation taking +z to each normal.

    Args:
        normals: (n, 3) cup normals (normalised here).
    """
    n = np.asarray(normals, float).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    out = np.empty((len(n), 3, 3))
    for j, nj in enumerate(n):
        c = float(nj[2])
        if c < -1.0 + 1e-12:  # pointing straight down: half turn about x
            out[j] = np.diag([1.0, -1.0, -1.0])
            continue
        v = np.array([-nj[1], nj[0], 0.0])  # z x n
        vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
        out[j] = np.eye(3) + vx + vx @ vx / (1.0 + c)  # Rodrigues for the rotation z -> n
    return out


def scene_from_contacts(mass_kg: float, com_mm: NDArray[np.float64], inertia: NDArray[np.float64], points_mm: NDArray[np.float64],
                        normals: NDArray[np.float64], cup: CupModel, mesh_file: str | None = None) -> Scene:
    """A scene from contacts in the plan's units (mm, kg) and a cup model.

    Args:
        mass_kg: part mass.
        com_mm: (3,) COM, mm.
        inertia: (3, 3) kg m^2 about the COM, world axes.
        points_mm: (n, 3) contact points, mm.
        normals: (n, 3) cup normals into the part.
        cup: the balloon hand (radius, f_max, stiffnesses).
        mesh_file: optional visual mesh (STL in metres).
    """
    return Scene(
        mass=float(mass_kg), com=np.asarray(com_mm, float) * MM, inertia=np.asarray(inertia, float),
        contacts=np.asarray(points_mm, float).reshape(-1, 3) * MM, normals=np.asarray(normals, float).reshape(-1, 3),
        radius=cup.radius_mm * MM, f_max=cup.f_max_n, k_normal=cup.stiffness_normal_n_mm * 1000.0,
        k_tangential=cup.stiffness_tangential_n_mm * 1000.0, mesh_file=mesh_file,
    )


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
    return np.asarray(inertia * MM * MM, dtype=np.float64)


def scene_from_plan(plan: PlanFile, n: int | None = None, mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None,
                    mesh_file: str | None = None) -> Scene:
    """A scene for configuration n of a plan (default: the plan's).

    The cup's radius, f_max and stiffnesses come from the plan's cup; without
    a mesh the inertia is that of the bounding box.

    Raises:
        ConfigError: when the plan has no configuration n.
    """
    n = n or plan.chosen_n
    c = plan.configurations.get(n) if n is not None else None
    if c is None:
        have = sorted(k for k, v in plan.configurations.items() if v is not None)
        raise ConfigError(f"the plan has no {n}-module configuration (it has {have}): pick one of those")
    com = np.asarray(plan.com, float)
    mass = float(plan.mass_kg)
    if mesh is not None:
        inertia = inertia_from_mesh(mesh[0], mesh[1], mass, com)
    else:
        lo, hi = plan.mesh.bounds
        e = (hi - lo) * MM
        inertia = mass / 12.0 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    cup = plan.cup
    return Scene(
        mass=mass,
        com=com * MM,
        inertia=inertia,
        contacts=np.asarray(c.points, float).reshape(-1, 3) * MM,
        normals=np.asarray(c.normals, float).reshape(-1, 3),
        radius=float(cup.radius_mm) * MM,
        f_max=float(cup.f_max_n),
        k_normal=float(cup.stiffness_normal_n_mm) * 1000.0,
        k_tangential=float(cup.stiffness_tangential_n_mm) * 1000.0,
        mesh_file=mesh_file,
    )


_MOVED = {"Simulator": "simulator", "Trace": "press", "simulate_plan": "run", "render_frames": "frames", "model_verdicts": "run",
          "experiments": "experiments", "clamp_scene": "experiments", "run_cycles": "experiments"}


def __getattr__(name: str) -> Any:
    """Names that moved to ``vacfix.sim.simulator``, ``vacfix.sim.press``, ``vacfix.sim.run``, ``vacfix.sim.frames`` and
    ``vacfix.sim.experiments`` stay importable from here
    until every caller imports them from ``vacfix.sim``."""
    if name in _MOVED:
        import importlib

        return getattr(importlib.import_module(f"vacfix.sim.{_MOVED[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "MM",
    "Scene",
    "SimParams",
    "cup_frames",
    "inertia_from_mesh",
    "require_mujoco",
    "ring_sphere_names",
    "scene_from_contacts",
    "scene_from_plan",
    "scene_xml",
]
