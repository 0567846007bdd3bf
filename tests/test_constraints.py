"""Step 4's geometry: the paper's cells, the pairwise spacing rules, the configuration counts,
and the COM margin of the support region (the search's compiled ``margin_of``)."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from vacfix.search.constraints import (
    DISKS,
    OFFSETS,
    cell_of,
    compatible_pairs,
    count_configurations,
    iter_configurations,
    margin_of,
)


def _brute(ok: np.ndarray, n: int) -> list[tuple[int, ...]]:
    return [c for c in combinations(range(ok.shape[0]), n) if all(ok[a, b] for a, b in combinations(c, 2))]


@pytest.mark.parametrize("n", [2, 3, 4])
def test_enumeration_and_count_match_itertools(n):
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 200, (14, 2))
    ok = compatible_pairs(xy, cell_of(xy, np.zeros(2), 42.43), "cells", 60.0)
    fast = np.concatenate(list(iter_configurations(ok, n, chunk=7)))
    slow = _brute(ok, n)
    assert [tuple(r) for r in fast] == slow
    assert count_configurations(ok, n) == len(slow)


def test_distance_spacing_is_the_footprint():
    xy = np.array([[0.0, 0.0], [59.9, 0.0], [60.0, 0.0], [0.0, 61.0]])
    ok = compatible_pairs(xy, cell_of(xy, np.zeros(2), 42.43), "distance", 60.0)
    assert not ok[0, 1] and ok[0, 2] and ok[0, 3] and not ok[0, 0]


def test_cells_have_the_paper_side():
    # d = 60 mm diagonal: side 42.43 mm, anchored at the bounding-box minimum.
    xy = np.array([[0.0, 0.0], [42.0, 0.0], [42.5, 0.0], [0.0, 84.9]])
    cells = cell_of(xy, np.zeros(2), 60 / np.sqrt(2))
    assert cells.tolist() == [[0, 0], [0, 0], [1, 0], [0, 2]]


def test_margin_of_disks_and_offsets():
    com = np.array([0.0, 0.0])
    # Two contacts 100 mm apart on the x axis: a stadium of radius r.
    two = np.array([[-50.0, 0.0], [50.0, 0.0]])
    assert margin_of(com, two, 8.7, DISKS) == pytest.approx(8.7)
    assert margin_of(np.array([0.0, 10.0]), two, 8.7, DISKS) == pytest.approx(-1.3)
    # Past the end: the disk hull is round, the paper's band of +-r points is not.
    end = np.array([55.0, 0.0])
    assert margin_of(end, two, 8.7, DISKS) == pytest.approx(3.7)
    assert margin_of(end, two, 8.7, OFFSETS) < 0
    # A triangle containing the COM: r + the distance to the nearest edge.
    tri = np.array([[-30.0, -30.0], [30.0, -30.0], [0.0, 30.0]])
    side = abs(30 * 30 - 60 * 30) / np.hypot(30, 60)  # distance from the COM to a slanted edge
    assert margin_of(com, tri, 8.7, DISKS) == pytest.approx(8.7 + min(30.0, side))
    # A triangle far from the COM: negative, by the distance to it less r.
    far = tri + 200
    assert margin_of(com, far, 8.7, DISKS) < -200
