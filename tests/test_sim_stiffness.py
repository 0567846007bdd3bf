"""The MuJoCo scene's static stiffness equals the cup file's: K = sum_j G_j^T D G_j.

The reference is written here from the judge's definition, not taken from the
code under test: cup j at p_j with frame R_j = (t1, t2, n_j) is a 6-DOF linear
spring D = diag(k_t, k_t, k_n, k_n r^2/2, k_n r^2/2, k_t r^2) in its local
frame; a twist (delta, theta) of the part about its COM c moves the cup's point
by R_j^T (delta + theta x (p_j - c)) and turns it by R_j^T theta.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")

from vacfix.inputs.cups import CupModel  # noqa: E402
from vacfix.sim import PressLoad, Segment, SimParams, Simulator, scene_from_contacts  # noqa: E402
from vacfix.sim.scene import MM, Scene  # noqa: E402

CUP = CupModel(name="stiff", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
PTS_MM = np.array([[-40.0, -20, 0], [40, -20, 0], [0, 25, 0]])
COM_MM = np.array([0.0, 0.0, 15.0])
MASS = 0.5


def box_inertia(extent_m: np.ndarray) -> np.ndarray:
    e = np.asarray(extent_m, float)
    return MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])


def tilted_normals() -> np.ndarray:
    n = np.array([[0.15, -0.2, 1.0], [-0.25, 0.05, 1.0], [0.0, 0.3, 1.0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


SCENES = {
    # three cups 40 mm apart: their normal and tangential springs hold the part (bending, torsion: ~2 % of K)
    "three vertical cups": (PTS_MM, np.tile([0, 0, 1.0], (3, 1)), COM_MM, 1.0),
    "three tilted cups": (PTS_MM, tilted_normals(), COM_MM, 1.0),
    # one cup under a low COM: K = D at its point, so bending k_n r^2/2 and torsion k_t r^2 are measured
    # (gravity's tipping moment m g h is 1.3 % of k_b); smaller moments keep it below peel and twist
    "one cup": (np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]), np.array([0.0, 0.0, 3.0]), 0.2),
}


def build(name: str) -> Scene:
    points, normals, com, _ = SCENES[name]
    return scene_from_contacts(MASS, com, box_inertia([0.1, 0.06, 0.03]), points, normals, CUP)


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def frame(n: np.ndarray) -> np.ndarray:
    """Any right-handed frame (t1, t2, n) as columns: D is symmetric about n, so K does not depend on t1."""
    n = n / np.linalg.norm(n)
    t1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    return np.column_stack([t1, np.cross(n, t1), n])


def reference_stiffness(points_m: np.ndarray, normals: np.ndarray, com_m: np.ndarray, cup: CupModel) -> np.ndarray:
    """(6, 6) K = sum_j G_j^T D G_j in SI units (N/m, N, N·m/rad), twist (delta, theta) about the COM."""
    k_n, k_t, r = cup.stiffness_normal_n_mm * 1e3, cup.stiffness_tangential_n_mm * 1e3, cup.radius_mm * 1e-3
    d = np.diag([k_t, k_t, k_n, k_n * r**2 / 2, k_n * r**2 / 2, k_t * r**2])
    k = np.zeros((6, 6))
    for p, n in zip(points_m, normals):
        rt = frame(n).T
        g = np.zeros((6, 6))
        g[:3, :3] = rt
        g[:3, 3:] = -rt @ skew(p - com_m)  # theta x (p - c) = -(p - c) x theta
        g[3:, 3:] = rt
        k += g.T @ d @ g
    return k


def measured_twist(sim: Simulator, force_n: np.ndarray, moment_nm: np.ndarray) -> np.ndarray:
    """(6,) static displacement (m) and rotation (rad) of the part under a wrench at its COM, from the settled pose."""
    ref = sim.settle()
    com_mm = ref.com / MM
    if np.linalg.norm(force_n) > 0:
        load = PressLoad(com_mm, force_n)
        magnitude = float(np.linalg.norm(force_n))
    else:
        load = PressLoad(com_mm, moment_nm, torque_nmm=float(np.linalg.norm(moment_nm)) / MM)
        magnitude = 0.0
    tr = sim.press(load, [Segment(0.1, magnitude), Segment(0.2, magnitude)], ref)
    return np.concatenate([tr.offset_mm * MM, tr.rotation_rad])


LOADS = {
    # name: (force N, moment N·m) — all well below every cup limit (no slip, no peel, no pull-off)
    "vertical": (np.array([0.0, 0.0, -5.0]), np.zeros(3)),
    "horizontal": (np.array([3.0, 0.0, 0.0]), np.zeros(3)),
    "tilting moment": (np.zeros(3), np.array([0.1, 0.0, 0.0])),
    "twisting moment": (np.zeros(3), np.array([0.0, 0.0, 0.05])),
}


@pytest.fixture(scope="module", params=sorted(SCENES))
def scene_and_sim(request) -> tuple[str, Scene, Simulator]:
    scene = build(request.param)
    return request.param, scene, Simulator(scene, SimParams())


@pytest.mark.parametrize("load", sorted(LOADS))
def test_measured_stiffness_equals_the_cup_files(scene_and_sim, load):
    name, scene, sim = scene_and_sim
    points, normals, com, moment_scale = SCENES[name]
    force, moment = LOADS[load]
    moment = moment * moment_scale
    wrench = np.concatenate([force, moment])
    k = reference_stiffness(points * MM, normals, com * MM, CUP)
    expected = np.linalg.solve(k, wrench)
    got = measured_twist(sim, force, moment)
    # compliance along the load (work-conjugate) and every component that matters, each within 10 %
    assert wrench @ got == pytest.approx(wrench @ expected, rel=0.10)
    lever = 0.05 * moment_scale  # m: compares rotations with displacements at the part's scale
    scale = np.r_[np.ones(3), np.full(3, lever)]
    big = np.abs(expected * scale) > 0.2 * np.max(np.abs(expected * scale))
    np.testing.assert_allclose(got[big], expected[big], rtol=0.10)
    residual = np.abs((got - expected) * scale)
    assert np.all(residual <= 0.10 * np.max(np.abs(expected * scale))), (got, expected)


def test_series_compliance_of_the_pad_contacts_is_small(scene_and_sim):
    """The ring contacts are much stiffer than the balloon: the part's sink is nearly all spring deflection."""
    _, scene, sim = scene_and_sim
    sim.settle()
    frames = scene.frames()
    for j in range(scene.n_cups):
        jid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, f"cup{j + 1}_sn")
        spring = -sim.data.qpos[sim.model.jnt_qposadr[jid]]  # pad moved along -n: balloon compressed
        # the part's material point at p_j, moved along -n
        pos = sim.data.xpos[sim.body] + sim.data.xmat[sim.body].reshape(3, 3) @ scene.contacts[j]
        part = -(pos - scene.contacts[j]) @ frames[j][:, 2]
        assert spring > 0 and part > 0
        assert spring / part > 0.95, (j, spring, part)


