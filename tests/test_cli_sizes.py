"""Memory estimates made before any work: the expected grid points, and refusals whose suggestion fits."""

from __future__ import annotations

import re

import pytest
import trimesh

from vacfix.cli.console import Console
from vacfix.cli.parser import UsageError
from vacfix.cli.sizes import check_budget, check_sizes, expected_points
from vacfix.config import Config
from vacfix.inputs.cups import SGB10
from vacfix.inputs.mesh import load_mesh

GB = 1 << 30


@pytest.fixture(scope="module")
def box():
    return load_mesh(trimesh.creation.box(extents=(100.0, 60.0, 30.0)), mass_kg=0.5)


@pytest.mark.parametrize("grid", [2.0, 1.0])
def test_expected_points_match_the_ray_grid(box, casing_part, grid):
    from vacfix.candidates import find_candidates

    for part in (box, casing_part):
        cfg = Config(grid_mm=grid)
        actual = find_candidates(part, cfg, SGB10).counts()["P0"]
        assert 0.8 < expected_points(part, grid) / actual < 1.25, (expected_points(part, grid), actual)


def test_a_grid_that_does_not_fit_is_refused_with_a_grid_that_does(casing_part):
    cfg = Config(grid_mm=0.05)
    with pytest.raises(UsageError, match=r"--grid 0.05 mm over this part gives about [\d,]+ surface points") as info:
        check_sizes(casing_part, cfg, SGB10, Console(True), available=16 * GB)
    suggested = float(re.search(r"use --grid ([\d.e+-]+) or coarser", str(info.value)).group(1))
    check_sizes(casing_part, Config(grid_mm=suggested * 1.01), SGB10, Console(True), available=16 * GB)
    check_sizes(casing_part, Config(), SGB10, Console(True), available=2 * GB)  # the paper's settings fit in 2 GB


def test_seal_rays_that_do_not_fit_are_refused_with_a_count_that_does(casing_part):
    cfg = Config(seal_rays=10_000)
    with pytest.raises(UsageError, match=r"--seal-rays 10000 on about [\d,]+ points needs about") as info:
        check_sizes(casing_part, cfg, SGB10, Console(True), available=8 * GB)
    rays = int(re.search(r"use --seal-rays (\d+) or fewer", str(info.value)).group(1))
    check_sizes(casing_part, Config(seal_rays=rays), SGB10, Console(True), available=8 * GB)


def test_a_budget_the_numpy_scan_cannot_hold_is_refused():
    cfg = Config(n_max=4)
    with pytest.raises(UsageError, match=r"--search-budget 1,000,000,000 lets the 4-module scan hold") as info:
        check_budget(cfg, 1_000_000_000, available=8 * GB)
    ok = int(re.search(r"use --search-budget ([\d,]+) or less", str(info.value)).group(1).replace(",", ""))
    check_budget(cfg, ok, available=8 * GB)
    check_budget(Config(), 1_000_000_000, available=8 * GB)  # the compiled 2/3-module search holds no list


def test_a_fine_grid_that_fits_warns_that_it_is_long(casing_part, capsys):
    check_sizes(casing_part, Config(grid_mm=0.25), SGB10, Console(True), available=1 << 50)
    assert "Steps 1-3 will take minutes" in capsys.readouterr().err
