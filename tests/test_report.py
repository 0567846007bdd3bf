"""Figures, cell sheet and report.html: drawn from the typed plan reader, checked as data and in a real browser."""

from __future__ import annotations

import dataclasses
import math
import os
import re

import matplotlib.pyplot as plt
import numpy as np
import pytest
import trimesh
from PIL import Image

import vacfix
from browser import find_chromium, open_offline
from vacfix.errors import PlanFileError
from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.io.plan_file import read_plan, write_plan_files
from vacfix.pipeline import plan
from vacfix.report import load_plan_mesh, part_footprint, write_report_files
from vacfix.report.cellsheet import FIELDS, fig_cell_sheet
from vacfix.report.data import PlanView, footprint_from_mesh, table1_data
from vacfix.report.figures import VECTOR, fig_ft
from vacfix.report.html import MAX_DISPLAY_FACES, decimate, headline, headline_class, read_scene, write_report
from vacfix.report.tables import table1_csv
from vacfix.results import ModelVerdict

CUP = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30, stiffness_tangential_n_mm=15)
EXPECTED = ["fig_step1-4", "fig_step2_problem", "fig_convexhull", "fig_ft", "fig_table1", "cell_sheet"]
MAX_HTML_BYTES = 3 * 2**20


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    """The bundled example planned (default profile), its plan files and a report drawn from them."""
    folder = tmp_path_factory.mktemp("report")
    p = plan(CASING_MESH, CASING_SCREWS, mass_kg=CASING_MASS_KG, cup=CUP, config=vacfix.Config(time_limit_s=1))
    write_plan_files(folder, p)
    pf = read_plan(folder)
    vertices, faces = load_plan_mesh(pf)
    out = folder / "out"
    out.mkdir()
    paths = write_report_files(pf, out, vertices, faces)
    return pf, out, paths, (vertices, faces)


def _html_table(page: str, tid: str) -> str:
    """The inside of report.html's table with that id."""
    m = re.search(rf'<table id="{tid}">(.*?)</table>', page, re.S)
    assert m is not None, f"no table {tid!r} in report.html"
    return m.group(1)


# --- files -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("stem", EXPECTED)
def test_pngs_exist_at_print_size_with_content(example, stem):
    _, out, _, _ = example
    img = plt.imread(out / f"{stem}.png")
    h, w = img.shape[:2]
    assert w >= 1000 and h >= 300  # at least a column's width at print resolution
    with Image.open(out / f"{stem}.png") as png:
        assert png.info["dpi"] == pytest.approx((300, 300), abs=0.01)
    rgb = img[..., :3].reshape(-1, 3)
    assert rgb.std(axis=0).max() > 0.05  # not a single colour
    assert len(np.unique((rgb[::7] * 255).astype(np.uint8), axis=0)) > 20
    vector = stem == "cell_sheet" or stem.removeprefix("fig_") in VECTOR
    assert (out / f"{stem}.pdf").exists() == vector
    if vector:
        assert (out / f"{stem}.pdf").read_bytes()[:4] == b"%PDF"


def test_write_report_files_lists_what_it_wrote(example):
    _, out, paths, _ = example
    assert paths[-1].name == "report.html"
    assert sorted(p.name for p in paths) == sorted(p.name for p in out.iterdir())


def test_twice_on_the_same_plan_gives_the_same_bytes(example, tmp_path):
    pf, out, paths, (vertices, faces) = example
    again = write_report_files(pf, tmp_path, vertices, faces)
    assert [p.name for p in again] == [p.name for p in paths]
    for p in paths:
        assert (tmp_path / p.name).read_bytes() == p.read_bytes(), p.name


