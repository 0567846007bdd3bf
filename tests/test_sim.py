"""The MuJoCo check: scenes with known answers, export, and the CLI."""

from __future__ import annotations

import builtins
import json

import numpy as np
import pytest

from vacfix.cli.main import main
from vacfix.errors import ConfigError

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")

from vacfix.inputs.cups import CupModel  # noqa: E402
from vacfix.sim import Scene, SimParams, Simulator, scene_from_contacts, scene_from_plan, scene_xml  # noqa: E402
from vacfix.sim.scene import MM  # noqa: E402

PTS_MM = np.array([[-40.0, -20, 0], [40, -20, 0], [0, 25, 0]])
COM_MM = np.array([0.0, 0.0, 15.0])
MASS = 0.5
CUP = CupModel(name="t", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)


def box_scene() -> Scene:
    e = np.array([0.1, 0.06, 0.03])
    inertia = MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    return scene_from_contacts(MASS, COM_MM, inertia, PTS_MM, np.tile([0, 0, 1.0], (3, 1)), CUP)


def test_box_on_three_cups_press_above_com_holds():
    v = Simulator(box_scene()).verdict(np.array([0.0, 0.0, 30.0]), np.array([0, 0, -1.0]), 0.0, 18.0)
    assert v["holds"] and v["threshold_n"] == float("inf") and v["seal_lost"] == []
    assert v["max_displacement_mm"] == pytest.approx(18.0 / (3 * CUP.stiffness_normal_n_mm), rel=0.15)  # the balloons give
    assert v["max_tilt_deg"] < 0.2


def test_press_far_outside_tips_without_adhesion():
    v = Simulator(box_scene(), SimParams(adhesion=False)).verdict(np.array([-80.0, 0, 30]), np.array([0, 0, -1.0]), 0.0, 18.0)
    assert not v["holds"] and v["max_tilt_deg"] > 10


def test_the_old_names_still_import_from_scene():
    """The CLI imports these from vacfix.sim.scene until it moves to vacfix.sim."""
    import vacfix.sim as sim
    from vacfix.sim import scene

    for name in ("Simulator", "simulate_plan", "experiments", "render_frames", "SimParams", "scene_from_plan", "scene_xml", "require_mujoco"):
        assert getattr(scene, name) is getattr(sim, name)
    with pytest.raises(AttributeError):
        scene.no_such_name  # noqa: B018


@pytest.fixture(scope="module")
def demo_plan_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "demo"
    assert main(["demo", "--out", str(out), "--quiet", "--no-report", "--time-limit", "0", "--search-budget", "20000"]) == 0
    return out


def test_export_mjcf_loads_in_mujoco(demo_plan_dir, tmp_path):
    out = tmp_path / "scene.xml"
    assert main(["export-mjcf", str(demo_plan_dir), "--out", str(out), "--quiet"]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    data = json.loads((demo_plan_dir / "plan.json").read_text())
    n = data["plan"]["n"]
    assert model.nu == n  # one adhesion actuator per balloon
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "part")
    assert model.body_mass[body] == pytest.approx(data["inputs"]["part"]["mass_kg"])
    np.testing.assert_allclose(model.body_ipos[body], np.array(data["inputs"]["part"]["com_mm"]) * MM, atol=1e-9)
    assert all(model.actuator_gainprm[k, 0] == pytest.approx(data["inputs"]["cup"]["f_max_n"]) for k in range(n))
    # the cup file's stiffness reaches the scene's balloon springs
    cup = data["inputs"]["cup"]
    sn = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "cup1_sn")
    st = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "cup1_st1")
    assert model.jnt_stiffness[sn] == pytest.approx(cup["stiffness_normal_n_mm"] * 1e3)
    assert model.jnt_stiffness[st] == pytest.approx(cup["stiffness_tangential_n_mm"] * 1e3)


def test_simulate_cli_writes_verdicts(demo_plan_dir, tmp_path, capsys):
    out = tmp_path / "simout"
    assert main(["simulate", str(demo_plan_dir), "--screw", "5", "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "sim.json").read_text())
    rows = data["simulation"]["configurations"]
    assert all(len(r) == 1 and r[0]["id"] == "5" for r in rows.values())
    assert "not hardware" in data["simulation"]["note"]
    row = next(iter(rows.values()))[0]
    assert set(row["models"]) == {"compliance", "lp", "point"}
    assert set(data["simulation"]["agreement"]["models"]) == {"compliance", "lp", "point"}
    assert isinstance(data["simulation"]["model_holds_mujoco_fails"], list)
    assert (out / "plan.json").exists() and "MuJoCo" in (out / "sim.md").read_text()


def test_without_mujoco_the_command_says_how_to_get_it(demo_plan_dir, monkeypatch, capsys, tmp_path):
    real_import = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "mujoco":
            raise ImportError("no mujoco")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    from vacfix.sim.scene import require_mujoco

    with pytest.raises(ConfigError, match=r"vacfix\[sim\]"):
        require_mujoco()
    assert main(["simulate", str(demo_plan_dir), "--out", str(tmp_path / "o")]) == 2
    assert "vacfix[sim]" in capsys.readouterr().err


def test_scene_xml_from_plan_is_valid(demo_plan_dir):
    from vacfix.io.plan_file import read_plan

    pf = read_plan(demo_plan_dir)
    xml = scene_xml(scene_from_plan(pf), SimParams())
    model = mujoco.MjModel.from_xml_string(xml)
    assert pf.chosen_n is not None
    n = pf.chosen_n
    assert model.ngeom >= (SimParams().ring_spheres + 1) * n
    assert model.npair == SimParams().ring_spheres * n  # only the rings touch the part
    assert model.nbody == 2 + n  # world, part, one sprung pad per cup


def test_render_frames_follow_the_verdicts_press(tmp_path):
    from vacfix.sim import render_frames

    sim = Simulator(box_scene(), SimParams(ramp_s=0.1, hold_s=0.05))
    try:
        frames = render_frames(sim, np.array([0.0, 0.0, 30.0]), np.array([0, 0, -1.0]), 18.0, tmp_path / "f", n_frames=3, size=(64, 48))
    except ConfigError as exc:
        pytest.skip(f"no OpenGL here: {exc}")
    assert len(frames) >= 3 and all(f.exists() for f in frames)
