"""The compiled search equals the numpy exhaustive search: optimum, keys and shortlists.

The numpy path scores every configuration (no pruning) and is itself checked
against itertools in test_search.py, so it is the oracle here. Keys agree to
rounding only: the two evaluate the same normal equations in a different order.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from vacfix.inputs.screws import Screw
from vacfix.models.point import build_loads
from vacfix.search import legacy_kernels as kernels
from vacfix.search.constraints import cell_of
from vacfix.search.legacy import Candidates, _score_block, search_best

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason=f"numba unavailable: {kernels.WHY_UNAVAILABLE}")

R, F_MAX, PRESS = 8.7, 5.7, 18.0


def scene(seed: int, c: int, tilt: float = 0.15, screws: int = 9, torque: bool = False, sideways: bool = False,
          flat: bool = False):
    """Random candidates under a part, with screws spread over it."""
    rng = np.random.default_rng(seed)
    if flat:  # a regular grid: many ties and exactly vertical normals
        side = int(np.ceil(np.sqrt(c)))
        gx, gy = np.meshgrid(np.arange(side) * 9.0, np.arange(side) * 6.0)
        xy = np.column_stack([gx.ravel(), gy.ravel()])[:c]
        pts = np.column_stack([xy, np.zeros(len(xy))])
        nrm = np.tile([0.0, 0.0, 1.0], (len(xy), 1))
        lo, hi = xy.min(axis=0), xy.max(axis=0)
    else:
        lo, hi = np.array([0.0, 0.0]), np.array([160.0, 100.0])
        xy = rng.uniform(lo, hi, (c, 2))
        pts = np.column_stack([xy, rng.uniform(0, 8, c)])
        nrm = np.column_stack([rng.normal(0, tilt, (c, 2)), np.ones(c)])
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    com = np.array([*rng.uniform(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo)), 25.0])
    sc = []
    for k in range(screws):
        axis = np.array([0, 0, -1.0])
        if sideways and k % 3 == 1:
            axis = np.array([1.0, 0.0, 0.0])
        sc.append(Screw(id=str(k), position=np.array([*rng.uniform(lo, hi), 50.0]), axis=axis,
                        torque=float(rng.uniform(-300, 300)) if torque else 0.0))
    cells = cell_of(xy, lo, 60 / np.sqrt(2))
    return Candidates(pts, nrm, cells, np.arange(len(xy))), com, build_loads(float(rng.uniform(0.3, 1.5)), com, sc)


def keys_of(cand, com, loads, rows):
    keep, holds, worst, margin = _score_block(np.asarray(rows), cand, com, loads, R, F_MAX, PRESS, "disks")
    assert keep.size == len(rows)
    return np.column_stack([holds.astype(float), worst, margin])


def assert_same_search(cand, com, loads, n, shortlist=0, **kw):
    fast = search_best(cand, n, com, loads, R, F_MAX, PRESS, shortlist=shortlist, **kw)
    slow = search_best(cand, n, com, loads, R, F_MAX, PRESS, shortlist=shortlist, compiled=False, budget=10**9, **kw)
    assert fast.method == ("exhaustive" if n == 2 else "pruned")
    if slow.config is None:
        assert fast.config is None
        return fast
    assert (fast.holds_all, fast.worst_threshold == np.inf) == (slow.holds_all, slow.worst_threshold == np.inf)
    assert fast.worst_threshold == pytest.approx(slow.worst_threshold, rel=1e-9)
    assert fast.margin == pytest.approx(slow.margin, rel=1e-9, abs=1e-9)
    # The same configuration unless two keys tie to rounding.
    if not np.array_equal(fast.config, slow.config):
        k = keys_of(cand, com, loads, [fast.config, slow.config])
        np.testing.assert_allclose(k[0], k[1], rtol=1e-9)
    if n == 2:
        assert (fast.n_hull, fast.n_hold_all) == (slow.n_hull, slow.n_hold_all)
    if shortlist:
        # The shortlists rank the same keys (rows may differ only among rounding ties).
        kf = keys_of(cand, com, loads, fast.shortlist)
        ks = keys_of(cand, com, loads, slow.shortlist)
        assert len(kf) == len(ks)
        top_f = kf[:shortlist][np.lexsort((-kf[:shortlist, 2], -kf[:shortlist, 1], -kf[:shortlist, 0]))]
        top_s = ks[:shortlist][np.lexsort((-ks[:shortlist, 2], -ks[:shortlist, 1], -ks[:shortlist, 0]))]
        np.testing.assert_allclose(top_f, top_s, rtol=1e-9)
        np.testing.assert_allclose(np.sort(kf[:, 2])[-shortlist:], np.sort(ks[:, 2])[-shortlist:], rtol=1e-9)
    return fast


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("n", [2, 3])
def test_compiled_equals_exhaustive(seed, n):
    cand, com, loads = scene(seed, 45)
    assert_same_search(cand, com, loads, n)


@pytest.mark.parametrize("seed", range(6))
def test_compiled_equals_exhaustive_with_shortlists(seed):
    cand, com, loads = scene(50 + seed, 60)
    assert_same_search(cand, com, loads, 3, shortlist=6)
    assert_same_search(cand, com, loads, 2, shortlist=6)


@pytest.mark.parametrize("case", ["steep", "torque", "sideways", "distance", "one screw", "flat grid"])
def test_compiled_equals_exhaustive_on_hard_cases(case):
    kw = {}
    if case == "steep":
        cand, com, loads = scene(7, 60, tilt=0.8)
    elif case == "torque":
        cand, com, loads = scene(8, 60, torque=True)
    elif case == "sideways":
        cand, com, loads = scene(9, 60, sideways=True)
    elif case == "distance":
        cand, com, loads = scene(10, 60)
        kw = {"spacing": "distance", "footprint": 40.0}
    elif case == "one screw":
        cand, com, loads = scene(11, 60, screws=1)
    else:
        cand, com, loads = scene(12, 64, flat=True)
    for n in (2, 3):
        assert_same_search(cand, com, loads, n, shortlist=5, **kw)


def test_seeded_search_equals_exhaustive():
    # Above 360 candidates the bar is seeded from subsamples and a polishing pass.
    cand, com, loads = scene(21, 380, screws=5)
    res = assert_same_search(cand, com, loads, 3, shortlist=4)
    assert res.n_evaluated is not None and res.n_evaluated < res.n_configurations / 20


@pytest.mark.parametrize("batch", [1, 37, 10**9])
def test_batched_walk_equals_exhaustive(monkeypatch, batch):
    # The walk runs in batches of first indices, the bars rising between them; any batch size
    # (one pair per batch, a few, or all at once) must give the exhaustive optimum and shortlists.
    import vacfix.search.legacy as search_module

    monkeypatch.setattr(search_module, "BATCH_PAIRS", batch)
    for cand, com, loads in (scene(31, 70), scene(33, 64, flat=True)):  # the flat grid: many exact ties
        assert_same_search(cand, com, loads, 3, shortlist=5)


def test_long_walks_report_progress(monkeypatch):
    import vacfix.search.legacy as search_module

    monkeypatch.setattr(search_module, "BATCH_PAIRS", 50)
    monkeypatch.setattr(search_module, "PROGRESS_EVERY_S", 0.0)
    cand, com, loads = scene(32, 60)
    lines: list[str] = []
    res = search_best(cand, 3, com, loads, R, F_MAX, PRESS, shortlist=3, progress=lines.append)
    walked = [m for m in lines if "of the pairs walked" in m]
    assert len(walked) >= 10 and any("margin list" in m for m in walked)
    done = [int(m.split("%")[0].split()[-1]) for m in walked if "margin list" not in m]
    assert done == sorted(done) and 0 < done[0] and done[-1] < 100
    assert res.config is not None


def test_batches_cover_every_first_index_once():
    from vacfix.search.legacy import _batches, _pairs_before

    for c in (1, 2, 3, 50, 2554, 10_000):
        b = _batches(c)
        assert b[0] == 0 and b[-1] == c and np.all(np.diff(b) > 0)
        total = sum(_pairs_before(c, int(b[k + 1])) - _pairs_before(c, int(b[k])) for k in range(len(b) - 1))
        assert total == c * (c - 1) // 2


def test_collinear_candidates_go_to_numpy():
    # Contacts in a row with vertical normals: every triple is singular and takes numpy's SVD path.
    xy = np.column_stack([np.linspace(0, 150, 24), np.full(24, 50.0)])
    xy[::5, 1] += 0.5  # a few just off the line: ill-conditioned but not singular
    pts = np.column_stack([xy, np.zeros(24)])
    nrm = np.tile([0.0, 0.0, 1.0], (24, 1))
    cand = Candidates(pts, nrm, cell_of(xy, np.zeros(2), 60 / np.sqrt(2)), np.arange(24))
    com = np.array([75.0, 50.0, 20.0])
    loads = build_loads(0.5, com, [Screw(id="0", position=np.array([70.0, 50.0, 40.0]), axis=np.array([0, 0, -1.0]))])
    for n in (2, 3):
        assert_same_search(cand, com, loads, n, shortlist=3)


def test_thread_count_does_not_change_the_result(monkeypatch):
    cand, com, loads = scene(31, 420, screws=6)
    out = []
    for w in ("1", "2"):
        monkeypatch.setenv("VACFIX_WORKERS", w)
        r = search_best(cand, 3, com, loads, R, F_MAX, PRESS, shortlist=5)
        out.append((r.config.tolist(), r.worst_threshold, r.margin, r.shortlist.tolist()))
    assert out[0] == out[1]


def test_tree_covers_every_candidate_once():
    cand, com, loads = scene(3, 101)
    cols = np.concatenate([cand.normals, np.cross(cand.points - com, cand.normals)], axis=1)
    b0 = loads.b_gravity[None] + loads.b_torque
    tree = kernels.Tree(cand.points[:, :2], cols, cand.cells, b0, loads.b_press)
    assert sorted(tree.order.tolist()) == list(range(101))
    ac = cols[tree.order]
    for k in range(len(tree.start)):
        blk = ac[tree.start[k]:tree.end[k]]
        assert np.all(np.abs(blk - tree.ac[k]) <= tree.hw[k])
        if tree.left[k] >= 0:
            assert (tree.start[tree.left[k]], tree.end[tree.right[k]]) == (tree.start[k], tree.end[k])
            assert tree.end[tree.left[k]] == tree.start[tree.right[k]]
    front = tree.frontier(3)
    covered = np.concatenate([np.arange(tree.start[k], tree.end[k]) for k in front])
    assert sorted(covered.tolist()) == list(range(101))


def test_without_numba_the_numpy_search_runs():
    code = (
        "import json, sys; sys.path.insert(0, 'tests');"
        "from test_kernels import scene, R, F_MAX, PRESS;"
        "from vacfix.search import legacy_kernels as kernels; from vacfix.search.legacy import search_best;"
        "assert not kernels.AVAILABLE;"
        "cand, com, loads = scene(1, 30);"
        "r = search_best(cand, 3, com, loads, R, F_MAX, PRESS);"
        "print(r.method, json.dumps(r.config.tolist()))"
    )
    env = {**os.environ, "VACFIX_NO_NUMBA": "1"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          cwd=os.path.dirname(os.path.dirname(__file__)))
    assert proc.returncode == 0, proc.stderr
    method, config = proc.stdout.split(" ", 1)
    assert method == "exhaustive"
    cand, com, loads = scene(1, 30)
    assert json.loads(config) == search_best(cand, 3, com, loads, R, F_MAX, PRESS).config.tolist()


@pytest.mark.parametrize("seed", range(60))
def test_long_shortlists_match_on_varied_scenes(seed):
    # A long key list keeps the bar low and exercises the interval bounds on many nodes; these
    # scenes catch an unsound bound on contacts i and j (their c(v) interval shrunk to 0.3 of its width).
    tilt = [0.05, 0.3, 0.8][seed % 3]
    cand, com, loads = scene(1000 + seed, 70, tilt=tilt, torque=seed % 2 == 0, sideways=seed % 4 == 1)
    assert_same_search(cand, com, loads, 3, shortlist=15)
