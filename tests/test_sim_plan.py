"""Checking a plan.json in MuJoCo: the models' verdicts, agreement, and the rows where a model wrongly holds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")

from vacfix.assess import assess  # noqa: E402
from vacfix.candidates.raycast import GridSpec  # noqa: E402
from vacfix.config import Config  # noqa: E402
from vacfix.errors import ConfigError  # noqa: E402
from vacfix.inputs.cups import CupModel  # noqa: E402
from vacfix.inputs.screws import Screw  # noqa: E402
from vacfix.io.plan_file import MeshInfo, PlanFile  # noqa: E402
from vacfix.models.loads import screw_loads  # noqa: E402
from vacfix.results import Configuration, Module  # noqa: E402
from vacfix.search.exact import SearchOutcome  # noqa: E402
from vacfix.sim import SimParams, default_params, experiments, model_verdicts, scene_from_plan, simulate_plan  # noqa: E402
from vacfix.sim.scene import MM  # noqa: E402


def box_plan(config: Config | None = None, cup: CupModel | None = None, screws: int = 2) -> PlanFile:
    """A plan of a 180 x 60 x 30 mm box, 0.5 kg, on three vertical cups, with the judge's real verdicts:
    screw a above the COM (holds), screw b far out on the long side (the part lifts off a cup at a few N)."""
    cfg = config or Config(press_n=18.0)
    cup = cup or CupModel(name="t", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
    com = np.array([0.0, 0.0, 15.0])
    both = (Screw("a", np.array([0.0, 0.0, 30.0]), np.array([0.0, 0.0, -1.0])), Screw("b", np.array([-80.0, 0.0, 30.0]), np.array([0.0, 0.0, -1.0])))
    sc = both[:screws]
    pts = np.array([[-40.0, -20.0, 0.0], [40.0, -20.0, 0.0], [0.0, 25.0, 0.0]])
    nrm = np.tile([0.0, 0.0, 1.0], (3, 1))
    loads = screw_loads(0.5, com, sc)
    verdicts, curves = assess(pts, nrm, com, sc, loads, cup, cfg)
    worst = min(v.threshold for v in verdicts)
    outcome = SearchOutcome(3, np.arange(3), worst, 20.0, worst, True, 0.0, {})
    modules = tuple(Module(k + 1, float(p[0]), float(p[1]), 0.0, (0.0, 0.0, 1.0), 0.0, 0.0, 20.0, k) for k, p in enumerate(pts))
    conf = Configuration(3, np.arange(3), pts, nrm, 20.0, -105.0, modules, verdicts, curves["point_alpha"], curves["point_beta"],
                         curves["cup_alpha"], curves["cup_beta"], outcome)
    bounds = np.array([[-90.0, -30.0, 0.0], [90.0, 30.0, 30.0]])
    return PlanFile(
        path=Path("box/plan.json"), created_utc="", software={}, mesh=MeshInfo("box.stl", "", "mm", "+Z", np.eye(4), 12, True, bounds),
        mass_kg=0.5, mass_source="given", com=com, com_source="given", screws=sc, cup=cup, config=cfg, counts={"P0": 3}, count_table=[],
        grid=GridSpec(0.0, 0.0, 2.0, 1, 1), record_file="stages.npz", record_sha256="", n_points=3, judge="compliance",
        configurations={2: None, 3: conf}, sweep=np.array([0.0, 18.0]), chosen_n=3, holds_all=conf.holds_all, proven=True, warnings=(),
    )


def test_model_verdicts_read_the_three_models():
    plan = box_plan()
    v = model_verdicts(plan.configurations[3])
    assert set(v) == {"a", "b"}
    for sv in plan.configurations[3].verdicts:
        for name in ("compliance", "lp", "point"):
            holds, thr = v[sv.screw.id][name]
            m = getattr(sv, name)
            assert holds == m.holds and (thr is None) == (not np.isfinite(m.threshold))
    assert v["a"]["compliance"][0] and not v["b"]["compliance"][0]


def test_simulate_plan_agreement_and_false_holds():
    plan = box_plan()
    res = simulate_plan(plan)
    rows = res["configurations"]["3"]
    assert set(res["configurations"]) == {"3"}
    a, b = rows
    judge_b = plan.configurations[3].verdicts[1].compliance
    assert a["id"] == "a" and a["mujoco_holds"] and a["max_displacement_mm"] < 0.5 and a["settled"] and not a["blew_up"]
    assert b["id"] == "b" and not b["mujoco_holds"]
    assert abs(b["mujoco_threshold_n"] - judge_b.threshold) < 0.1 * judge_b.threshold  # MuJoCo fails where the judge says
    assert b["compliance_holds"] is False
    assert b["area_capacity_n"] >= judge_b.threshold  # the LP is an upper bound on what the balloons give
    agreement = res["agreement"]
    assert agreement["pairs"] == 2
    assert agreement["models"]["compliance"] == {"pairs": 2, "agree": 2, "percent": 100.0}
    lp_agree = sum(int(r["area_holds"] == r["mujoco_holds"]) for r in rows)
    assert agreement["models"]["lp"]["agree"] == lp_agree
    false_holds = res["model_holds_mujoco_fails"]
    expected = [(r["id"], m) for r in rows for m, key in (("lp", "area_holds"), ("point", "point_holds"), ("compliance", "compliance_holds"))
                if r[key] and not r["mujoco_holds"]]
    assert sorted((f["id"], f["model"]) for f in false_holds) == sorted(expected)
    assert all(f["model"] != "compliance" for f in false_holds)

def test_simulate_plan_only_the_screws_asked():
    res = simulate_plan(box_plan(), screw_ids=["a"])
    assert [r["id"] for r in res["configurations"]["3"]] == ["a"]
    assert res["model_holds_mujoco_fails"] == []


def test_params_come_from_the_plan():
    p = default_params(box_plan(Config(mu=0.3, move_tol_mm=0.5, tilt_tol_deg=2.0)))
    assert (p.mu, p.tol_mm, p.tol_deg) == (0.3, 0.5, 2.0)


def test_scene_reads_the_cup_file():
    scene = scene_from_plan(box_plan(cup=CupModel(name="u", radius_mm=10.0, f_max_n=3.0, stiffness_normal_n_mm=12.0,
                                                  stiffness_tangential_n_mm=4.0)))
    assert (scene.k_normal, scene.k_tangential, scene.radius, scene.f_max) == (12_000.0, 4_000.0, 10.0 * MM, 3.0)
    np.testing.assert_allclose(scene.cup_stiffness(), [4e3, 4e3, 12e3, 12e3 * 0.01**2 / 2, 12e3 * 0.01**2 / 2, 4e3 * 0.01**2])


def test_scene_of_a_missing_configuration_is_a_clear_error():
    with pytest.raises(ConfigError, match="no 2-module configuration"):
        scene_from_plan(box_plan(), 2)


def test_params_reject_nonsense():
    with pytest.raises(ConfigError, match="timestep"):
        SimParams(timestep=0.0)


def test_experiments_on_the_plan():
    exp = experiments(box_plan(screws=1), cycles=2, presses=(18.0,), torque_nmm=100.0)
    assert exp["rows"] == [{"id": "a", "balloons_18N": 1.0, "clamp_18N": exp["rows"][0]["clamp_18N"]}]
    assert 0.0 <= exp["rows"][0]["clamp_18N"] <= 1.0
    assert "not the paper's hardware" in exp["note"]


def test_simulate_plan_does_not_change_the_plan():
    plan = box_plan()
    before = [(v.screw.id, v.compliance, v.lp, v.point) for v in plan.configurations[3].verdicts]
    simulate_plan(plan, screw_ids=["a"])
    assert [(v.screw.id, v.compliance, v.lp, v.point) for v in plan.configurations[3].verdicts] == before
