"""The first run's warm-up child (vacfix._warmup, vacfix._warmup_child) and the time limit's work clock (vacfix._jit)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from vacfix import _jit, _warmup
from vacfix.config import Config
from vacfix.selection import TimeShare, search_each_n

needs_numba = pytest.mark.skipif(not _jit.AVAILABLE, reason="the warm-up compiles numba kernels; numba is not in use here")

# Run in a second process on the cache the child filled: a search by each judge and a plan's
# verdicts, then the cache statistics of the kernels the child is there to compile.
_LOADER = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
from factories import CUP, random_scene
from vacfix.assess import assess
from vacfix.config import Config
from vacfix.inputs.cups import SGB10
from vacfix.inputs.screws import Screw
from vacfix.models.compliance_core import judge_cases
from vacfix.models.point_core import point_cases
from vacfix.models.softening import moment_caps
from vacfix.search import kernels
from vacfix.search.bounds import tipping
from vacfix.search.exact import Judge, SearchSpace, search

case = random_scene(3, n_candidates=70)
s = case.scene
space = SearchSpace(s.points, s.normals, case.cells, s.com, CUP.radius, "disks", "cells", 60.0, 50.0)
for kind in ("compliance", "point"):
    res = search(space, Judge(kind, case.loads, CUP, CUP.f_max), 3)
screws = [Screw(str(k), np.array([float(10 * k), 5.0, 30.0]), np.array([0.0, 0.0, -1.0])) for k in range(case.loads.n_screws)]
assess(s.points[res.config], s.normals[res.config], s.com, screws, case.loads, SGB10, Config())
out = {}
(expand_loop, _), = kernels._expand_loop._compiled.values()
for name, d in [("consider", kernels.CONSIDER[0]), ("judge_cases", judge_cases), ("point_cases", point_cases),
                ("moment_caps", moment_caps), ("tipping", tipping), ("offer", kernels.OFFER[0]),
                ("expand", expand_loop)]:
    st = d.stats
    out[name] = [sum(st.cache_hits.values()), sum(st.cache_misses.values())]
print("RESULT " + json.dumps(out))
"""


@needs_numba
def test_the_child_compiles_what_a_search_then_loads(tmp_path):
    """The child's kernels have the very types a real search and plan call them with: a second
    process finds every one of them in the cache (hits, no misses), and compiles the rest itself."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "VACFIX_WARMUP": "0"}
    markers = tmp_path / "markers"
    markers.mkdir()
    probe = [sys.executable, "-c", "from vacfix._warmup_child import cache_is_warm; print(cache_is_warm())"]
    assert subprocess.run(probe, env=env, capture_output=True, text=True, timeout=300).stdout.strip() == "False"
    done = subprocess.run([sys.executable, "-m", "vacfix._warmup_child", str(markers)], env=env, capture_output=True, timeout=900)
    assert done.returncode == 0
    assert sorted(p.name for p in markers.iterdir()) == sorted(_warmup.PHASES)
    assert subprocess.run(probe, env=env, capture_output=True, text=True, timeout=300).stdout.strip() == "True"  # no second child
    tests = os.path.dirname(os.path.abspath(__file__))
    run = subprocess.run([sys.executable, "-c", _LOADER, tests], env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    stats = json.loads(next(line for line in run.stdout.splitlines() if line.startswith("RESULT "))[7:])
    # Loaded (a hit) when called from Python or from a kernel compiled here; never compiled here (a miss).
    # (The exact judge, the group bound and the leaves' loop are inlined into consider, offer and expand.)
    loaded = ["consider", "judge_cases", "point_cases", "moment_caps", "tipping"]
    for name in loaded:
        hits, misses = stats[name]
        assert misses == 0 and hits >= 1, (name, hits, misses)
    # The group bound and the main loop are the main process's own work (the child does not compile them).
    assert stats["offer"][1] >= 1 and stats["expand"][1] >= 1


def test_wait_returns_when_the_child_ends_without_its_marker(tmp_path, monkeypatch):
    """A child that died (or was stopped) never holds the main process up; the wait counts as compiling."""
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(0.3)"])
    monkeypatch.setattr(_warmup, "_child", child)
    monkeypatch.setattr(_warmup, "_folder", tmp_path)
    before = _jit.compile_seconds()
    t0 = time.monotonic()
    _warmup.wait("judge", timeout=60.0)
    waited = time.monotonic() - t0
    assert waited < 30.0
    assert _jit.compile_seconds() - before >= 0.9 * waited
    (tmp_path / "report").touch()
    t0 = time.monotonic()
    _warmup.wait("report", timeout=60.0)  # its marker is there: no wait at all
    assert time.monotonic() - t0 < 0.5
    child.wait()


def test_no_child_no_wait():
    assert _warmup._child is None or not _warmup.running()
    t0 = time.monotonic()
    _warmup.wait("judge")
    assert time.monotonic() - t0 < 0.1


def test_turned_off_by_the_environment(monkeypatch):
    monkeypatch.setenv("VACFIX_WARMUP", "0")
    assert not _warmup.enabled()
    assert _warmup.start() is False


def test_the_work_clock_stands_still_while_compiling(monkeypatch):
    """Time limits measure the search's work: seconds spent compiling (or waiting for the child) do not count."""
    monkeypatch.setattr(_jit._clock, "total", _jit._clock.total)
    w0, t0 = _jit.work_clock(), time.perf_counter()
    _jit.waited_for_compile(5.0)
    w1, t1 = _jit.work_clock(), time.perf_counter()
    assert (w1 - w0) == pytest.approx((t1 - t0) - 5.0, abs=1e-3)


def test_compiling_does_not_use_up_the_next_searchs_time(monkeypatch):
    """search_each_n shares the time limit by the searches' work: a first search that spent 10 s
    compiling leaves the next one its full share (it used to get the 0.2 s floor)."""
    monkeypatch.setattr(_jit._clock, "total", _jit._clock.total)
    now = [1000.0]
    monkeypatch.setattr(_jit, "_now", lambda: now[0])
    shares: dict[int, float] = {}

    def one(n: int, share: TimeShare) -> float:
        shares[n] = share.seconds
        if n == 2:  # 10.5 s pass: 10 s compiling, 0.5 s searching
            now[0] += 10.5
            _jit.waited_for_compile(10.0)
        return 0.0

    search_each_n(Config(time_limit_s=3.0, n_min=2, n_max=3), one, lambda w: w)
    assert shares[2] == pytest.approx(3.0 * 1.0 / 3.5, abs=0.05)
    assert shares[3] == pytest.approx(3.0 - 0.5)


@pytest.mark.parametrize("warm", [False, True])
def test_a_first_run_says_it_is_compiling(monkeypatch, tmp_path, capsys, warm):
    from vacfix import _warmup, _warmup_child
    from vacfix.cli.main import main

    started = []
    monkeypatch.setattr(_warmup, "enabled", lambda: True)
    monkeypatch.setattr(_warmup_child, "cache_is_warm", lambda: warm)
    monkeypatch.setattr(_warmup, "start", lambda: started.append(1) or True)  # no child: nothing waits for one
    assert main(["demo", "--out", str(tmp_path / "o"), "--nmax", "2", "--no-report", "--time-limit", "0.3"]) in (0, 1)
    err = capsys.readouterr().err
    assert ("compiling its kernels on both cores" in err) is (not warm)
    assert started == ([] if warm else [1])
