"""Checking a plan.json in MuJoCo: the models' verdicts, agreement, and the rows where a model wrongly holds."""

from __future__ import annotations

import copy

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")

from vacfix.errors import ConfigError  # noqa: E402
from vacfix.sim import SimParams, default_params, experiments, model_verdicts, scene_from_plan, simulate_plan  # noqa: E402
from vacfix.sim.scene import MM  # noqa: E402


def box_plan() -> dict:
    """A plan.json-shaped dict: a 180 x 60 x 30 mm box, 0.5 kg, on three vertical cups; screw a above the COM
    (holds), screw b far out on the long side (the part tips at about 8 N)."""
    return {
        "inputs": {
            "part": {"mass_kg": 0.5, "com_mm": [0.0, 0.0, 15.0]},
            "cup": {"name": "t", "radius_mm": 8.7, "f_max_n": 5.7, "stiffness_normal_n_mm": 30.0, "stiffness_tangential_n_mm": 15.0},
            "config": {"press_n": 18.0, "mu": 0.5, "move_tol_mm": 1.0, "tilt_tol_deg": 1.0},
            "mesh": {"bounds_mm": [[-90.0, -30.0, 0.0], [90.0, 30.0, 30.0]]},
            "screws": [
                {"id": "a", "position": [0.0, 0.0, 30.0], "axis": [0.0, 0.0, -1.0], "torque": 0.0},
                {"id": "b", "position": [-80.0, 0.0, 30.0], "axis": [0.0, 0.0, -1.0], "torque": 0.0},
            ],
        },
        "plan": {"n": 3},
        "configurations": {
            "2": None,
            "3": {
                "points": [[-40.0, -20.0, 0.0], [40.0, -20.0, 0.0], [0.0, 25.0, 0.0]],
                "normals": [[0.0, 0.0, 1.0]] * 3,
                "screws": [{"id": "a", "holds": True, "threshold_n": None}, {"id": "b", "holds": False, "threshold_n": 10.4}],
                "area": [
                    {"id": "a", "lp_holds": True, "lp_capacity_n": None, "compliance_holds": True, "compliance_threshold_n": None},
                    {"id": "b", "lp_holds": True, "lp_capacity_n": 30.0, "compliance_holds": False, "compliance_threshold_n": 7.9},
                ],
            },
        },
    }


def test_model_verdicts_reads_todays_keys():
    v = model_verdicts(box_plan()["configurations"]["3"])
    assert v == {
        "a": {"point": (True, None), "lp": (True, None), "compliance": (True, None)},
        "b": {"point": (False, 10.4), "lp": (True, 30.0), "compliance": (False, 7.9)},
    }


def test_model_verdicts_leaves_out_what_the_file_lacks():
    cfg = box_plan()["configurations"]["3"]
    del cfg["area"]
    assert model_verdicts(cfg) == {"a": {"point": (True, None)}, "b": {"point": (False, 10.4)}}


def test_simulate_plan_agreement_and_false_holds():
    res = simulate_plan(box_plan())
    rows = res["configurations"]["3"]
    assert set(res["configurations"]) == {"3"}
    a, b = rows
    assert a["id"] == "a" and a["mujoco_holds"] and a["max_displacement_mm"] < 0.5 and a["settled"] and not a["blew_up"]
    assert b["id"] == "b" and not b["mujoco_holds"]
    assert 7.0 < b["mujoco_threshold_n"] < 9.0  # the judge's first limit (peel) is at 7.9 N
    assert b["seal_lost"]  # its rings opened
    assert b["models"]["lp"] == {"holds": True, "threshold_n": 30.0, "agrees": False}
    assert b["compliance_holds"] is False and b["area_holds"] is True and b["point_holds"] is False  # flat keys
    agreement = res["agreement"]
    assert agreement["pairs"] == 2
    assert agreement["models"]["compliance"] == {"pairs": 2, "agree": 2, "percent": 100.0}
    assert agreement["models"]["lp"] == {"pairs": 2, "agree": 1, "percent": 50.0}
    assert agreement["models"]["point"] == {"pairs": 2, "agree": 2, "percent": 100.0}
    assert (agreement["point"], agreement["area"], agreement["compliance"]) == (2, 1, 2)
    false_holds = res["model_holds_mujoco_fails"]
    assert [(f["n"], f["id"], f["model"]) for f in false_holds] == [(3, "b", "lp")]
    assert false_holds[0]["model_threshold_n"] == 30.0


def test_simulate_plan_only_the_screws_asked():
    res = simulate_plan(box_plan(), screw_ids=["a"])
    assert [r["id"] for r in res["configurations"]["3"]] == ["a"]
    assert res["model_holds_mujoco_fails"] == []


def test_params_come_from_the_plan():
    data = box_plan()
    data["inputs"]["config"].update(mu=0.3, move_tol_mm=0.5, tilt_tol_deg=2.0)
    p = default_params(data)
    assert (p.mu, p.tol_mm, p.tol_deg) == (0.3, 0.5, 2.0)


def test_scene_reads_the_cup_file():
    data = box_plan()
    data["inputs"]["cup"].update(stiffness_normal_n_mm=12.0, stiffness_tangential_n_mm=4.0, radius_mm=10.0, f_max_n=3.0)
    scene = scene_from_plan(data)
    assert (scene.k_normal, scene.k_tangential, scene.radius, scene.f_max) == (12_000.0, 4_000.0, 10.0 * MM, 3.0)
    np.testing.assert_allclose(scene.cup_stiffness(), [4e3, 4e3, 12e3, 12e3 * 0.01**2 / 2, 12e3 * 0.01**2 / 2, 4e3 * 0.01**2])


def test_scene_of_a_missing_configuration_is_a_clear_error():
    with pytest.raises(ConfigError, match="no 2-module configuration"):
        scene_from_plan(box_plan(), 2)


def test_params_reject_nonsense():
    with pytest.raises(ConfigError, match="timestep"):
        SimParams(timestep=0.0)


def test_experiments_on_the_plan():
    data = box_plan()
    data["inputs"]["screws"] = data["inputs"]["screws"][:1]
    exp = experiments(data, cycles=2, presses=(18.0,), torque_nmm=100.0)
    assert exp["rows"] == [{"id": "a", "balloons_18N": 1.0, "clamp_18N": exp["rows"][0]["clamp_18N"]}]
    assert 0.0 <= exp["rows"][0]["clamp_18N"] <= 1.0
    assert "not the paper's hardware" in exp["note"]


def test_simulate_plan_does_not_change_the_plan():
    data = box_plan()
    before = copy.deepcopy(data)
    simulate_plan(data, screw_ids=["a"])
    assert data == before