def test_figures_drawn_on_a_forked_child_are_the_bytes_drawn_in_one_process(example, tmp_path, monkeypatch, fork_deliveries):
    import vacfix._forked

    pf, out, paths, (vertices, faces) = example
    for name in ("split", "alone"):
        (tmp_path / name).mkdir()
    split = write_report_files(pf, tmp_path / "split", vertices, faces)
    monkeypatch.setattr(vacfix._forked, "fork_allowed", lambda: False)
    alone = write_report_files(pf, tmp_path / "alone", vertices, faces)
    assert fork_deliveries == [True, False]  # the child drew its share (not the parent again after a failure), then no child
    assert [p.name for p in split] == [p.name for p in alone] == [p.name for p in paths]
    for a, b in zip(split, alone):
        assert a.read_bytes() == b.read_bytes(), a.name


# --- the force-evolution figure and Table I ------------------------------------------------------------


@pytest.mark.parametrize("judge", ["compliance", "point"])
def test_ft_figure_plots_the_plans_forces(example, judge):
    pf, _, _, _ = example
    pf = pf if judge == "compliance" else _as_paper(pf)
    view = _view(pf)
    fig = fig_ft(view)
    lines = {ln.get_gid(): ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid()}
    press = pf.sweep
    checked = 0
    for n, c in view.configs.items():
        for k, s in enumerate(pf.screws):
            v = c.verdicts[k]
            for j in range(n):
                point = lines[f"ft:{n}P:screw{s.id}:point:B{j + 1}"]
                np.testing.assert_allclose(point.get_xdata(), press)
                np.testing.assert_allclose(point.get_ydata(), c.point_alpha[k, j] + press * c.point_beta[k, j])
                # At the required press the paper's curve ends on the plan's point-model force.
                assert point.get_ydata()[-1] == pytest.approx(v.point_forces[j], abs=2e-3)
                cup = lines[f"ft:{n}P:screw{s.id}:cup:B{j + 1}"]
                x = np.asarray(cup.get_xdata())
                # The compliance curve stops at the cup model's first limit (balloons do not follow it beyond).
                assert x.max(initial=0.0) <= v.compliance.threshold + 1e-9
                np.testing.assert_allclose(cup.get_ydata(), c.cup_alpha[k, j] + x * c.cup_beta[k, j])
                if v.compliance.threshold >= press[-1]:
                    assert cup.get_ydata()[-1] == pytest.approx(v.cup_forces[j], abs=2e-3)
                checked += 1
    assert checked == len(pf.screws) * sum(view.configs)
    # The judge's first-limit press is marked wherever it falls inside the sweep.
    marks = sorted({round(float(ln.get_xdata()[0]), 6) for ax in fig.axes for ln in ax.get_lines()
                    if ln.get_linestyle() == ":" and len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]})
    want = sorted({round(v.threshold, 6) for c in view.configs.values() for v in c.verdicts if v.threshold <= press[-1]})
    assert marks == want


def test_table1_is_the_point_models_forces(example):
    pf, _, _, _ = example
    ids, rows, blocks = table1_data(pf)
    assert ids == [s.id for s in pf.screws]
    assert blocks == [n for n in (2, 3) if pf.configurations.get(n) is not None]
    for k, row in enumerate(rows):
        expect = np.concatenate([pf.configurations[n].verdicts[k].point_forces for n in blocks])
        np.testing.assert_allclose(row, expect)
    assert table1_csv(ids, rows, blocks).splitlines()[0].startswith("screw,")


# --- cell sheet ---------------------------------------------------------------------------------------------


def test_cell_sheet_csv_matches_plan(example):
    pf, out, _, _ = example
    rows = (out / "cell_sheet.csv").read_text().splitlines()
    assert rows[0] == ",".join(FIELDS)
    ref = pf.mesh.bounds[0, :2]
    modules = pf.chosen.modules
    assert len(rows) == 1 + len(modules)
    for line, m in zip(rows[1:], modules):
        fields = dict(zip(FIELDS, line.split(",")))
        assert float(fields["X_mm"]) == pytest.approx(m.x - ref[0], abs=0.06)
        assert float(fields["Y_mm"]) == pytest.approx(m.y - ref[1], abs=0.06)
        assert float(fields["extension_mm"]) == pytest.approx(m.extension_mm, abs=0.06)
        assert 0.0 <= float(fields["extension_mm"]) <= pf.cup.stroke_mm


