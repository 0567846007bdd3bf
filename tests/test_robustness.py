"""Bad input, interrupted runs, determinism and property tests."""

from __future__ import annotations

import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robustness_matrix import ROWS, run_row
from vacfix.candidates import find_candidates
from vacfix.cli.main import main
from vacfix.errors import VacfixError
from vacfix.examples import CASING_SCREWS
from vacfix.inputs.mesh import load_mesh
from vacfix.inputs.screws import parse_screws
from vacfix.io.outdir import LOCK_TAG, TMP_TAG

REPO = Path(__file__).resolve().parents[1]


def _params():
    for row in ROWS:
        marks = [pytest.mark.xfail(strict=True, reason=row.xfail)] if row.xfail else []
        yield pytest.param(row, id=row.name, marks=marks)


@pytest.mark.parametrize("row", list(_params()))
def test_bad_input_matrix(row, tmp_path, monkeypatch):
    tmp = tmp_path / "row"
    tmp.mkdir()
    home = tmp_path / "home"
    home.mkdir()
    (home / "mine.txt").write_text("x")
    monkeypatch.setenv("HOME", str(home))  # whatever a row gets wrong, the real home is out of reach
    argv = row.build(tmp)
    before = set(os.listdir(tmp))
    code, err, _ = run_row(row, argv, tmp, monkeypatch)
    assert code in row.code, err
    assert "Traceback" not in err
    assert re.search(row.message, err, re.S), err
    assert not any(TMP_TAG in p.name or LOCK_TAG in p.name for p in tmp.rglob("*")), sorted(p.name for p in tmp.rglob("*"))
    if code == 2:
        errors = [ln for ln in err.splitlines() if ln.startswith("vacfix: error")]
        assert len(errors) == 1, err
        assert set(os.listdir(tmp)) == before, "something was written"  # nothing half-written
    if row.after is not None:
        row.after(tmp)
    assert (home / "mine.txt").read_text() == "x"


def test_robustness_doc_lists_every_row():
    doc = (REPO / "docs" / "robustness.md").read_text()
    for row in ROWS:
        assert f"| {row.name} " in doc, f"docs/robustness.md is missing '{row.name}': run python scripts/robustness_doc.py"
    assert len(ROWS) >= 80


def test_unexpected_error_exits_3_with_traceback_file(tmp_path, capsys, monkeypatch):
    plan_module = importlib.import_module("vacfix.pipeline")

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


def _plan_bytes(tmp: Path, env_extra: dict[str, str], name: str, extra: list[str] | None = None) -> str:
    out = tmp / name
    env = dict(os.environ, **env_extra)
    proc = subprocess.run(
        [sys.executable, "-m", "vacfix", "demo", "--out", str(out), "--quiet", "--no-report", "--nmax", "2", "--time-limit", "0", *(extra or [])],
        env=env, capture_output=True, text=True,
    )
    assert proc.returncode in (0, 1), proc.stderr
    data = json.loads((out / "plan.json").read_text())
    data["created_utc"] = ""
    return json.dumps(_without_times(data)) + (out / "table1.csv").read_text()


def _without_times(x):
    """The plan without its wall-clock times (they are timestamps, not results)."""
    if isinstance(x, dict):
        return {k: _without_times(v) for k, v in x.items() if not (k.endswith("time_s") or k == "timings_s")}
    if isinstance(x, list):
        return [_without_times(v) for v in x]
    return x


def test_same_plan_across_hash_seeds_and_thread_counts(tmp_path):
    a = _plan_bytes(tmp_path, {"PYTHONHASHSEED": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "VACFIX_WORKERS": "1"}, "a")
    b = _plan_bytes(tmp_path, {"PYTHONHASHSEED": "999", "OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"}, "b")
    assert a == b


def test_face_and_screw_order_do_not_change_the_choice(tmp_path, casing_part):
    from vacfix.config import Config
    from vacfix.inputs.screws import load_screws
    from vacfix.pipeline import plan

    screws = load_screws(CASING_SCREWS).screws
    cfg = Config(time_limit_s=0, search_budget=20_000)
    ref = plan(casing_part, screws, config=cfg)
    mesh = casing_part.mesh.copy()
    mesh.faces = mesh.faces[np.random.default_rng(3).permutation(len(mesh.faces))]
    # The posed copy has lost the file's zero-area slivers, so it is judged open and would take the
    # surface centroid; give it the same COM, so only the orders differ.
    other = plan(load_mesh(mesh, mass_kg=1.19, com=casing_part.com), list(reversed(screws)), config=cfg)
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
    from vacfix.pipeline import plan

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
        result = plan(mesh, screws, mass_kg=float(rng.uniform(0.1, 2.0)), config=Config(n_max=3, time_limit_s=0, search_budget=5_000))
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
