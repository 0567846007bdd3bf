"""The plan end to end on the bundled casing and the shared meshes: the selection, plan.json's
round trip, reproducibility, the CLI's files and exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SHARED_MESHES, load_cases
from vacfix.cli.main import main
from vacfix.config import Config, G
from vacfix.examples import CASING_MASS_KG, CASING_SCREWS
from vacfix.io.plan_file import read_plan, write_plan_files
from vacfix.pipeline import plan
from vacfix.search.key import holds

CASES = load_cases()
BUDGET = ["--time-limit", "0", "--search-budget", "20000"]
"""A work budget instead of a time limit: the same plan on any machine, in about a second."""


@pytest.fixture(scope="module")
def demo_plan(casing_part):
    return plan(casing_part, CASING_SCREWS, config=Config(time_limit_s=0, search_budget=20_000))


def test_point_model_rows_balance_weight_plus_press_where_in_equilibrium(demo_plan):
    # forces(f) = alpha + f beta; where the least squares is an equilibrium, the normal components
    # of the contact forces carry the weight and the press (normals within 25 deg of vertical).
    c = demo_plan.by_n[3]
    f = demo_plan.config.press_n
    w = CASING_MASS_KG * G
    for k, v in enumerate(c.verdicts):
        forces = c.point_alpha[k] + f * c.point_beta[k]
        np.testing.assert_allclose(forces, v.point_forces, atol=1e-6)
        if v.in_equilibrium:
            vertical = float(np.sum(forces * c.normals[:, 2]))
            press_z = -f * float(v.screw.axis[2])
            assert vertical == pytest.approx(w + press_z, rel=0.01)


def test_plan_prefers_the_fewest_modules_the_judge_holds(demo_plan):
    holding = [n for n, c in demo_plan.by_n.items() if c is not None and c.holds_all]
    assert holding, "the casing holds with 3 modules"
    assert demo_plan.chosen_n == min(holding)
    chosen = demo_plan.chosen
    assert all(holds(v.threshold, demo_plan.config.press_n) for v in chosen.verdicts)
    # Reach is a constraint: every module within the stroke, the lowest not below zero.
    ext = np.array([m.extension_mm for m in chosen.modules])
    assert np.all(ext >= -1e-9) and np.all(ext <= demo_plan.cup.stroke_mm + 1e-9)
    # The search said how sure it is: a bound at least the incumbent's.
    for s in demo_plan.searches.values():
        assert s.bound >= s.worst - 1e-9 and (s.proven or s.counts["expanded"] >= 20_000)


def test_plan_json_round_trips_through_the_typed_reader(demo_plan, tmp_path):
    write_plan_files(tmp_path, demo_plan)
    pf = read_plan(tmp_path / "plan.json")
    assert pf.chosen_n == demo_plan.chosen_n and pf.judge == demo_plan.judge
    for n, c in demo_plan.by_n.items():
        got = pf.configurations[n]
        assert got is not None and c is not None
        np.testing.assert_array_equal(got.record_index, c.record_index)
        np.testing.assert_allclose(got.points, c.points, atol=1e-3)  # stored to the micrometre
        for a, b in zip(got.verdicts, c.verdicts):
            assert a.screw.id == b.screw.id and a.holds == b.holds
            assert a.threshold == pytest.approx(b.threshold, abs=1e-4)  # stored to 0.1 mN
        # The figures can be redrawn from plan.json: alpha + f beta reproduces the cup forces.
        f = demo_plan.config.press_n
        np.testing.assert_allclose(got.cup_alpha + f * got.cup_beta, c.cup_alpha + f * c.cup_beta, atol=1e-4)
    record, _ = pf.load_record()
    assert record.counts() == demo_plan.record.counts()


def test_demo_cli_writes_plan_and_table1(tmp_path, capsys):
    out = tmp_path / "demo"
    code = main(["demo", "--out", str(out), "--quiet", "--no-report", *BUDGET])
    text = capsys.readouterr().out
    assert code == 0
    assert "PLAN (default profile)" in text and "first limit N" in text
    for name in ("plan.json", "stages.npz", "table1.csv", "table1.md", "table1.tex", "stages.ply"):
        assert (out / name).stat().st_size > 100
    tex = (out / "table1.tex").read_text()
    assert "\\toprule" in tex and "\\bottomrule" in tex and "Balloon~3" in tex
    rows = (out / "table1.csv").read_text().splitlines()
    assert rows[0].startswith("screw,2P_balloon1_N,2P_balloon2_N,3P_balloon1_N")
    assert len(rows) == 10  # header + 9 screws


def _stable(data):
    """plan.json without what a clock writes (its creation time, the stage and search times)."""
    if isinstance(data, dict):
        return {k: _stable(v) for k, v in data.items() if k not in ("created_utc", "time_s", "timings_s")}
    if isinstance(data, list):
        return [_stable(v) for v in data]
    return data


def test_same_input_same_plan_under_a_search_budget(tmp_path):
    texts = []
    for k in range(2):
        out = tmp_path / f"o{k}"
        assert main(["demo", "--out", str(out), "--quiet", "--no-report", *BUDGET]) == 0
        texts.append(json.dumps(_stable(json.loads((out / "plan.json").read_text()))))
        texts.append((out / "table1.tex").read_text())
        texts.append((out / "stages.npz").read_bytes())
    assert texts[0] == texts[3] and texts[1] == texts[4] and texts[2] == texts[5]


def test_exit_code_1_when_a_screw_fails(tmp_path, capsys):
    # Demanding 400 N of press: nothing holds; the best plan is reported with the failing screws.
    code = main(["demo", "--out", str(tmp_path / "o"), "--quiet", "--no-report", "--press", "400", *BUDGET])
    cap = capsys.readouterr()
    assert code == 1
    assert "FAILS" in cap.out or "fails" in cap.out
    assert "fails screw(s)" in cap.err


def test_python_api_one_call(casing_part):
    result = plan(casing_part, CASING_SCREWS, config=Config(n_max=2, time_limit_s=0, search_budget=5_000))
    assert set(result.by_n) == {2}
    assert result.chosen is not None and len(result.chosen.modules) == 2


@pytest.mark.skipif(not CASES, reason="../shared/meshes is not beside the repository")
@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_plan_on_shared_meshes(case, tmp_path, capsys):
    out = tmp_path / "out"
    args = [str(SHARED_MESHES / case["file"]), "--units", case["units"], "--up", case["up"], "--mass", str(case["mass_kg"]),
            "--screws", str(SHARED_MESHES / case["screws"])]
    code = main(["plan", *args, "--out", str(out), "--quiet", "--no-report", *BUDGET])
    text = capsys.readouterr().out
    assert code in (0, 1)
    pf = read_plan(out)
    assert pf.chosen_n in (2, 3)
    chosen = pf.chosen
    assert chosen is not None and (code == 0) == chosen.holds_all
    assert "PLAN (default profile)" in text
