"""Known answers of the MuJoCo scene: a flat box on vertical cups.

With three vertical cups in an equilateral triangle around the COM each cup
carries N_j = m g / 3 at rest, so the part sinks m g / (3 k_n), a slow
sideways push in the cups' plane slides it at mu sum_j (N_j + f_max) (the
vacuum adds to the friction budget; without it mu m g), and a slow upward pull
at the COM lifts it off at m g + 3 f_max. The peel test compares the press at
which MuJoCo's first ring opens with the judge's peel limit
|M| > (r/2)(N + f_max), computed here from the linear-spring definition.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")

from vacfix.inputs.cups import CupModel  # noqa: E402
from vacfix.sim import PressLoad, Segment, SimParams, Simulator, scene_from_contacts  # noqa: E402
from vacfix.sim.scene import MM, Scene  # noqa: E402

CUP = CupModel(name="known", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
MASS = 0.5
MU = 0.5
COM_MM = np.array([0.0, 0.0, 15.0])
ANGLES = np.radians([90.0, 210.0, 330.0])
TRIANGLE_MM = np.c_[40 * np.cos(ANGLES), 40 * np.sin(ANGLES), np.zeros(3)]  # centroid under the COM
TOL_MM, TOL_DEG = 1.0, 1.0


def box_inertia() -> np.ndarray:
    e = np.array([0.1, 0.1, 0.03])
    return MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])


def triangle_scene() -> Scene:
    return scene_from_contacts(MASS, COM_MM, box_inertia(), TRIANGLE_MM, np.tile([0, 0, 1.0], (3, 1)), CUP)


@pytest.fixture(scope="module")
def sim() -> Simulator:
    return Simulator(triangle_scene(), SimParams(mu=MU))


def gravity(sim: Simulator) -> float:
    return float(-sim.model.opt.gravity[2])


def slow_ramp(sim: Simulator, point_mm: np.ndarray, axis: np.ndarray, expected_n: float, duration_s: float = 2.0) -> float:
    """Ramp quickly to 70 % of the expected limit, then slowly to 130 %: the press at which the part leaves tolerance."""
    ref = sim.settle()
    tr = sim.press(PressLoad(point_mm, axis), [Segment(0.2, 0.7 * expected_n), Segment(duration_s, 1.3 * expected_n)], ref)
    return tr.first_exceed_press(TOL_MM, TOL_DEG)


def test_settled_sink_is_the_weight_over_three_normal_springs(sim):
    ref = sim.settle()
    sink_mm = (COM_MM[2] * MM - ref.com[2]) / MM
    expected = MASS * gravity(sim) / (3 * CUP.stiffness_normal_n_mm)
    assert sink_mm == pytest.approx(expected, rel=0.10)
    assert np.linalg.norm(ref.com[:2] - COM_MM[:2] * MM) / MM < 0.01 * expected + 1e-6  # straight down


@pytest.mark.parametrize("suction", ["centre", "adhesion"])
def test_sideways_push_slides_at_the_friction_budget_with_the_vacuum(suction):
    sim = Simulator(triangle_scene(), SimParams(mu=MU, suction=suction))
    expected = MU * (MASS * gravity(sim) + 3 * CUP.f_max_n)  # mu sum_j (N_j + f_max), N_j = m g / 3
    got = slow_ramp(sim, np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), expected)  # in the cups' plane: no moment
    assert got == pytest.approx(expected, rel=0.10)


def test_without_the_vacuum_the_friction_budget_is_the_weight():
    no_vacuum = Simulator(triangle_scene(), SimParams(mu=MU, adhesion=False))
    expected = MU * MASS * gravity(no_vacuum)
    got = slow_ramp(no_vacuum, np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), expected)
    assert got == pytest.approx(expected, rel=0.10)


@pytest.mark.parametrize("suction, seal_loss", [("centre", True), ("adhesion", True), ("centre", False)])
def test_upward_pull_at_the_com_pulls_off_at_weight_plus_suction(suction, seal_loss):
    """(Without the seal watch the centre pull still ends when no ring sphere touches: the cup is off the part.)"""
    sim = Simulator(triangle_scene(), SimParams(mu=MU, suction=suction, seal_loss=seal_loss))
    expected = MASS * gravity(sim) + 3 * CUP.f_max_n
    got = slow_ramp(sim, COM_MM, np.array([0.0, 0.0, 1.0]), expected)
    assert got == pytest.approx(expected, rel=0.10)


@pytest.mark.parametrize("suction", ["centre", "adhesion"])
def test_contact_normal_force_is_spring_force_plus_suction(suction):
    """Where the friction budget mu (N + f_max) comes from: MuJoCo's contact normal force carries the vacuum."""
    sim = Simulator(triangle_scene(), SimParams(mu=MU, suction=suction))
    sim.settle()
    force = np.zeros(6)
    per_cup = np.zeros(3)
    for i in range(sim.data.ncon):
        mujoco.mj_contactForce(sim.model, sim.data, i, force)
        g = sim.data.contact.geom[i]
        per_cup[max(sim._ring_cup[g[0]], sim._ring_cup[g[1]])] += force[0]
    for j in range(3):
        jid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, f"cup{j + 1}_sn")
        spring_n = -sim.model.jnt_stiffness[jid] * sim.data.qpos[sim.model.jnt_qposadr[jid]]  # the balloon's push N_j
        assert spring_n == pytest.approx(MASS * gravity(sim) / 3, rel=0.02)
        assert per_cup[j] == pytest.approx(spring_n + CUP.f_max_n, rel=0.02)