def test_settled_part_is_still(scene_and_sim):
    """No limit cycle of the pads against their contacts: the settled part stays put."""
    _, _, sim = scene_and_sim
    ref = sim.settle()
    for _ in range(400):
        mujoco.mj_step(sim.model, sim.data)
    assert np.linalg.norm(sim.data.xipos[sim.body] - ref.com) / MM < 1e-3  # mm over 0.2 s
    lin, ang = sim.part_speed()
    assert lin < 0.01 and ang < 0.01


def test_scene_carries_the_cup_files_stiffness_and_frames():
    scene = build("three tilted cups")
    sim = Simulator(scene, SimParams())
    r = CUP.radius_mm * MM
    k_n, k_t = CUP.stiffness_normal_n_mm * 1e3, CUP.stiffness_tangential_n_mm * 1e3
    for j in range(3):
        got = [sim.model.jnt_stiffness[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, f"cup{j + 1}_{s}")]
               for s in ("st1", "st2", "sn", "rt1", "rt2", "rn")]
        np.testing.assert_allclose(got, [k_t, k_t, k_n, k_n * r**2 / 2, k_n * r**2 / 2, k_t * r**2], rtol=1e-6)
        body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, f"cup{j + 1}")
        np.testing.assert_allclose(sim.data.xmat[body].reshape(3, 3)[:, 2], scene.normals[j], atol=1e-9)