def _l_part() -> trimesh.Trimesh:
    """An L-shaped slab: 180 x 180 mm overall, arms 60 mm wide, 20 mm thick; its notch is the square [60, 180]^2."""
    a = trimesh.creation.box(extents=(180, 60, 20), transform=trimesh.transformations.translation_matrix((90, 30, 10)))
    b = trimesh.creation.box(extents=(60, 180, 20), transform=trimesh.transformations.translation_matrix((30, 90, 10)))
    return trimesh.util.concatenate([a, b])  # overlapping boxes: the projection is the union either way


def test_footprint_of_an_l_shape_is_the_l():
    fp = footprint_from_mesh(*(np.asarray(x) for x in (_l_part().vertices, _l_part().faces)))
    assert fp.area == pytest.approx(180 * 60 + 60 * 120, rel=0.01)  # not the 32,400 mm^2 of its bounding box
    inside = fp.contains(np.array([[30.0, 30.0], [170.0, 30.0], [30.0, 170.0], [120.0, 120.0], [70.0, 70.0], [175.0, 175.0]]))
    assert inside.tolist() == [True, True, True, False, False, False]
    assert len(fp.outer) == 1 and len(fp.outer[0]) <= 12  # simplified: the six corners, not every pixel


def test_footprint_keeps_a_through_hole():
    plate = trimesh.creation.box(extents=(100, 100, 10))
    hole = trimesh.creation.cylinder(radius=15, height=30, sections=48)
    ring = trimesh.boolean.difference([plate, hole], engine="manifold")
    fp = footprint_from_mesh(np.asarray(ring.vertices), np.asarray(ring.faces))
    assert sorted(fp.is_hole) == [False, True]
    assert fp.area == pytest.approx(100 * 100 - math.pi * 15**2, rel=0.01)
    assert not fp.contains(np.array([[0.0, 0.0]]))[0] and fp.contains(np.array([[40.0, 40.0]]))[0]


def test_cell_sheet_of_an_l_shaped_part_draws_the_l_not_its_bounding_box(tmp_path):
    part = _l_part()
    down = np.array([0.0, 0.0, -1.0])
    screws = [Screw(id="a", position=np.array([30.0, 30.0, 20.0]), axis=down), Screw(id="b", position=np.array([150.0, 30.0, 20.0]), axis=down),
              Screw(id="c", position=np.array([30.0, 150.0, 20.0]), axis=down)]
    p = plan(part, screws, mass_kg=0.6, cup=CUP, config=vacfix.Config(time_limit_s=0.3))
    write_plan_files(tmp_path, p)
    pf = read_plan(tmp_path)
    view = PlanView.from_plan(pf)
    fp = part_footprint(view, np.asarray(part.vertices), np.asarray(part.faces))
    fig = fig_cell_sheet(view, fp)
    ax = fig.axes[0]
    (patch,) = [q for q in ax.patches if str(q.get_label()).startswith("part footprint")]
    # The patch is drawn in coordinates from R = (0, 0): the notch's centre must be outside it, the arms inside.
    path = patch.get_path().transformed(patch.get_transform() - ax.transData)
    assert not path.contains_point((120.0, 120.0))
    assert path.contains_point((30.0, 150.0)) and path.contains_point((150.0, 30.0))
    paths = write_report_files(pf, tmp_path, np.asarray(part.vertices), np.asarray(part.faces))
    assert (tmp_path / "cell_sheet.png") in paths


# --- report.html ------------------------------------------------------------------------------------------


