"""Figures, cell sheet and report.html: redrawn from plan.json, checked as data and in a real browser."""

from __future__ import annotations

import json
import os

import matplotlib.pyplot as plt
import numpy as np
import pytest

from browser import find_chromium, open_offline
from vacfix.cli.main import main
from vacfix.io.plan_file import load_plan
from vacfix.report.data import PlanView
from vacfix.report.figures import fig_ft, write_figures

BUDGET = ["--search-budget", "300000"]


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "demo"
    assert main(["demo", "--out", str(out), "--quiet", *BUDGET]) == 0
    return out


EXPECTED = ["fig_step1-4", "fig_step2_problem", "fig_convexhull", "fig_ft", "fig_table1", "cell_sheet"]


@pytest.mark.parametrize("stem", EXPECTED)
def test_pngs_exist_have_size_and_content(demo_dir, stem):
    img = plt.imread(demo_dir / f"{stem}.png")
    h, w = img.shape[:2]
    assert w >= 1000 and h >= 300  # 300 dpi at a column or page width
    rgb = img[..., :3].reshape(-1, 3)
    assert rgb.std(axis=0).max() > 0.05  # not a single colour
    assert len(np.unique((rgb[::7] * 255).astype(np.uint8), axis=0)) > 20
    assert (demo_dir / f"{stem}.pdf").read_bytes()[:4] == b"%PDF"


def test_ft_figure_plots_plan_json_forces(demo_dir):
    data = load_plan(demo_dir)
    view = PlanView.from_dict(data)
    fig = fig_ft(view)
    lines = {ln.get_gid(): ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid()}
    press = np.array(data["sweep_press_n"])
    checked = 0
    for key, c in data["configurations"].items():
        alpha, beta = np.array(c["alpha"]), np.array(c["beta"])
        for k, s in enumerate(data["inputs"]["screws"]):
            for j in range(int(key)):
                line = lines[f"ft:{key}P:screw{s['id']}:B{j + 1}"]
                np.testing.assert_allclose(line.get_xdata(), press)
                np.testing.assert_allclose(line.get_ydata(), alpha[k, j] + press * beta[k, j])
                # And at the required press, the line ends on the stored verdict's force.
                assert line.get_ydata()[-1] == pytest.approx(c["screws"][k]["forces_n"][j], abs=1e-3)
                checked += 1
    assert checked == 9 * (2 + 3)
    plt.close(fig)


def test_cell_sheet_csv_matches_plan(demo_dir):
    data = load_plan(demo_dir)
    rows = (demo_dir / "cell_sheet.csv").read_text().splitlines()
    assert rows[0] == "module,X_mm,Y_mm,extension_mm,contact_z_mm,in_stroke"
    ref = np.array(data["inputs"]["mesh"]["bounds_mm"][0][:2])
    for line, m in zip(rows[1:], data["plan"]["modules"]):
        fields = line.split(",")
        assert float(fields[1]) == pytest.approx(m["x_mm"] - ref[0], abs=0.06)
        assert float(fields[2]) == pytest.approx(m["y_mm"] - ref[1], abs=0.06)
        assert float(fields[3]) == pytest.approx(m["extension_mm"], abs=0.06)
    assert len(rows) == 1 + len(data["plan"]["modules"])


def test_report_is_self_contained_and_reasonable(demo_dir):
    text = (demo_dir / "report.html").read_text()
    assert "<script src=" not in text.replace("<script src=\"data:", "")
    assert "cdn." not in text.lower() or "cdn.plot.ly" not in text.split("<script")[0]
    assert (demo_dir / "report.html").stat().st_size < 10 * 2**20
    for word in ("Placement", "per-screw verdicts", "Parameters", "Warnings", "Stage counts"):
        assert word in text


def test_report_command_redraws_from_plan_only(demo_dir, tmp_path, capsys):
    out = tmp_path / "again"
    assert main(["report", str(demo_dir / "plan.json"), "--out", str(out), "--quiet"]) == 0
    for stem in EXPECTED:
        assert (out / f"{stem}.png").exists()
    assert (out / "report.html").exists()


def test_report_rejects_old_schema_and_missing_mesh(demo_dir, tmp_path, capsys):
    data = json.loads((demo_dir / "plan.json").read_text())
    old = dict(data, schema_version=0)
    (tmp_path / "old.json").write_text(json.dumps(old))
    out = tmp_path / "o"
    assert main(["report", str(tmp_path / "old.json"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "schema version 0" in err and "Traceback" not in err
    assert not out.exists()
    moved = json.loads(json.dumps(data))
    moved["inputs"]["mesh"]["source"] = str(tmp_path / "gone.stl")
    (tmp_path / "moved.json").write_text(json.dumps(moved))
    assert main(["report", str(tmp_path / "moved.json"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "gone.stl" in err and "--mesh" in err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["moved.json", "old.json"]


def test_figures_from_plan_without_mesh(demo_dir, tmp_path):
    view = PlanView.from_dict(load_plan(demo_dir))
    paths = write_figures(view, tmp_path)
    assert len(paths) == 10


def test_report_in_headless_chromium_offline(demo_dir, tmp_path):
    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have chromium and chromedriver: .ci/run installs them")
        pytest.skip("chromium and chromedriver are not installed (apt-get install chromium chromium-driver)")
    pytest.importorskip("selenium")
    shot = tmp_path / "shot.png"
    logs, canvases, webgl, requests = open_offline((demo_dir / "report.html").as_uri(), shot)
    severe = [entry for entry in logs if entry["level"] == "SEVERE"]
    assert not severe, severe
    assert canvases >= 1 and webgl
    assert all(r.startswith(("file:", "data:", "blob:")) for r in requests), requests
    img = plt.imread(shot)[..., :3]
    assert img.reshape(-1, 3).var(axis=0).max() > 0.01
