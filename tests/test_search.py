"""The search returns the exhaustive optimum; cells, spacing and the hull test."""

from __future__ import annotations

import numpy as np
import pytest

from vacfix.inputs.screws import Screw
from vacfix.models.point import build_loads
from vacfix.search.constraints import (
    brute_force_configurations,
    cell_of,
    compatible_pairs,
    count_configurations,
    hull_margin,
    iter_configurations,
)
from vacfix.search.legacy import Candidates, brute_force_best, search_best


def random_candidates(seed: int, c: int = 12):
    rng = np.random.default_rng(seed)
    xy = rng.uniform([0, 0], [160, 100], (c, 2))
    pts = np.column_stack([xy, rng.uniform(0, 8, c)])
    nrm = np.column_stack([rng.normal(0, 0.15, (c, 2)), np.ones(c)])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    cells = cell_of(xy, np.zeros(2), 60 / np.sqrt(2))
    com = np.array([rng.uniform(60, 100), rng.uniform(35, 65), 25.0])
    screws = [
        Screw(id=str(k), position=np.array([*rng.uniform([10, 10], [150, 90]), 50.0]), axis=np.array([0, 0, -1.0]))
        for k in range(3)
    ]
    return Candidates(pts, nrm, cells, np.arange(c)), com, build_loads(float(rng.uniform(0.3, 1.5)), com, screws)


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("n", [2, 3])
def test_search_equals_brute_force(seed, n):
    cand, com, loads = random_candidates(seed)
    res = search_best(cand, n, com, loads, 8.7, 5.7, 18.0)
    best, key = brute_force_best(cand, n, com, loads, 8.7, 5.7, 18.0)
    if best is None:
        assert res.config is None
        return
    np.testing.assert_array_equal(res.config, best)
    # The compiled evaluator solves the same normal equations in another order: equal to rounding.
    assert res.holds_all == key[0]
    assert res.worst_threshold == pytest.approx(key[1], rel=1e-9)
    assert res.margin == pytest.approx(key[2], rel=1e-12)
    numpy_res = search_best(cand, n, com, loads, 8.7, 5.7, 18.0, compiled=False)
    assert (numpy_res.holds_all, numpy_res.worst_threshold, numpy_res.margin) == key


@pytest.mark.parametrize("seed", range(5))
def test_search_equals_brute_force_with_distance_spacing_and_four(seed):
    cand, com, loads = random_candidates(100 + seed, c=10)
    for n in (3, 4):
        res = search_best(cand, n, com, loads, 8.7, 5.7, 18.0, spacing="distance", footprint=40.0)
        best, key = brute_force_best(cand, n, com, loads, 8.7, 5.7, 18.0, spacing="distance", footprint=40.0)
        if best is None:
            assert res.config is None
        else:
            np.testing.assert_array_equal(res.config, best)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_enumeration_matches_itertools(n):
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 200, (14, 2))
    ok = compatible_pairs(xy, cell_of(xy, np.zeros(2), 42.43), "cells", 60.0)
    fast = np.concatenate(list(iter_configurations(ok, n, chunk=7)))
    slow = brute_force_configurations(ok, n)
    np.testing.assert_array_equal(fast, slow)
    assert count_configurations(ok, n) == len(slow)


def test_cells_have_the_paper_side():
    # d = 60 mm diagonal: side 42.43 mm, anchored at the bounding-box minimum.
    xy = np.array([[0.0, 0.0], [42.0, 0.0], [42.5, 0.0], [0.0, 84.9]])
    cells = cell_of(xy, np.zeros(2), 60 / np.sqrt(2))
    assert cells.tolist() == [[0, 0], [0, 0], [1, 0], [0, 2]]


def test_hull_margin_disks_and_offsets():
    com = np.array([0.0, 0.0])
    # Two contacts 100 mm apart on the x axis: a stadium of radius r.
    two = np.array([[[-50.0, 0.0], [50.0, 0.0]]])
    assert hull_margin(com, two, 8.7)[0] == pytest.approx(8.7)
    assert hull_margin(np.array([0.0, 10.0]), two, 8.7)[0] == pytest.approx(-1.3)
    # Past the end: the disk hull is round, the paper's band is not.
    end = np.array([55.0, 0.0])
    assert hull_margin(end, two, 8.7)[0] == pytest.approx(3.7)
    assert hull_margin(end, two, 8.7, "offsets")[0] == pytest.approx(-5.0)
    # A triangle containing the COM: inradius-like distance plus r.
    tri = np.array([[[-30.0, -30.0], [30.0, -30.0], [0.0, 30.0]]])
    d_edge = 30.0  # to the bottom edge
    side = abs(30 * 30 - 60 * 30) / np.hypot(30, 60)  # distance from the COM to a slanted edge
    assert hull_margin(com, tri, 8.7)[0] == pytest.approx(8.7 + min(d_edge, side))
    # A triangle far from the COM fails.
    far = tri + 200
    assert hull_margin(com, far, 8.7)[0] < 0


def test_too_few_cells_is_said_plainly():
    from conftest import box_at
    from vacfix.plan import plan

    box = box_at([0, 0, 0], [90, 45, 20])  # spans three 42.4 mm cells in x, two in y... but only a strip is sealable
    screws = [Screw(id="0", position=np.array([45.0, 22.5, 20.0]), axis=np.array([0, 0, -1.0]))]
    from vacfix.config import Config

    result = plan(box, screws, mass_kg=0.2, config=Config(n_min=2, n_max=4, cell_diagonal_mm=120.0))
    assert result.by_n[4] is None
    assert any("cell" in w and "4-module" in w for w in result.warnings)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_cell_count_formula_matches_enumeration(n):
    from vacfix.search.legacy import elementary_symmetric

    rng = np.random.default_rng(10 + n)
    xy = rng.uniform(0, 200, (30, 2))
    cells = cell_of(xy, np.zeros(2), 42.43)
    ok = compatible_pairs(xy, cells, "cells", 60.0)
    _, per_cell = np.unique(cells, axis=0, return_counts=True)
    assert elementary_symmetric(per_cell, n) == count_configurations(ok, n) == len(brute_force_configurations(ok, n))


def test_parallel_scan_equals_serial(monkeypatch):
    import vacfix.search.legacy as search

    cand, com, loads = random_candidates(7, c=60)
    monkeypatch.setattr(search, "PARALLEL_MIN_CONFIGURATIONS", 1)
    monkeypatch.setenv("VACFIX_WORKERS", "2")
    par = search_best(cand, 3, com, loads, 8.7, 5.7, 18.0, shortlist=7, compiled=False)
    monkeypatch.setenv("VACFIX_WORKERS", "1")
    ser = search_best(cand, 3, com, loads, 8.7, 5.7, 18.0, shortlist=7, compiled=False)
    np.testing.assert_array_equal(par.config, ser.config)
    assert (par.n_hull, par.n_hold_all, par.worst_threshold, par.margin) == (ser.n_hull, ser.n_hold_all, ser.worst_threshold, ser.margin)
    np.testing.assert_array_equal(par.shortlist, ser.shortlist)