def test_report_is_small_self_contained_and_has_its_sections(example):
    _, out, _, _ = example
    page = (out / "report.html").read_text()
    assert (out / "report.html").stat().st_size < MAX_HTML_BYTES
    assert not re.search(r"<script[^>]*\ssrc=", page)  # plotly.js and the data are inline
    assert not re.search(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//""", page)
    for anchor in ("headline", "models", "verdicts", "placement", "search", "warnings", "view3d"):
        assert f"id='{anchor}'" in page or f'id="{anchor}"' in page, anchor


def test_report_scene_holds_the_record_and_a_decimated_mesh(example):
    pf, out, _, _ = example
    spec, arrays = read_scene((out / "report.html").read_text())
    record, _ = pf.load_record()
    traces = spec["data"]
    mesh = traces[0]
    assert mesh["type"] == "mesh3d" and len(arrays[mesh["i"]["$a"]]) <= MAX_DISPLAY_FACES
    points = [t for t in traces if t["type"] == "scatter3d" and "$a" in str(t.get("x"))]
    assert sum(len(arrays[t["x"]["$a"]]) for t in points) == record.n_points  # nothing thinned on the example
    kept = [t for t in points if t["name"].startswith("P4 candidates")][0]
    xyz = np.column_stack([arrays[kept[a]["$a"]] for a in "xyz"])
    np.testing.assert_allclose(xyz, record.points[record.candidate_index], atol=1e-4)


def test_display_mesh_keeps_the_silhouette(example):
    _, _, _, (vertices, faces) = example
    v, f, cell = decimate(vertices, faces)
    assert len(f) <= MAX_DISPLAY_FACES < len(faces) and cell > 0
    a, b = footprint_from_mesh(vertices, faces), footprint_from_mesh(v, f)
    assert b.area == pytest.approx(a.area, rel=0.01)
    np.testing.assert_allclose(v.min(axis=0), vertices.min(axis=0), atol=cell)
    np.testing.assert_allclose(v.max(axis=0), vertices.max(axis=0), atol=cell)
    # Every display vertex lies within its cluster's cell of the part's surface.
    _, dist, _ = trimesh.proximity.closest_point(trimesh.Trimesh(vertices, faces, process=False), v[:: max(1, len(v) // 400)])
    assert dist.max() <= math.sqrt(3.0) * cell


def _with_verdict(pf, n, k, **models):
    """pf with screw k of the n-module configuration given other model verdicts (and the plan's holds_all re-derived)."""
    c = pf.configurations[n]
    verdicts = list(c.verdicts)
    verdicts[k] = dataclasses.replace(verdicts[k], **models)
    c2 = dataclasses.replace(c, verdicts=tuple(verdicts))
    configs = dict(pf.configurations)
    configs[n] = c2
    return dataclasses.replace(pf, configurations=configs, chosen_n=n, holds_all=c2.holds_all)


def _as_paper(pf):
    """pf as the paper profile would judge it: the point model is the verdict (same forces and placements)."""
    configs = {n: None if c is None else dataclasses.replace(c, verdicts=tuple(dataclasses.replace(v, judge="point") for v in c.verdicts))
               for n, c in pf.configurations.items()}
    chosen = configs[pf.chosen_n]
    return dataclasses.replace(pf, judge="point", config=pf.config.replace(profile="paper"), configurations=configs,
                               holds_all=chosen.holds_all)


def _view(pf):
    record, seats = pf.load_record()
    return PlanView.from_plan(pf, record, seats)


def test_headline_says_does_not_hold_when_the_judge_fails_even_if_the_point_model_holds(example, tmp_path):
    pf, _, _, _ = example
    n = pf.chosen_n
    failing = _with_verdict(pf, n, 0, compliance=ModelVerdict(False, 12.5, "peel at cup 1"), point=ModelVerdict(True, math.inf, ""),
                            lp=ModelVerdict(True, 40.0, ""))
    view = _view(failing)
    text, holds = headline(view)
    assert not holds and "does NOT hold every screw" in text and "holds every screw" not in text.replace("does NOT hold every screw", "")
    assert f"screw {pf.screws[0].id}: peel at cup 1 at 12.50 N" in text
    assert headline_class(view) == "fails"
    # The same when the file's own holds_all still (wrongly) says true: the verdicts decide, never a 'holds' over a failing judge.
    text, holds = headline(_view(dataclasses.replace(failing, holds_all=True)))
    assert not holds and "does NOT hold" in text
    page = write_report(view, tmp_path, {}, None, None).read_text()
    assert "does NOT hold every screw" in re.search(r"<p id='headline'[^>]*>(.*?)</p>", page).group(1)


def test_headline_holds_names_the_models_that_disagree(example):
    pf, _, _, _ = example
    n = pf.chosen_n
    base = pf.configurations[n]
    held = {m: ModelVerdict(True, 99.0, "") for m in ("compliance", "lp", "point")}
    ok = pf
    for k in range(len(base.verdicts)):
        ok = _with_verdict(ok, n, k, **held)
    text, holds = headline(_view(ok))
    assert holds and "holds every screw at 18 N" in text and "not hold" not in text
    assert headline_class(_view(ok)) == "ok"
    mixed = _with_verdict(ok, n, 1, point=ModelVerdict(False, 3.0, "overload at contact 2"))
    text, holds = headline(_view(mixed))
    assert holds and "holds every screw at 18 N" in text and "The point model does not hold every screw" in text
    assert headline_class(_view(mixed)) == "mixed"


def test_paper_profile_report_judges_by_the_point_model(example, tmp_path):
    pf, _, _, _ = example
    paper = _as_paper(pf)
    c = paper.chosen
    text, holds = headline(_view(paper))
    assert holds == c.holds_all_by("point") and "by the point model (the judge of the paper profile)" in text
    page = write_report(_view(paper), tmp_path, {}, None, None).read_text()
    head = re.findall(r"<th>(.*?)</th>", _html_table(page, f"verdicts-{c.n}"))
    assert head[1:4] == ["point model — the judge", "LP bound", "compliance model"]


def test_verdict_table_sets_the_three_models_side_by_side(example):
    pf, out, _, _ = example
    page = (out / "report.html").read_text()
    table = _html_table(page, f"verdicts-{pf.chosen_n}")
    head = re.findall(r"<th>(.*?)</th>", table)
    assert head[:4] == ["screw", "compliance model — the judge", "LP bound", "point model"]
    rows = re.findall(r"<tr>(.*?)</tr>", table.split("</thead>")[1])
    assert len(rows) == len(pf.screws)
    for row, v in zip(rows, pf.chosen.verdicts):
        cells = re.findall(r"<td[^>]*>(.*?)</td>", row)
        assert cells[0] == v.screw.id
        assert cells[1].startswith("holds" if v.compliance.holds else "FAILS")
        assert cells[2].startswith("holds" if v.lp.holds else "FAILS")
        assert "with any distribution" in cells[2] or "at any press" in cells[2]
        assert cells[3].startswith("holds" if v.point.holds else "FAILS")
        assert ("not an equilibrium" in cells[3]) == (not v.in_equilibrium)


def test_search_and_placement_sections_say_what_the_plan_says(example):
    pf, out, _, _ = example
    page = (out / "report.html").read_text()
    search = _html_table(page, "search")
    for c in pf.configurations.values():
        if c is not None:
            assert ("proven optimum" if c.search.proven else "stopped at the time limit") in search
    placement = _html_table(page, f"placement-{pf.chosen_n}")
    assert "tilt" in placement and "seat flatness" in placement and "outside the stroke" not in placement
    assert f"Table plane at z = {pf.chosen.table_z_mm:.1f} mm" in page


def test_mujoco_section_lists_every_row_where_a_model_holds_and_mujoco_fails(example, tmp_path):
    pf, _, _, _ = example
    ids = [s.id for s in pf.screws]
    rows = [{"id": sid, "mujoco_holds": k % 2 == 0, "mujoco_threshold_n": None if k % 2 == 0 else 7.5, "max_displacement_mm": 0.1 * k,
             "max_tilt_deg": 0.05 * k, "compliance_holds": True, "point_holds": k % 3 != 0, "area_holds": True} for k, sid in enumerate(ids)]
    false = [{"n": 3, "id": r["id"], "model": m, "model_threshold_n": 20.0, "mujoco_threshold_n": r["mujoco_threshold_n"],
              "max_displacement_mm": r["max_displacement_mm"], "max_tilt_deg": r["max_tilt_deg"], "seal_lost": False}
             for r in rows if not r["mujoco_holds"] for m, key in (("compliance", "compliance_holds"), ("lp", "area_holds"), ("point", "point_holds"))
             if r[key]]
    sim = {"simulation": {"configurations": {"3": rows}, "model_holds_mujoco_fails": false,
                          "agreement": {"pairs": len(rows), "models": {m: {"pairs": len(rows), "agree": 4, "percent": 44.4}
                                                                       for m in ("compliance", "lp", "point")}}}}
    page = write_report(_view(pf), tmp_path, {}, None, None, sim).read_text()
    table = _html_table(page, "mujoco-false-holds")
    assert len(re.findall(r"<tr>", table.split("</thead>")[1])) == len(false) > 0
    head = re.findall(r"<th>(.*?)</th>", _html_table(page, "mujoco-rows"))
    assert {"MuJoCo", "compliance", "LP bound", "point"} <= set(head)
    assert "compliance model 4/9 (44.4%)" in page


# --- reading what the report needs -------------------------------------------------------------------------


def test_figures_and_report_without_the_mesh(example, tmp_path):
    pf, _, _, _ = example
    paths = write_report_files(pf, tmp_path, None, None)
    assert {p.name for p in paths} >= {f"{s}.png" for s in EXPECTED} | {"report.html"}
    spec, _ = read_scene((tmp_path / "report.html").read_text())
    assert all(t["type"] != "mesh3d" or "cups" in t["name"] for t in spec["data"])
    fp = part_footprint(_view(pf), None, None)
    assert fp.source == "rays" and fp.area == pytest.approx(float(np.prod(np.ptp(pf.mesh.bounds[:, :2], axis=0))), rel=0.05)


def test_a_plan_without_any_configuration_still_gets_its_report(example, tmp_path):
    pf, _, _, _ = example
    none = dataclasses.replace(pf, configurations=dict.fromkeys(pf.configurations), chosen_n=None, holds_all=False)
    paths = write_report_files(none, tmp_path, None, None)
    assert {f"{s}.png" for s in EXPECTED} <= {p.name for p in paths}
    assert (tmp_path / "cell_sheet.csv").read_text().splitlines() == [",".join(FIELDS)]
    text, holds = headline(_view(none))
    assert not holds and text.startswith("No plan: no admissible configuration")
    assert "no admissible configuration (see the warnings)" in _html_table((tmp_path / "report.html").read_text(), "search")


def test_load_plan_mesh_names_a_missing_or_different_mesh(example, tmp_path):
    pf, _, _, (vertices, _) = example
    gone = dataclasses.replace(pf, mesh=dataclasses.replace(pf.mesh, source=str(tmp_path / "gone.stl")))
    with pytest.raises(PlanFileError, match=r"gone\.stl.*--mesh"):
        load_plan_mesh(gone)
    other = tmp_path / "other.stl"
    trimesh.creation.box(extents=(10, 10, 10)).export(other)
    with pytest.raises(PlanFileError, match=r"not the one the plan was made from.*--mesh"):
        load_plan_mesh(pf, other)
    v, _ = load_plan_mesh(pf, CASING_MESH)
    np.testing.assert_array_equal(v, vertices)


def test_report_in_headless_chromium_offline(example, tmp_path):
    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have chromium and chromedriver: .ci/run installs them")
        pytest.skip("chromium and chromedriver are not installed (apt-get install chromium chromium-driver)")
    pytest.importorskip("selenium")
    _, out, _, _ = example
    shot = tmp_path / "shot.png"
    logs, canvases, webgl, requests = open_offline((out / "report.html").as_uri(), shot)
    severe = [entry for entry in logs if entry["level"] == "SEVERE"]
    assert not severe, severe
    assert canvases >= 1 and webgl
    assert all(r.startswith(("file:", "data:", "blob:")) for r in requests), requests
    img = plt.imread(shot)[..., :3]
    assert img.reshape(-1, 3).var(axis=0).max() > 0.01