def test_friction_below_the_limit_does_not_creep(sim):
    limit = MU * (MASS * gravity(sim) + 3 * CUP.f_max_n)
    ref = sim.settle()
    tr = sim.press(PressLoad(np.zeros(3), np.array([1.0, 0.0, 0.0])), [Segment(0.1, 0.95 * limit), Segment(1.0, 0.95 * limit)], ref)
    steps = int(round(0.2 / sim.params.timestep))
    creep_mm_s = (tr.displacement_mm[-1] - tr.displacement_mm[steps]) / (tr.time_s[-1] - tr.time_s[steps])
    assert abs(creep_mm_s) < 0.01  # 1 % of the tolerance per second


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def judge_first_peel(scene: Scene, g: float, screw_mm: np.ndarray, axis: np.ndarray) -> tuple[float, int]:
    """The press (N) at which a cup first peels, |M| > (r/2)(N + f_max), and which cup (vertical cups, 6-DOF springs)."""
    r = scene.radius
    d = np.diag([CUP.stiffness_tangential_n_mm * 1e3] * 2 + [CUP.stiffness_normal_n_mm * 1e3]
                + [CUP.stiffness_normal_n_mm * 1e3 * r**2 / 2] * 2 + [CUP.stiffness_tangential_n_mm * 1e3 * r**2])
    gs = []
    for p in scene.contacts:  # vertical cups: R_j = I
        gj = np.eye(6)
        gj[:3, 3:] = -skew(p - scene.com)
        gs.append(gj)
    k = sum(gj.T @ d @ gj for gj in gs)

    presses = np.linspace(0.0, 60.0, 12001)
    gravity_wrench = np.r_[0.0, 0.0, -scene.mass * g, 0.0, 0.0, 0.0]
    press_wrench = np.r_[axis, np.cross(screw_mm * MM - scene.com, axis)]  # per N of press
    x = np.linalg.solve(k, gravity_wrench)[None, :] + presses[:, None] * np.linalg.solve(k, press_wrench)[None, :]  # (P, 6)
    margins = []
    for gj in gs:
        w = -(x @ (d @ gj).T)  # (P, 6) what the cup exerts on the part, local frame
        margins.append(r / 2 * (w[:, 2] + scene.f_max) - np.hypot(w[:, 3], w[:, 4]))
    margin = np.stack(margins, axis=1)  # (P, n)
    first = int(np.flatnonzero(np.any(margin < 0, axis=1))[0])
    return float(presses[first]), int(np.argmin(margin[first]))


@pytest.mark.parametrize("suction", ["centre", "adhesion"])
@pytest.mark.parametrize("screw_mm, axis", [
    (np.array([-80.0, 0.0, 30.0]), np.array([0.0, 0.0, -1.0])),  # press far outside: the far cup peels, then the part tips
    (np.array([-20.0, 0.0, 15.0]), np.array([0.0, 0.0, 1.0])),  # off-centre pull
])
def test_first_ring_opens_at_the_judges_peel_limit(screw_mm, axis, suction):
    pts = np.array([[-40.0, -20, 0], [40, -20, 0], [0, 25, 0]])
    e = np.array([0.1, 0.06, 0.03])
    inertia = MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    scene = scene_from_contacts(MASS, COM_MM, inertia, pts, np.tile([0, 0, 1.0], (3, 1)), CUP)
    sim = Simulator(scene, SimParams(mu=MU, suction=suction))
    expected, cup = judge_first_peel(scene, gravity(sim), screw_mm, axis)
    ref = sim.settle()
    tr = sim.press(PressLoad(screw_mm, axis), [Segment(3.0, 60.0)], ref)
    lost = tr.seal_lost_s
    assert np.all(np.isfinite(lost))  # the cascade: every seal goes once one cup peels
    first = int(np.argmin(lost))
    at = float(np.interp(lost[first], tr.time_s, tr.press))
    assert at == pytest.approx(expected, rel=0.10)
    assert lost[cup] - lost[first] < 0.02  # the judge's cup is (among) the first to open
    # the part fails right after: MuJoCo's failure is the limit the judge names
    assert tr.first_exceed_press(TOL_MM, TOL_DEG) == pytest.approx(expected, rel=0.10)


