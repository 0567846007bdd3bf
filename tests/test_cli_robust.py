"""``vacfix plan --robust``, the robustness every plan reports, plan.json's robustness section, ``simulate --samples``.

One small part throughout: a 180 x 60 x 30 mm box of 0.5 kg, a screw above the
COM and one 40 mm off it, and a narrow uncertainty set. At the nominal point two
modules hold both screws, but two cups are a hinge: a press direction 2 deg off
the axis tilts the part at about 10 N, so over the set only three modules hold.
"""

from __future__ import annotations

import json
import math
from unittest import mock

import numpy as np
import pytest
import trimesh

from vacfix.cli.main import main
from vacfix.config import Config
from vacfix.errors import PlanFileError
from vacfix.io.plan_file import read_plan

UNCERTAINTY = """uncertainty:
  com_mm: [3, 3, 1]
  mass_rel: 0.1
  press_point_mm: 0.5
  press_cone_deg: 2
  placement_samples: 4
  ratio_samples: 2
"""
SEARCH = ["--time-limit", "0", "--search-budget", "3000", "--grid", "5"]


@pytest.fixture(scope="module")
def part(tmp_path_factory):
    folder = tmp_path_factory.mktemp("box")
    box = trimesh.creation.box((180, 60, 30))
    box.apply_translation((0, 0, 15))
    box.export(folder / "box.stl")
    (folder / "screws.yaml").write_text("screws:\n  - {id: a, position: [0, 0, 30], axis: [0, 0, -1]}\n"
                                        "  - {id: b, position: [-40, 10, 30], axis: [0, 0, -1]}\n")
    (folder / "u.yaml").write_text(UNCERTAINTY)
    return folder


def plan_args(part, out, *extra):
    return ["plan", str(part / "box.stl"), "--screws", str(part / "screws.yaml"), "--mass", "0.5", "--out", str(out), "--quiet",
            *SEARCH, "--uncertainty", str(part / "u.yaml"), *extra]


@pytest.fixture(scope="module")
def robust_plan(part, tmp_path_factory):
    out = tmp_path_factory.mktemp("robust") / "plan"
    code = main(plan_args(part, out, "--robust", "--no-report"))
    return out, code


def test_robust_chooses_by_the_worst_case_and_says_fewer_modules_are_not_worth_it(robust_plan, part, tmp_path, capsys):
    out, code = robust_plan
    assert code == 0  # the robust plan holds every screw over the whole set
    pf = read_plan(out)
    rob = pf.robustness
    assert rob is not None and rob.mode == "robust"
    assert rob.nominal_n == 2 and rob.nominal is not None and rob.nominal.holds_nominal and not rob.nominal.holds_worst
    assert pf.chosen_n == rob.chosen_n == rob.robust_n == 3 and rob.is_robust
    assert any("fewer modules are not worth a plan that fails within the tolerances" in m for m in rob.messages)
    assert set(rob.searches) == {2, 3} and all("cases_total" in s for s in rob.searches.values())
    assert pf.timings["robust"] > 0  # the robust cost, beside the nominal stages
    # The same part without --robust: the nominal plan (2 modules) and its report that it is not robust.
    code = main(plan_args(part, tmp_path / "nominal", "--no-report"))
    text = capsys.readouterr()
    assert code == 0  # the nominal plan holds at the nominal point: the robustness is a report
    nominal = read_plan(tmp_path / "nominal")
    assert nominal.chosen_n == 2 and nominal.robustness is not None and nominal.robustness.mode == "report"
    assert not nominal.robustness.is_robust and nominal.robustness.robust_n == 3
    assert "ROBUSTNESS over the uncertainty set" in text.out and "holds only at the nominal point" in text.out
    assert "use 3 modules" in text.err  # the warning: fewer modules hold only at the nominal point
    assert "robust" in nominal.timings


def test_the_summary_lists_nominal_against_worst_case_per_screw(part, tmp_path, capsys):
    assert main(plan_args(part, tmp_path / "o", "--robust", "--no-report")) == 0
    out = capsys.readouterr().out
    assert "ROBUST PLAN (--robust: chosen by its worst case)" in out
    for word in ("nominal N", "worst case N", "driver", "COM margin", "robust cost"):
        assert word in out


def _without_times(x):
    if isinstance(x, dict):
        return {k: _without_times(v) for k, v in x.items() if not (k.endswith("time_s") or k in ("timings_s", "created_utc"))}
    return [_without_times(v) for v in x] if isinstance(x, list) else x


def test_the_assessment_shared_with_a_forked_child_is_the_one_made_in_one_process(part, tmp_path, monkeypatch, fork_deliveries):
    import vacfix._forked

    assert main(plan_args(part, tmp_path / "split", "--no-report")) in (0, 1)
    assert fork_deliveries == [True]  # the other configuration and the chosen one's COM polygons came from a child
    monkeypatch.setattr(vacfix._forked, "fork_allowed", lambda: False)
    assert main(plan_args(part, tmp_path / "alone", "--no-report")) in (0, 1)
    assert fork_deliveries == [True, False]
    split, alone = (json.loads((tmp_path / name / "plan.json").read_text()) for name in ("split", "alone"))
    assert split["robustness"]["configurations"].keys() == {"2", "3"}
    chosen = split["robustness"]["configurations"][str(split["robustness"]["chosen_n"])]
    assert chosen["polygon"] is not None
    assert _without_times(split) == _without_times(alone)


