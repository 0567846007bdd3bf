"""The command line: candidates on every shared mesh, demo, and bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from conftest import SHARED_MESHES, load_cases
from vacfix.cli.main import main

CASES = load_cases()


def case_args(case):
    args = [str(SHARED_MESHES / case["file"]), "--units", case["units"], "--up", case["up"], "--mass", str(case["mass_kg"])]
    args += ["--screws", str(SHARED_MESHES / case["screws"])]
    return args


@pytest.mark.skipif(not CASES, reason="../shared/meshes is not beside the repository")
@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_candidates_on_shared_meshes(case, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["candidates", *case_args(case), "--out", str(out), "--quiet"])
    assert code == 0
    data = json.loads((out / "candidates.json").read_text())
    counts = list(data["counts"].values())
    assert counts == sorted(counts, reverse=True) and counts[0] > 0
    assert data["counts"]["P4"] == len(data["candidates"]["index"])
    assert "P_support" in capsys.readouterr().out
    header = (out / "stages.ply").read_bytes()[:400]
    assert b"property uchar stage" in header


def test_candidates_on_the_example(tmp_path, capsys):
    from vacfix.examples import CASING_MESH, CASING_SCREWS

    out = tmp_path / "demo"
    assert main(["candidates", str(CASING_MESH), "--screws", str(CASING_SCREWS), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "P4" in text and "Step 3" in text
    ply = trimesh.load(out / "stages.ply")
    data = json.loads((out / "candidates.json").read_text())
    assert len(ply.vertices) == data["counts"]["P0"]


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda p: p / "missing.stl", "not found"),
        (lambda p: (p / "empty.stl").write_bytes(b"") and p / "empty.stl" or p / "empty.stl", "is empty"),
    ],
)
def test_bad_mesh_exit_2(tmp_path, capsys, make, match):
    path = make(tmp_path)
    code = main(["candidates", str(path), "--mass", "1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.startswith("vacfix: error")]) == 1
    import re

    assert re.search(match, err)
    assert not (tmp_path / "o").exists()


def test_nan_mesh_exit_2(tmp_path, capsys):
    path = tmp_path / "nan.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
    code = main(["candidates", str(path), "--mass", "1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "NaN" in err and "Traceback" not in err


def test_bad_screw_entry_exit_2(tmp_path, capsys):
    screws = tmp_path / "s.yaml"
    screws.write_text("screws:\n  - {id: a, position: [0, 0, oops]}\n")
    code = main(["demo", "--screws", str(screws), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "s.yaml" in err and "entry 0" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_foreign_output_folder_is_not_overwritten(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    assert main(["demo", "--out", str(out), "--quiet", "--nmax", "2"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "thesis.tex").read_text() == "precious"
    # A folder vacfix wrote is replaced whole.
    out2 = tmp_path / "again"
    assert main(["demo", "--out", str(out2), "--quiet", "--nmax", "2", "--no-report"]) in (0, 1)
    assert main(["demo", "--out", str(out2), "--quiet", "--nmax", "2", "--no-report"]) in (0, 1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again", "mine"]


def test_installed_command_runs(tmp_path):
    out = tmp_path / "o"
    proc = subprocess.run(
        [sys.executable, "-m", "vacfix", "candidates", str(tmp_path / "none.stl"), "--mass", "1", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert "not found" in proc.stderr and "Traceback" not in proc.stderr
    assert np.isfinite(1.0)


QUICK = ["--nmax", "2", "--no-report", "--quiet"]


def _manifest(folder):
    return set(json.loads((folder / ".vacfix-manifest").read_text())["entries"])


def test_report_and_export_add_to_the_plan_folder_and_keep_the_rest(tmp_path, capsys):
    demo = tmp_path / "demo"
    assert main(["demo", "--out", str(demo), *QUICK]) in (0, 1)
    (demo / "photos").mkdir()
    (demo / "photos" / "rig.jpg").write_bytes(b"jpg")
    assert main(["report", str(demo), "--quiet"]) == 0
    assert main(["export-mjcf", str(demo), "--quiet"]) == 0
    assert main(["export-mjcf", str(demo), "--quiet"]) == 0  # its own scene.xml: no --force needed
    assert (demo / "photos" / "rig.jpg").read_bytes() == b"jpg"
    assert {"report.html", "fig_ft.png", "cell_sheet.pdf", "scene.xml", "scene.part.stl", "plan.json"} <= _manifest(demo)
    assert "photos/" not in _manifest(demo)
    capsys.readouterr()
    assert main(["demo", "--out", str(demo), *QUICK]) == 2  # the user's photos/ stop the replace
    assert "'photos/', which vacfix did not write" in capsys.readouterr().err
    (demo / "photos" / "rig.jpg").unlink()
    (demo / "photos").rmdir()
    assert main(["demo", "--out", str(demo), *QUICK]) in (0, 1)  # all vacfix's now: replaced whole
    assert not (demo / "report.html").exists() and not (demo / "scene.xml").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo"]


def test_simulate_adds_its_files_to_the_plan_folder(tmp_path):
    pytest.importorskip("mujoco")
    demo = tmp_path / "demo"
    assert main(["demo", "--out", str(demo), *QUICK]) in (0, 1)
    (demo / "notes.txt").write_text("mine")
    assert main(["simulate", str(demo), "--screw", "5", "--quiet"]) == 0
    data = json.loads((demo / "sim.json").read_text())
    assert all(r[0]["id"] == "5" for r in data["simulation"]["configurations"].values())
    assert (demo / "notes.txt").read_text() == "mine"
    assert {"sim.json", "sim.md"} <= _manifest(demo) and "notes.txt" not in _manifest(demo)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo"]


def test_a_vacfix_folder_without_marker_is_replaced_with_force_only(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["demo", "--out", str(out), *QUICK]) in (0, 1)
    (out / ".vacfix-output").unlink()
    (out / ".vacfix-manifest").unlink()
    assert main(["demo", "--out", str(out), *QUICK]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert main(["demo", "--out", str(out), *QUICK, "--force"]) in (0, 1)
    assert (out / ".vacfix-manifest").exists()
    link = tmp_path / "link"
    link.symlink_to(out)
    assert main(["demo", "--out", str(link), *QUICK]) in (0, 1)  # through a symlink, no litter
    assert link.is_symlink() and sorted(p.name for p in tmp_path.iterdir()) == ["link", "o"]