def test_two_cup_tilt_threshold_is_the_linear_springs():
    """Two cups on the x axis, a press beside their line: only the bending springs k_n r^2/2 resist the rocking,
    slowly enough (about 100 rad/s) that the threshold needs the slow second ramp to be within 10 %."""
    pts = np.array([[-40.0, 0.0, 0.0], [40.0, 0.0, 0.0]])
    com = np.array([0.0, 0.0, 3.0])  # low COM: gravity's tipping moment is under 1 % of the bending stiffness
    e = np.array([0.1, 0.06, 0.03])
    inertia = MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    scene = scene_from_contacts(MASS, com, inertia, pts, np.tile([0, 0, 1.0], (2, 1)), CUP)
    sim = Simulator(scene, SimParams(mu=MU))
    screw, axis = np.array([0.0, 20.0, 3.0]), np.array([0.0, 0.0, -1.0])
    r, k_n, k_t = scene.radius, scene.k_normal, scene.k_tangential
    d = np.diag([k_t, k_t, k_n, k_n * r**2 / 2, k_n * r**2 / 2, k_t * r**2])
    k = np.zeros((6, 6))
    for p in scene.contacts:
        gj = np.eye(6)
        gj[:3, 3:] = -skew(p - scene.com)
        k += gj.T @ d @ gj
    per_newton = np.linalg.solve(k, np.r_[axis, np.cross(screw * MM - scene.com, axis)])
    expected = np.radians(TOL_DEG) / np.linalg.norm(per_newton[3:])  # the press that turns it by 1 degree
    assert np.linalg.norm(per_newton[:3]) * expected / MM < TOL_MM  # (it tilts before it moves)
    got = sim.threshold(screw, axis, 0.0)
    assert got == pytest.approx(expected, rel=0.10)


@pytest.mark.parametrize("k_n, stable", [(2.0, False), (30.0, True)])
def test_two_cups_hold_a_tall_part_only_if_bending_beats_its_weights_tipping_moment(k_n, stable):
    """Rocking about the line of two cups is held by their bending springs alone, 2 k_b = k_n r^2, against gravity's
    tipping moment m g h per radian (h: COM height above the cups): 1.2 kg at 30 mm gives 0.35 N·m/rad, more than
    0.15 at 2 N/mm (the part tips over under its own weight, which a model linear about the rest pose cannot see)
    and less than 2.3 at 30 N/mm."""
    cup = CupModel(name="soft", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=k_n, stiffness_tangential_n_mm=k_n / 2)
    e = np.array([0.12, 0.06, 0.06])
    mass = 1.2
    inertia = mass / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    scene = scene_from_contacts(mass, np.array([0.0, 1.0, 30.0]), inertia, np.array([[-40.0, 0, 0], [40.0, 0, 0]]),
                                np.tile([0, 0, 1.0], (2, 1)), cup)
    sim = Simulator(scene, SimParams(mu=MU))
    assert bool(mass * gravity(sim) * 0.030 < k_n * 1e3 * scene.radius**2) is stable
    ref = sim.settle()  # the COM is 1 mm off the cup line: the unstable part starts to tip
    assert sim.settled is stable
    tilt = np.degrees(np.arccos(np.clip(ref.rot[2, 2], -1, 1)))
    assert bool(tilt < 1.0) is stable


def test_a_tall_part_on_two_cups_leaves_tolerance_where_the_softened_judge_says() -> None:
    """Gravity's geometric stiffness is physics MuJoCo has too: a 0.6 kg part whose COM is 58 mm above the
    line of two cups turns 15 % more under a press than the springs alone give. The judge (softened by
    W h) and MuJoCo agree on the press that takes it out of tolerance; the unsoftened springs would not."""
    from vacfix.models.compliance import ComplianceParams, candidate_matrices, evaluate

    mass, com = 0.6, np.array([0.0, 4.0, 58.0])
    pts, nrm = np.array([[-26.0, 0.0, 0.0], [26.0, 0.0, 0.0]]), np.tile([0.0, 0.0, 1.0], (2, 1))
    e = np.array([0.12, 0.1, 0.15])
    inertia = mass / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    screw, axis = np.array([-20.0, 3.0, 120.0]), np.array([0.0, 0.0, -1.0])
    w0 = np.array([[0.0, 0.0, -mass * 9.81, 0.0, 0.0, 0.0]])
    w1 = np.array([[*axis, *np.cross(screw - com, axis)]])
    params = ComplianceParams(radius=CUP.radius_mm, f_max=CUP.f_max_n, mu=MU, k_normal=30.0, k_tangential=15.0, ell=1.0)
    judge = float(evaluate(pts, nrm, com, w0, w1, params).threshold[0])
    k, _ = candidate_matrices(pts, nrm, com, params)
    u1 = np.linalg.solve(k.sum(axis=0), w1[0])  # the springs alone
    springs = min(TOL_MM / np.linalg.norm(u1[:3]), np.radians(TOL_DEG) / np.linalg.norm(u1[3:]))
    sim = Simulator(scene_from_contacts(mass, com, inertia, pts, nrm, CUP), SimParams(mu=MU))
    ref = sim.settle()
    tr = sim.press(PressLoad(screw, axis), [Segment(0.5, 0.7 * judge), Segment(3.0, 1.3 * judge)], ref)
    mujoco_n = tr.first_exceed_press(TOL_MM, TOL_DEG)
    assert mujoco_n == pytest.approx(judge, rel=0.03)
    assert mujoco_n < 0.92 * springs
