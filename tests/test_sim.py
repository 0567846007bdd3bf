"""The MuJoCo check: scenes with known answers, export, and the CLI."""

from __future__ import annotations

import builtins
import json

import numpy as np
import pytest

from vacfix.cli.main import main
from vacfix.errors import ConfigError

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")

from vacfix.inputs.screws import Screw  # noqa: E402
from vacfix.models.point import build_equilibrium, build_loads, solve_point_statics  # noqa: E402
from vacfix.sim.scene import MM, Scene, SimParams, Simulator, scene_from_plan, scene_xml  # noqa: E402

PTS_MM = np.array([[-40.0, -20, 0], [40, -20, 0], [0, 25, 0]])
COM_MM = np.array([0.0, 0.0, 15.0])
MASS = 0.5


def box_scene() -> Scene:
    e = np.array([0.1, 0.06, 0.03])
    inertia = MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    return Scene(mass=MASS, com=COM_MM * MM, inertia=inertia, contacts=PTS_MM * MM, normals=np.tile([0, 0, 1.0], (3, 1)),
                 radius=8.7 * MM, f_max=5.7)


def test_box_on_three_cups_press_above_com_holds():
    v = Simulator(box_scene()).verdict(np.array([0.0, 0.0, 30.0]), np.array([0, 0, -1.0]), 0.0, 18.0)
    assert v["holds"] and v["max_displacement_mm"] < 0.1 and v["max_tilt_deg"] < 0.1


def test_press_far_outside_tips_without_adhesion():
    v = Simulator(box_scene(), SimParams(adhesion=False)).verdict(np.array([-80.0, 0, 30]), np.array([0, 0, -1.0]), 0.0, 18.0)
    assert not v["holds"] and v["max_tilt_deg"] > 10


def test_tipping_press_with_adhesion_near_point_model_threshold():
    screw = Screw(id="s", position=np.array([-80.0, 0, 30]), axis=np.array([0, 0, -1.0]))
    a = build_equilibrium(PTS_MM[None], np.tile([0, 0, 1.0], (1, 3, 1)), COM_MM)
    quasi = solve_point_statics(a, build_loads(MASS, COM_MM, [screw]), 5.7, 18.0).threshold[0, 0]
    dyn = Simulator(box_scene()).verdict(screw.position, screw.axis, 0.0, 18.0)["threshold_n"]
    assert abs(dyn - quasi) / quasi < 0.10, (dyn, quasi)


@pytest.fixture(scope="module")
def demo_plan_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "demo"
    assert main(["demo", "--out", str(out), "--quiet", "--no-report", "--search-budget", "200000"]) == 0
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


def test_simulate_cli_writes_verdicts(demo_plan_dir, tmp_path, capsys):
    out = tmp_path / "simout"
    assert main(["simulate", str(demo_plan_dir), "--screw", "5", "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "sim.json").read_text())
    rows = data["simulation"]["configurations"]
    assert all(len(r) == 1 and r[0]["id"] == "5" for r in rows.values())
    assert "not hardware" in data["simulation"]["note"]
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
    data = json.loads((demo_plan_dir / "plan.json").read_text())
    xml = scene_xml(scene_from_plan(data), SimParams())
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.ngeom >= 9 * data["plan"]["n"]
