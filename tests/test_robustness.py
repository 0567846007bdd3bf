"""Bad input, interrupted runs, determinism and property tests."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robustness_matrix import ROWS
from vacfix.candidates import find_candidates
from vacfix.cli.main import main
from vacfix.errors import VacfixError
from vacfix.examples import CASING_SCREWS
from vacfix.inputs.mesh import load_mesh
from vacfix.inputs.screws import parse_screws

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("row", ROWS, ids=[r.name for r in ROWS])
def test_bad_input_matrix(row, tmp_path, capsys):
    before = {p.name for p in tmp_path.iterdir()}
    argv = row.build(tmp_path)
    created = {p.name for p in tmp_path.iterdir()} - before
    code = main(argv)
    err = capsys.readouterr().err
    assert code in row.code, err
    assert "Traceback" not in err
    assert re.search(row.message, err, re.S), err
    if code == 2:
        errors = [ln for ln in err.splitlines() if ln.startswith("vacfix: error")]
        assert len(errors) == 1
        # Nothing half-written: no new output folder, no temporary litter.
        after = {p.name for p in tmp_path.iterdir()}
        assert after - before - created <= set()
        assert not any(".vacfix-tmp" in p.name for p in tmp_path.rglob("*"))
    if row.name.startswith("output folder holding"):
        assert (tmp_path / "out" / "notes.txt").read_text() == "mine"


def test_robustness_doc_lists_every_row():
    doc = (REPO / "docs" / "robustness.md").read_text()
    for row in ROWS:
        assert f"| {row.name} |" in doc, f"docs/robustness.md is missing '{row.name}': run python scripts/robustness_doc.py"


def test_unexpected_error_exits_3_with_traceback_file(tmp_path, capsys, monkeypatch):
    plan_module = sys.modules["vacfix.plan"]

    def boom(*a, **k):
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(plan_module, "plan", boom)
    code = main(["demo", "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 3 and "this is a bug" in err and "Traceback" not in err
    path = re.search(r"traceback is in (\S+);", err).group(1)
    assert "simulated bug" in Path(path).read_text()
    with pytest.raises(RuntimeError):
        main(["demo", "--out", str(tmp_path / "o"), "--quiet", "--debug"])


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_keeps_previous_folder_and_no_litter(tmp_path, sig):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quiet", "--nmax", "2", "--no-report", "--search-budget", "20000"]) in (0, 1)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # Interrupt a second run in the middle of writing its report (the slowest part).
    proc = subprocess.Popen(
        [sys.executable, "-m", "vacfix", "demo", "--out", str(out), "--quiet", "--search-budget", "20000"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    deadline = time.time() + 120
    while time.time() < deadline and not any(".vacfix-tmp" in p.name for p in tmp_path.iterdir()):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (130, 143, -sig), err
    assert b"Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo"]


def test_interrupt_during_the_long_search_is_prompt(tmp_path):
    # The full 3-module search on the example runs for seconds in compiled code; it walks in
    # batches, so it reports progress and an interrupt takes effect at the next batch.
    out = tmp_path / "demo"
    proc = subprocess.Popen(
        [sys.executable, "-m", "vacfix", "demo", "--out", str(out), "--model", "point", "--no-report"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if "of the pairs walked" in line:
            break
    assert any("of the pairs walked" in ln for ln in seen), "".join(seen)
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    assert proc.returncode == 130, rest
    assert "interrupted; nothing was written" in rest and "Traceback" not in rest
    assert "of the pairs walked" not in rest  # stopped at the next batch, not at the end of the walk
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == []


def _plan_bytes(tmp: Path, env_extra: dict[str, str], name: str, extra: list[str] | None = None) -> str:
    out = tmp / name
    env = dict(os.environ, **env_extra)
    proc = subprocess.run(
        [sys.executable, "-m", "vacfix", "demo", "--out", str(out), "--quiet", "--no-report", "--search-budget", "200000", *(extra or [])],
        env=env, capture_output=True, text=True,
    )
    assert proc.returncode in (0, 1), proc.stderr
    data = json.loads((out / "plan.json").read_text())
    data["created_utc"] = ""
    return json.dumps(data)


def test_same_plan_across_hash_seeds_and_thread_counts(tmp_path):
    a = _plan_bytes(tmp_path, {"PYTHONHASHSEED": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}, "a")
    b = _plan_bytes(tmp_path, {"PYTHONHASHSEED": "999", "OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"}, "b")
    assert a == b


def test_face_and_screw_order_do_not_change_the_choice(tmp_path, casing_part):
    from vacfix.config import Config
    from vacfix.inputs.screws import load_screws
    from vacfix.plan import plan

    screws = load_screws(CASING_SCREWS).screws
    cfg = Config(area_shortlist=8)
    ref = plan(casing_part, screws, config=cfg, search_budget=200_000)
    mesh = casing_part.mesh.copy()
    mesh.faces = mesh.faces[np.random.default_rng(3).permutation(len(mesh.faces))]
    # The posed copy has lost the file's zero-area slivers, so it is judged open and would take the
    # surface centroid; give it the same COM, so only the orders differ.
    other = plan(load_mesh(mesh, mass_kg=1.19, com=casing_part.com), list(reversed(screws)), config=cfg, search_budget=200_000)
    assert other.chosen_n == ref.chosen_n
    np.testing.assert_allclose(other.chosen.points, ref.chosen.points)


# --- property tests ------------------------------------------------------------------


@settings(suppress_health_check=[HealthCheck.too_slow], deadline=None, max_examples=25)
@given(seed=st.integers(0, 2**16), n_tri=st.integers(1, 40), scale=st.floats(1.0, 300.0))
def test_random_triangle_soups_raise_only_vacfix_errors(seed, n_tri, scale):
    rng = np.random.default_rng(seed)
    v = rng.normal(scale=scale, size=(n_tri * 3, 3))
    f = np.arange(n_tri * 3).reshape(-1, 3)
    try:
        part = load_mesh(trimesh.Trimesh(v, f, process=False), mass_kg=1.0)
        record = find_candidates(part)
    except VacfixError:
        return
    counts = list(record.counts().values())
    assert counts == sorted(counts, reverse=True)


@settings(suppress_health_check=[HealthCheck.too_slow], deadline=None, max_examples=6)
@given(seed=st.integers(0, 2**16), holes=st.integers(0, 4), sphere=st.booleans())
def test_random_shapes_with_holes_plan_or_fail_cleanly(seed, holes, sphere):
    from vacfix.config import Config
    from vacfix.inputs.screws import Screw
    from vacfix.plan import plan

    rng = np.random.default_rng(seed)
    if sphere:
        mesh = trimesh.creation.icosphere(3, radius=float(rng.uniform(30, 80)))
    else:
        mesh = trimesh.creation.box(extents=rng.uniform(40, 200, 3))
    # Holes: remove the faces near a few random points (an open, dirty mesh).
    for _ in range(holes):
        c = mesh.vertices[rng.integers(len(mesh.vertices))]
        keep = np.linalg.norm(mesh.triangles_center - c, axis=1) > rng.uniform(3, 15)
        if keep.sum() > 4:
            mesh.update_faces(keep)
    top = float(mesh.bounds[1, 2])
    screws = [Screw(id=str(k), position=np.array([*rng.uniform(-20, 20, 2), top]), axis=np.array([0, 0, -1.0])) for k in range(2)]
    try:
        result = plan(mesh, screws, mass_kg=float(rng.uniform(0.1, 2.0)), config=Config(n_max=3, area_shortlist=3), search_budget=20_000)
    except VacfixError:
        return
    counts = list(result.record.counts().values())
    assert counts == sorted(counts, reverse=True)


@given(seed=st.integers(0, 2**16))
def test_random_screw_files_raise_only_screw_errors(seed):
    from vacfix.errors import ScrewFileError

    rng = np.random.default_rng(seed)
    choices = [None, "x", 1, [1, 2], [1, 2, 3], [np.nan, 0, 0], [0, 0, 0], {"a": 1}, [], "1,2,3"]
    entries = []
    for k in range(int(rng.integers(0, 4))):
        e = {}
        if rng.random() < 0.9:
            e["id"] = choices[int(rng.integers(len(choices)))] if rng.random() < 0.3 else f"s{k % 2}"
        for key in ("position", "axis", "torque"):
            if rng.random() < 0.8:
                e[key] = choices[int(rng.integers(len(choices)))]
        entries.append(e)
    try:
        parse_screws({"screws": entries})
    except ScrewFileError:
        pass


@given(seed=st.integers(0, 2**16))
def test_three_point_residuals_vanish_for_non_collinear_vertical_contacts(seed):
    from vacfix.inputs.screws import Screw
    from vacfix.models.point import build_equilibrium, build_loads, solve_point_statics

    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-100, 100, (3, 2)), rng.uniform(0, 10, 3)])
    area2 = abs(np.linalg.det(np.column_stack([pts[:, :2], np.ones(3)])))
    if area2 < 200:
        return
    com = np.array([*rng.uniform(-50, 50, 2), 30.0])
    screws = [Screw(id="s", position=np.array([*rng.uniform(-100, 100, 2), 60.0]), axis=np.array([0, 0, -1.0]))]
    a = build_equilibrium(pts[None], np.tile([0, 0, 1.0], (1, 3, 1)), com)
    st_ = solve_point_statics(a, build_loads(float(rng.uniform(0.1, 2)), com, screws), 5.7, 18.0)
    assert st_.residual_force[0, 0] < 1e-7 and st_.residual_moment[0, 0] < 1e-5  # loads up to ~40 N, moments ~1e4 N·mm