def test_plan_json_robustness_round_trips_through_read_plan(robust_plan, tmp_path):
    out, _ = robust_plan
    data = json.loads((out / "plan.json").read_text())
    pf = read_plan(out)
    assert pf.robustness.to_dict() == data["robustness"]
    a = pf.robustness.chosen
    assert a is not None and a.polygon is not None and a.polygon.holds_at_nominal and a.polygon.com_scale >= 1
    for s, row in zip(a.screws, data["robustness"]["configurations"]["3"]["screws"]):
        assert s.worst_n == pytest.approx(row["worst_threshold_n"]) and s.worst_n <= s.nominal_n
        assert s.holds_worst == row["worst_holds"]


def test_an_older_plan_json_without_the_section_still_reads_and_a_damaged_one_names_the_field(robust_plan, tmp_path):
    out, _ = robust_plan
    data = json.loads((out / "plan.json").read_text())
    (tmp_path / "stages.npz").write_bytes((out / "stages.npz").read_bytes())
    del data["robustness"]
    (tmp_path / "plan.json").write_text(json.dumps(data))
    assert read_plan(tmp_path).robustness is None
    data = json.loads((out / "plan.json").read_text())
    data["robustness"]["configurations"]["3"]["screws"][0]["worst_threshold_n"] = "lots"
    (tmp_path / "plan.json").write_text(json.dumps(data))
    with pytest.raises(PlanFileError, match=r"robustness\.configurations\.3\.screws\[0\]\.worst_threshold_n"):
        read_plan(tmp_path)


@pytest.mark.parametrize(("text", "match"), [
    ("com_tol: [3, 3, 1]\n", r"unknown key 'com_tol'.*com_mm"),
    ("mass_rel: 2\n", r"mass_rel must be .*e\.g\. mass_rel: 0\.2"),
    ("mu_range: [0.6, 0.7]\n", r"mu 0\.5 lies outside .*--mu-range"),
])
def test_a_bad_uncertainty_file_is_exit_2_naming_the_file_and_the_fix_with_nothing_written(part, tmp_path, capsys, text, match):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    args = plan_args(part, tmp_path / "o", "--robust")
    args[args.index("--uncertainty") + 1] = str(bad)
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("vacfix: error") == 1 and "Traceback" not in err
    assert "bad.yaml" in err
    import re

    assert re.search(match, " ".join(err.split())), err
    assert not (tmp_path / "o").exists()


def test_a_missing_uncertainty_file_and_a_bad_flag_are_exit_2(part, tmp_path, capsys):
    args = plan_args(part, tmp_path / "o", "--robust")
    args[args.index("--uncertainty") + 1] = str(tmp_path / "nowhere.yaml")
    assert main(args) == 2
    assert "nowhere.yaml" in capsys.readouterr().err
    assert main(plan_args(part, tmp_path / "o", "--robust", "--com-tol", "1,2")) == 2
    assert "--com-tol" in capsys.readouterr().err
    assert main(plan_args(part, tmp_path / "o", "--press-cone", "45")) == 2
    assert "--press-cone" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_search_space_is_the_pipelines(part):
    """plan_robust rebuilds the nominal search's space from the plan: the two must stay the same."""
    import vacfix.pipeline as pipeline
    from vacfix.robust.plan import search_space

    seen = []
    real = pipeline.search

    def spy(space, judge, n, *args, **kwargs):
        seen.append(space)
        return real(space, judge, n, *args, **kwargs)

    with mock.patch.object(pipeline, "search", spy):
        p = pipeline.plan(part / "box.stl", part / "screws.yaml", mass_kg=0.5,
                          config=Config(grid_mm=5, time_limit_s=0, search_budget=500, n_max=2, table_z_mm=-105.0))
    space, sub, _ = search_space(p)
    want = seen[0]
    assert sub.size == p.searched
    for name in ("points", "normals", "cells", "com"):
        np.testing.assert_array_equal(getattr(space, name), getattr(want, name), err_msg=name)
    for name in ("radius", "hull_rule", "spacing", "footprint", "stroke", "base_side"):
        assert getattr(space, name) == getattr(want, name), name


def test_the_report_draws_the_robustness_section_and_figure(robust_plan, tmp_path):
    out, _ = robust_plan
    assert main(["report", str(out), "--out", str(tmp_path / "r"), "--quiet"]) == 0
    page = (tmp_path / "r" / "report.html").read_text()
    for anchor in ("robustness", "robust-verdict", "robust-screws", "robust-search"):
        assert f"id='{anchor}'" in page or f'id="{anchor}"' in page, anchor
    assert "fig_robust" in page and (tmp_path / "r" / "fig_robust.png").stat().st_size > 10_000
    assert "fewer modules are not worth" in page


def test_simulate_samples_writes_hold_fractions_beside_the_worst_case(robust_plan, tmp_path, capsys):
    pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")
    out, _ = robust_plan
    assert main(["simulate", str(out), "--out", str(tmp_path / "s"), "--samples", "2", "--quiet"]) == 0
    mc = json.loads((tmp_path / "s" / "sim.json").read_text())["monte_carlo"]
    assert mc["draws"] == 2 and mc["n"] == 3 and mc["worst_case_from"] == "plan.json"
    for row in mc["screws"]:
        assert 0 <= row["lower_95"] <= row["fraction"] <= 1 and row["holds"] <= 2
        assert row["worst_holds"] is True and math.isfinite(row["worst_threshold_n"])
    md = (tmp_path / "s" / "sim.md").read_text()
    assert "Monte-Carlo check" in md and "95% lower bound (Wilson)" in md
    capsys.readouterr()
    assert main(["simulate", str(out), "--out", str(tmp_path / "t"), "--mass-tol", "0.1", "--quiet"]) == 2
    assert "--samples" in capsys.readouterr().err and not (tmp_path / "t").exists()
