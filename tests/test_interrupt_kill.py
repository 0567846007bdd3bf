"""SIGKILL at random points of a run: the output path always names a complete folder, old or new,
and the next run leaves no temporary folder, old folder or lock behind."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import trimesh

from vacfix.io.outdir import LOCK_TAG, MARKER, OLD_TAG, TMP_TAG, listing, read_manifest

# A run in miniature: 40 files written one by one, then the commit.
CHILD = r"""
import sys, time
from vacfix.io.outdir import OutputDir
out, gen, mode = sys.argv[1], sys.argv[2], sys.argv[3]
with OutputDir(out, mode=mode) as od, od.stage() as tmp:
    for k in range(40):
        (tmp / f"f{k:02d}.txt").write_text(gen)
        time.sleep(0.002)
    (tmp / "sub").mkdir()
    (tmp / "sub" / "g.txt").write_text(gen)
"""


def run_child(out: Path, gen: int, env: dict[str, str] | None = None, kill_after: float | None = None, mode: str = "replace") -> int:
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(out), str(gen), mode], env=dict(os.environ, **(env or {})),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if kill_after is not None:
        time.sleep(kill_after)
        proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert b"Traceback" not in err, err.decode()
    return proc.returncode


def generation(out: Path) -> int:
    """The generation the folder holds; it must be complete (its listing is its manifest) and of one generation."""
    manifest = read_manifest(out)
    names = listing(out)
    assert manifest is not None and (out / MARKER).is_file(), os.listdir(out)
    assert set(names) == manifest, (sorted(names), sorted(manifest))
    gens = {(out / n).read_text() for n in names if not n.endswith("/")}
    assert len(gens) == 1, gens
    assert len([n for n in names if n.startswith("f")]) == 40
    return int(gens.pop())


def leftovers(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if TMP_TAG in p.name or OLD_TAG in p.name or LOCK_TAG in p.name)


def test_kill_at_random_points_leaves_a_complete_old_or_new_folder(tmp_path):
    out = tmp_path / "out"
    assert run_child(out, 0) == 0
    t0 = time.perf_counter()
    assert run_child(out, 1) == 0
    duration = time.perf_counter() - t0
    current = generation(out)
    rng = random.Random(20240613)
    points = sorted(rng.uniform(0.0, 1.2 * duration) for _ in range(24))
    for k, t in enumerate(points, start=2):
        run_child(out, k, kill_after=t)
        now = generation(out)  # complete, and either the previous folder or the new one
        assert now in (current, k), (now, current, k)
        current = now
    assert run_child(out, 99) == 0
    assert generation(out) == 99 and leftovers(tmp_path) == []


@pytest.mark.parametrize("point, env", [
    ("staged", {}),
    ("exchanged", {}),
    ("staged", {"VACFIX_SWAP": "rename"}),
    ("between-renames", {"VACFIX_SWAP": "rename"}),
])
def test_kill_inside_the_commit(tmp_path, point, env):
    out = tmp_path / "out"
    assert run_child(out, 1) == 0
    assert run_child(out, 2, env={**env, "VACFIX_TEST_CRASH_AT": point}) == -signal.SIGKILL
    if point == "between-renames":
        assert not out.exists()  # the fallback's stated window: two renames apart
    else:
        assert generation(out) == (2 if point == "exchanged" else 1)
    assert run_child(out, 3, env=env) == 0  # the next run puts things right and cleans up
    assert generation(out) == 3 and leftovers(tmp_path) == []


def test_kill_between_renames_then_the_old_folder_comes_back(tmp_path):
    out = tmp_path / "out"
    assert run_child(out, 1) == 0
    assert run_child(out, 2, env={"VACFIX_SWAP": "rename", "VACFIX_TEST_CRASH_AT": "between-renames"}) == -signal.SIGKILL
    from vacfix.io.outdir import OutputDir

    with OutputDir(out):
        assert generation(out) == 1  # restored before anything else happens
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("point", ["update-manifest", "update-partial"])
def test_kill_while_adding_files_to_a_plan_folder(tmp_path, point):
    out = tmp_path / "out"
    assert run_child(out, 1) == 0
    assert run_child(out, 2, env={"VACFIX_TEST_CRASH_AT": point}, mode="update") == -signal.SIGKILL
    for name in listing(out):  # every file whole: old or new, never cut (the killed run's staging folder aside)
        if not name.endswith("/") and not name.startswith(TMP_TAG):
            assert (out / name).read_text() in ("1", "2")
    assert run_child(out, 3, mode="update") == 0
    assert generation(out) == 3 and leftovers(tmp_path) == []
    assert run_child(out, 4) == 0  # the folder is still vacfix's: a plain run replaces it
    assert generation(out) == 4 and leftovers(tmp_path) == []


def test_kill_a_real_command_at_random_points(tmp_path):
    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(100.0, 60.0, 30.0)).export(mesh)
    out = tmp_path / "cand"
    cmd = [sys.executable, "-m", "vacfix", "candidates", str(mesh), "--mass", "0.5", "--out", str(out), "--quiet"]
    t0 = time.perf_counter()
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    duration = time.perf_counter() - t0
    first = json.loads((out / "candidates.json").read_text())
    rng = random.Random(7)
    hooks = [{"VACFIX_TEST_CRASH_AT": "staged"}, {"VACFIX_TEST_CRASH_AT": "exchanged"},
             {"VACFIX_SWAP": "rename", "VACFIX_TEST_CRASH_AT": "between-renames"}]
    for k in range(8):
        env = dict(os.environ, **(hooks[k] if k < len(hooks) else {}))
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if k >= len(hooks):
            time.sleep(rng.uniform(0.3, 1.1) * duration)
            proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=120)
        if out.exists():  # complete: the manifest is the listing, and the result is the run's
            assert set(listing(out)) == read_manifest(out)
            assert json.loads((out / "candidates.json").read_text())["counts"] == first["counts"]
        else:
            assert k == 2  # only inside the fallback's two-rename window
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert leftovers(tmp_path) == [] and sorted(os.listdir(tmp_path)) == ["box.stl", "cand"]
