"""The MJCF text of a scene: the part's free body, one sprung pad body per balloon, the ring contact pairs and
the vacuum actuators (:mod:`vacfix.sim.scene` says what each models and why)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING
from xml.sax.saxutils import escape

import numpy as np
from numpy.typing import NDArray

from vacfix.sim.params import SimParams

if TYPE_CHECKING:
    from vacfix.sim.scene import Scene


def _vec(v: NDArray[np.float64] | list[float] | tuple[float, ...]) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def ring_sphere_names(j: int, p: SimParams) -> list[str]:
    """Geom names of pad j's ring spheres (0-based j), in ring order."""
    return [f"cup{j + 1}_ring{k}" for k in range(p.ring_spheres)]



def scene_xml(scene: Scene, p: SimParams) -> str:
    """The MJCF text of a scene (see :mod:`vacfix.sim.scene` for what it models)."""
    damping = scene.pad_damping(p.damping_ratio)  # (n, 6)
    frames = scene.frames()  # (n, 3, 3)
    parts = _head(scene, p) + _part_body(scene, frames)
    for j in range(scene.n_cups):
        parts += _pad_body(scene, p, j, frames[j], damping[j])
    if scene.extra_xml:
        parts.append(scene.extra_xml)
    parts.append("  </worldbody>")
    parts += _contacts(scene, p) + _actuators(scene, p)
    return "\n".join(parts)


def _head(scene: Scene, p: SimParams) -> list[str]:
    """The options (solver, integrator, timestep), the defaults (only explicit pairs collide) and the mesh asset."""
    dt = p.timestep
    parts = [
        '<mujoco model="vacfix fixture">',
        '  <compiler angle="radian"/>',
        f'  <option timestep="{dt:.6g}" cone="elliptic" impratio="{p.impratio:.6g}" integrator="implicitfast" '
        f'noslip_iterations="{p.noslip_iterations}" tolerance="{p.solver_tolerance:.3g}"/>',
        '  <size memory="40M"/>',
        '  <visual><headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6"/><rgba haze="1 1 1 1"/></visual>',
        "  <default>",
        '    <geom contype="0" conaffinity="0"/>',
        '    <default class="pad"><geom rgba="0.13 0.4 0.67 1"/></default>',
        "  </default>",
    ]
    if scene.mesh_file:
        parts += ["  <asset>", f'    <mesh name="part" file="{escape(scene.mesh_file)}"/>', "  </asset>"]
    return parts


def _part_body(scene: Scene, frames: NDArray[np.float64]) -> list[str]:
    """The world's light and the part: a free body with its inertia, its mesh, and per pad the contact patch and the
    site the vacuum pulls.

    Args:
        frames: (n, 3, 3) each pad's local frame (:meth:`Scene.frames`).
    """
    patch_half = 1.5 * scene.radius
    patch_thick = 0.0005
    inertia = scene.inertia
    full = _vec((inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]))
    parts = ["  <worldbody>", '    <light pos="0 0 1" dir="0 0 -1"/>', '    <body name="part" pos="0 0 0">', "      <freejoint/>",
             f'      <inertial pos="{_vec(scene.com)}" mass="{scene.mass:.9g}" fullinertia="{full}"/>']
    if scene.mesh_file:
        parts.append('      <geom name="part_mesh" type="mesh" mesh="part" group="1" rgba="0.8 0.8 0.8 0.5"/>')
    for j in range(scene.n_cups):
        c, rj = scene.contacts[j], frames[j]
        centre = c + rj[:, 2] * patch_thick  # the patch's lower face in the contact plane
        parts.append(f'      <geom name="part_pad{j + 1}" type="box" size="{patch_half:.6g} {patch_half:.6g} {patch_thick}" '
                     f'pos="{_vec(centre)}" xyaxes="{_vec(rj[:, 0])} {_vec(rj[:, 1])}" rgba="0.9 0.5 0.2 1"/>')
        parts.append(f'      <site name="cup{j + 1}_vacuum_part" pos="{_vec(c)}" xyaxes="{_vec(rj[:, 0])} {_vec(rj[:, 1])}" size="0.001"/>')
    if scene.extra_part_geoms:
        parts.append(scene.extra_part_geoms)
    parts.append("    </body>")
    return parts


