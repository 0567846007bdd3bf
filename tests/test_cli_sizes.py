"""Memory estimates made before any work: the expected grid points, and refusals whose suggestion fits."""

from __future__ import annotations

import re

import pytest
import trimesh

from vacfix.cli.console import Console
from vacfix.cli.parser import UsageError
from vacfix.cli.sizes import check_sizes, expected_points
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


def test_a_fine_grid_that_fits_warns_that_it_is_long(casing_part, capsys):
    check_sizes(casing_part, Config(grid_mm=0.25), SGB10, Console(True), available=1 << 50)
    assert "Steps 1-3 will take minutes" in capsys.readouterr().err


def test_the_early_estimate_of_a_binary_stl_equals_the_posed_mesh(casing_part, tmp_path):
    import numpy as np

    from vacfix.cli.sizes import UNIT_SCALE, UP_ROWS, stl_expected_points
    from vacfix.examples import CASING_MESH
    from vacfix.inputs import mesh as mesh_module

    assert UNIT_SCALE == mesh_module.UNIT_SCALE
    for up, rows in UP_ROWS.items():
        np.testing.assert_array_equal(np.array(rows, float), mesh_module.UP_ROTATIONS[up])
    early = stl_expected_points(CASING_MESH, "mm", "+Z", None, 2.0)
    assert early == pytest.approx(expected_points(casing_part, 2.0), rel=1e-3)
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.03))
    box.export(tmp_path / "m.stl")
    posed = load_mesh(tmp_path / "m.stl", units="m", up="+Y", mass_kg=1.0)
    assert stl_expected_points(tmp_path / "m.stl", "m", "+Y", None, 2.0) == pytest.approx(expected_points(posed, 2.0), rel=1e-3)
    (tmp_path / "a.obj").write_text("v 0 0 0\n")
    assert stl_expected_points(tmp_path / "a.obj", "mm", "+Z", None, 2.0) is None
