"""The plan end to end: Table I pattern, plan.json, determinism, CLI, real meshes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SHARED_MESHES, load_cases
from vacfix.cli.main import main
from vacfix.config import Config, G
from vacfix.errors import PlanFileError
from vacfix.examples import CASING_MASS_KG, CASING_SCREWS
from vacfix.inputs.screws import load_screws
from vacfix.io.plan_file import SCHEMA_FILE, load_plan, plan_dict
from vacfix.plan import evaluate_configuration, plan

CASES = load_cases()
BUDGET = ["--search-budget", "400000"]


@pytest.fixture(scope="module")
def demo_plan(casing_part):
    return plan(casing_part, CASING_SCREWS, search_budget=400_000)


def test_three_point_rows_sum_to_weight_plus_press_with_vertical_normals(demo_plan, casing_part):
    c = demo_plan.by_n[3]
    screws = load_screws(CASING_SCREWS).screws
    up = np.tile([0.0, 0.0, 1.0], (3, 1))
    _, verdicts = evaluate_configuration(c.points, up, casing_part, screws, demo_plan.cup, demo_plan.config)
    w = CASING_MASS_KG * G + 18.0
    for v in verdicts:
        assert v.forces.sum() == pytest.approx(w, rel=1e-6)
        assert v.in_equilibrium


def test_two_point_rows_show_the_least_squares_compromise(demo_plan, casing_part):
    c = demo_plan.by_n[2]
    screws = load_screws(CASING_SCREWS).screws
    w = CASING_MASS_KG * G + 18.0
    sums_mm = np.array([v.forces.sum() for v in c.verdicts])
    moments = np.array([v.residual_moment for v in c.verdicts])
    # Two contacts cannot balance the moment about their line: least squares in mm keeps
    # the moment residual small relative to its size and lets the force sum drift.
    assert np.max(np.abs(sums_mm - w)) > 1.0
    assert np.all(moments > 1.0)
    # The same system in metres weights the force rows instead: sums go to the load.
    from vacfix.inputs.mesh import PosedMesh
    from vacfix.inputs.screws import Screw

    part_m = PosedMesh(mesh=casing_part.mesh, source="m", sha256="", mass_kg=casing_part.mass_kg, com=casing_part.com / 1000,
                       mass_source="given", com_source="given", watertight=True)
    screws_m = [Screw(id=s.id, position=s.position / 1000, axis=s.axis) for s in screws]
    _, verdicts_m = evaluate_configuration(c.points / 1000, c.normals, part_m, screws_m, demo_plan.cup, demo_plan.config)
    sums_m = np.array([v.forces.sum() for v in verdicts_m])
    assert np.max(np.abs(sums_m - w)) < 0.5 * np.max(np.abs(sums_mm - w))
    assert not np.allclose(sums_m, sums_mm, atol=0.5)


def test_plan_prefers_fewest_modules_that_hold(demo_plan):
    holding = [n for n, c in demo_plan.by_n.items() if c is not None and c.holds_all]
    assert demo_plan.chosen_n == min(holding)
    chosen = demo_plan.chosen
    for v in chosen.verdicts:
        assert v.worst_force >= -demo_plan.cup.f_max_n - 1e-9
    # Placement: the lowest contact at mid-stroke by default.
    ext = [m.extension_mm for m in chosen.modules]
    assert min(ext) == pytest.approx(demo_plan.cup.stroke_mm / 2)
    assert all(m.in_stroke for m in chosen.modules)


def test_plan_json_validates_and_round_trips(demo_plan, tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    data = json.loads(json.dumps(plan_dict(demo_plan)))
    jsonschema.validate(data, json.loads(SCHEMA_FILE.read_text()))
    c = demo_plan.by_n[3]
    stored = data["configurations"]["3"]
    # The figures can be redrawn from plan.json: alpha + f·beta reproduces the forces.
    f = np.array(stored["alpha"]) + 18.0 * np.array(stored["beta"])
    np.testing.assert_allclose(f, c.forces(18.0), atol=1e-4)
    assert len(data["record"]["x"]) == data["stages"]["counts"]["P0"]


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d.update(schema_version=0), "schema version 0"),
        (lambda d: d.update(schema="something.else"), "not a vacfix plan"),
        (lambda d: d.pop("record"), "missing the 'record'"),
    ],
)
def test_load_plan_rejects_other_versions(demo_plan, tmp_path, mutate, match):
    data = plan_dict(demo_plan)
    mutate(data)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    with pytest.raises(PlanFileError, match=match):
        load_plan(path)
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(PlanFileError, match="not a readable JSON"):
        load_plan(tmp_path / "bad.json")


def test_demo_cli_writes_plan_and_table1(tmp_path, capsys):
    out = tmp_path / "demo"
    code = main(["demo", "--out", str(out), "--quiet", *BUDGET])
    text = capsys.readouterr().out
    assert code == 0
    assert "PLAN:" in text and "threshold N" in text
    for name in ("plan.json", "table1.csv", "table1.md", "table1.tex"):
        assert (out / name).stat().st_size > 100
    tex = (out / "table1.tex").read_text()
    assert "\\toprule" in tex and "\\bottomrule" in tex and "Balloon~3" in tex
    rows = (out / "table1.csv").read_text().splitlines()
    assert rows[0].startswith("screw,2P_balloon1_N,2P_balloon2_N,3P_balloon1_N")
    assert len(rows) == 10  # header + 9 screws


def test_same_input_same_bytes(tmp_path):
    texts = []
    for k in range(2):
        out = tmp_path / f"o{k}"
        assert main(["demo", "--out", str(out), "--quiet", *BUDGET]) == 0
        data = json.loads((out / "plan.json").read_text())
        data["created_utc"] = "X"
        texts.append(json.dumps(data))
        texts.append((out / "table1.tex").read_text())
    assert texts[0] == texts[2] and texts[1] == texts[3]


def test_exit_code_1_when_a_screw_fails(tmp_path, capsys):
    # Demanding 400 N of press: nothing holds; the best plan is reported with the failing screws.
    code = main(["demo", "--out", str(tmp_path / "o"), "--quiet", "--press", "400", *BUDGET])
    cap = capsys.readouterr()
    assert code == 1
    assert "FAILS" in cap.out and "fails screw(s)" in cap.err


def test_python_api_one_call(casing_part):
    result = plan(casing_part, CASING_SCREWS, config=Config(n_max=2), search_budget=100_000)
    assert set(result.by_n) == {2}
    assert result.chosen is not None and len(result.chosen.modules) == 2


@pytest.mark.skipif(not CASES, reason="../shared/meshes is not beside the repository")
@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_plan_on_shared_meshes(case, tmp_path, capsys):
    out = tmp_path / "out"
    args = [str(SHARED_MESHES / case["file"]), "--units", case["units"], "--up", case["up"], "--mass", str(case["mass_kg"]),
            "--screws", str(SHARED_MESHES / case["screws"])]
    code = main(["plan", *args, "--out", str(out), "--quiet", "--no-report", "--model", "point", *BUDGET])
    assert code in (0, 1)
    data = load_plan(out)
    assert data["plan"]["n"] in (2, 3)
    assert "PLAN:" in capsys.readouterr().out