def _pad_body(scene: Scene, p: SimParams, j: int, rj: NDArray[np.float64], damping: NDArray[np.float64]) -> list[str]:
    """Pad j (0-based): a weight-compensated body on six sprung, damped joints along and about its local axes, with
    its ring of spheres.

    Args:
        rj: (3, 3) the pad's local frame, columns (t1, t2, n).
        damping: (6,) its joints' damping (:meth:`Scene.pad_damping`).
    """
    dt = p.timestep
    rho = p.sphere_ratio * scene.radius
    pad_mass = p.pad_mass_ratio * scene.mass
    # a thin disk (A + B = C), C a hair smaller so that printing 9 digits never breaks MuJoCo's A + B >= C
    pad_inertia = (pad_mass * scene.radius**2 / 4.0, pad_mass * scene.radius**2 / 4.0, pad_mass * scene.radius**2 / 2.0 * (1 - 1e-6))
    stiff = scene.cup_stiffness()
    names = ("t1", "t2", "n")
    c = scene.contacts[j]
    parts = [f'    <body name="cup{j + 1}" pos="{_vec(c)}" xyaxes="{_vec(rj[:, 0])} {_vec(rj[:, 1])}" gravcomp="1" childclass="pad">',
             f'      <inertial pos="0 0 0" mass="{pad_mass:.9g}" diaginertia="{_vec(pad_inertia)}"/>',
             f'      <site name="cup{j + 1}_vacuum" pos="0 0 0" size="0.001"/>']
    for k, (ax, kind) in enumerate([((1, 0, 0), "slide"), ((0, 1, 0), "slide"), ((0, 0, 1), "slide"),
                                    ((1, 0, 0), "hinge"), ((0, 1, 0), "hinge"), ((0, 0, 1), "hinge")]):
        label = f"{'s' if kind == 'slide' else 'r'}{names[k % 3]}"
        c_jk = float(damping[k])
        parts.append(f'      <joint name="cup{j + 1}_{label}" type="{kind}" axis="{_vec(ax)}" pos="0 0 0" '
                     f'stiffness="{stiff[k]:.9g}" damping="{c_jk:.9g}" armature="{p.armature_steps * c_jk * dt:.9g}"/>')
    parts.append(f'      <geom name="cup{j + 1}_body" type="cylinder" size="{scene.radius:.6g} {2 * rho:.6g}" '
                 f'pos="0 0 {-4 * rho:.6g}" group="1"/>')
    for k, name in enumerate(ring_sphere_names(j, p)):
        t = 2 * math.pi * k / p.ring_spheres
        x, y = scene.radius * math.cos(t), scene.radius * math.sin(t)
        parts.append(f'      <geom name="{name}" type="sphere" size="{rho:.6g}" pos="{x:.6g} {y:.6g} {-rho:.6g}"/>')
    if p.centre_sphere:
        parts.append(f'      <geom name="cup{j + 1}_centre" type="sphere" size="{rho:.6g}" pos="0 0 {-rho:.6g}"/>')
    parts.append("    </body>")
    return parts


def _contacts(scene: Scene, p: SimParams) -> list[str]:
    """The explicit contact pairs: each pad's ring spheres (and centre sphere) against its patch on the part."""
    if not scene.n_cups:
        return []
    dt = p.timestep
    d = p.contact_impedance
    contact_solref = f"{2 * dt:.6g} 1"  # the shortest time constant MuJoCo keeps stable, critically damped
    contact_solimp = f"{d:.6g} {d:.6g} 0.001"  # constant impedance: static stiffness m_eff / ((1 - d) tc^2)
    parts = ["  <contact>"]
    for j in range(scene.n_cups):
        geoms = ring_sphere_names(j, p) + ([f"cup{j + 1}_centre"] if p.centre_sphere else [])
        for g in geoms:
            parts.append(f'    <pair geom1="part_pad{j + 1}" geom2="{g}" condim="3" friction="{p.mu:.6g} {p.mu:.6g} 0 0 0" '
                         f'solref="{contact_solref}" solimp="{contact_solimp}"/>')
    parts.append("  </contact>")
    return parts


def _actuators(scene: Scene, p: SimParams) -> list[str]:
    """The vacuum actuators (one per pad, ``SimParams.suction``), the extra ones, and the end of the document."""
    parts = ["  <actuator>"]
    for j in range(scene.n_cups):
        if p.suction == "adhesion":
            parts.append(f'    <adhesion name="suction{j + 1}" body="cup{j + 1}" ctrlrange="0 1" gain="{scene.f_max:.9g}"/>')
        else:  # pulls the part's site towards the pad's along -n (the pad's z), the pad towards the part: equal and opposite
            parts.append(f'    <general name="suction{j + 1}" site="cup{j + 1}_vacuum_part" refsite="cup{j + 1}_vacuum" gear="0 0 -1 0 0 0" '
                         f'ctrlrange="0 1" gainprm="{scene.f_max:.9g}"/>')
    if scene.extra_actuators:
        parts.append(scene.extra_actuators)
    return parts + ["  </actuator>", "</mujoco>", ""]
