"""Tool access: a screw in a pocket narrower than the tool, a module in the tool's way, FCL as a second opinion."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
import trimesh

from vacfix.access import (
    SGB10_MODULE,
    CollisionBackendMissing,
    ModuleGeometry,
    ToolSpec,
    candidate_filters,
    check_configuration,
    fcl_available,
    fcl_part_access,
    inside_by_parity,
    part_access,
    tool_access,
)
from vacfix.access.collide import check_backend
from vacfix.access.solids import TriangleSoup
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.errors import VacfixError
from vacfix.inputs.screws import Screw

DOWN = np.array([0.0, 0.0, -1.0])


def pocket_block(r_in: float, depth: float = 40.0, sections: int = 360) -> trimesh.Trimesh:
    """A floor plate with a ring wall around the origin: a round pocket of radius r_in, depth deep."""
    floor = trimesh.creation.box(extents=[120, 120, 5], transform=trimesh.transformations.translation_matrix([0, 0, 2.5]))
    ring = trimesh.creation.annulus(r_min=r_in, r_max=50.0, height=depth, sections=sections)
    ring.apply_translation([0, 0, 5 + depth / 2])
    return trimesh.util.concatenate([floor, ring])


def test_a_screw_in_a_pocket_narrower_than_the_tool_is_unreachable() -> None:
    """A Ø20 mm pocket 40 mm deep, the Ø30 mm tool: blocked 5 mm all round, first met at the pocket's rim."""
    part = TriangleSoup.of(pocket_block(10.0))
    screw = Screw("deep", np.array([0.0, 0.0, 5.0]), DOWN)
    (acc,) = part_access(part, [screw], ToolSpec())
    assert not acc.reachable and not acc.clear
    assert acc.clearance_mm == pytest.approx(-5.0, abs=0.01)
    assert acc.max_diameter_mm == pytest.approx(20.0, abs=0.01)
    assert acc.first_hit == "part"
    assert acc.first_hit_mm == pytest.approx(40.0)  # the ring's top face, 40 mm behind the screw point
    assert "cannot reach" in acc.message and "-5.0 mm" in acc.message and "Ø20.0" in acc.message
    d = acc.to_dict()
    assert d["reachable"] is False and d["clearance_mm"] == pytest.approx(-5.0, abs=0.01)


def test_a_wider_pocket_lets_the_tool_in() -> None:
    part = TriangleSoup.of(pocket_block(20.0))
    (acc,) = part_access(part, [Screw("wide", np.array([0.0, 0.0, 5.0]), DOWN)], ToolSpec())
    assert acc.reachable and acc.clear
    assert acc.clearance_mm == pytest.approx(5.0, abs=0.01)
    assert acc.first_hit == "" and math.isnan(acc.first_hit_mm)


def test_a_thin_bit_reaches_where_the_body_does_not() -> None:
    """Ø5 mm x 45 mm bit in front of the body: the body starts above the 40 mm pocket."""
    part = TriangleSoup.of(pocket_block(10.0))
    (acc,) = part_access(part, [Screw("deep", np.array([0.0, 0.0, 5.0]), DOWN)], ToolSpec(bit_length_mm=45.0, bit_diameter_mm=5.0))
    assert acc.reachable
    assert acc.clearance_mm == pytest.approx(10.0 - 2.5, abs=0.01)


def test_a_tool_inside_the_material_is_caught() -> None:
    block = trimesh.creation.box(extents=[100, 100, 100])
    screw = Screw("buried", np.array([0.0, 0.0, 0.0]), DOWN)
    tool = ToolSpec(length_mm=20.0)
    caster = VerticalRayCaster(block.vertices, block.faces)
    (plain,) = part_access(TriangleSoup.of(block), [screw], tool)
    assert plain.reachable  # no surface inside the tool's cylinder ...
    (acc,) = part_access(TriangleSoup.of(block), [screw], tool, inside=inside_by_parity(caster))
    assert acc.inside_part and not acc.reachable  # ... but it lies inside the material
    assert "inside the part" in acc.message


# --- modules in the tool's way ------------------------------------------------------------------


def plate() -> trimesh.Trimesh:
    return trimesh.creation.box(extents=[200, 120, 6], transform=trimesh.transformations.translation_matrix([100, 60, 23]))


UP_SCREW = Screw("under", np.array([100.0, 60.0, 20.0]), np.array([0.0, 0.0, 1.0]))
"""A screw on the underside, driven upwards: the tool comes from below, among the modules."""


def grid_points(step: float = 4.0) -> np.ndarray:
    xs, ys = np.meshgrid(np.arange(2.0, 200, step), np.arange(2.0, 120, step), indexing="ij")
    return np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 20.0)])


def test_modules_in_the_tool_path_of_a_reachable_screw_are_dropped() -> None:
    """The base is under the tool at every table height here (the tool reaches 150 mm down), so a
    candidate is dropped exactly when its base's footprint (grown by the clearance) meets the tool's."""
    pts = grid_points()
    acc = candidate_filters(pts, plate(), [UP_SCREW], SGB10_MODULE, tool=ToolSpec())
    assert acc.tools[0].reachable
    hx = SGB10_MODULE.base_half[0] + SGB10_MODULE.clearance_mm
    d = np.hypot(np.maximum(np.abs(pts[:, 0] - 100) - hx, 0), np.maximum(np.abs(pts[:, 1] - 60) - hx, 0))
    sure = np.abs(d - 15.0) > 0.1  # away from the polygonal cylinder's 0.12 % slack
    blocked = acc.reason == 5  # 'blocks_tool'
    assert np.array_equal(blocked[sure], (d < 15.0)[sure])
    assert blocked.sum() > 0
    assert "in the way of the tool of screw(s) under" in acc.why(int(np.flatnonzero(blocked)[0]))


def test_no_module_is_dropped_for_a_screw_the_tool_cannot_reach() -> None:
    """Under an underside screw a ring wall hangs, narrower than the tool: the screw is unreachable,
    and a module whose base would be in that tool's path stays a candidate."""
    ring = trimesh.creation.annulus(r_min=10.0, r_max=18.0, height=30.0, sections=128)
    ring.apply_translation([100.0, 60.0, 5.0])  # z from -10 to 20, under the plate
    walled = trimesh.util.concatenate([plate(), ring])
    pts = np.array([[135.0, 60.0, 20.0]])  # its base spans x 109-161 (grown: 108-162): under the tool's path
    open_acc = candidate_filters(pts, plate(), [UP_SCREW], SGB10_MODULE)
    assert open_acc.tools[0].reachable and open_acc.reason[0] == 5
    acc = candidate_filters(pts, walled, [UP_SCREW], SGB10_MODULE)
    assert not acc.tools[0].reachable
    assert acc.tools[0].clearance_mm == pytest.approx(-5.0, abs=0.01)
    assert acc.reason[0] == 0, acc.why(0)


@pytest.mark.parametrize("column", [{"column_radius_mm": 12.5}, {"column_radius_mm": None, "column_box_mm": (20.0, 30.0)}])
def test_filter_and_configuration_check_agree_on_which_modules_block(column) -> None:
    """Two code paths: the filter (the tool's mesh over the module's prisms) and the configuration
    check (the tube against the module's meshes) make the same call for every candidate."""
    module = ModuleGeometry(clearance_mm=0.0, **column)
    tool = ToolSpec(length_mm=60.0)  # short: whether the base is in the way depends on the table
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(40, 160, 150), rng.uniform(10, 110, 150), rng.uniform(15, 20, 150)])
    pts = pts[pts[:, 2] <= 20.0]
    acc = candidate_filters(pts, plate(), [UP_SCREW], module, tool=tool)
    agree = 0
    for i, p in enumerate(pts):
        check = check_configuration(p[None, :], float(acc.table_lo[i]), plate(), [UP_SCREW], module, tool=tool)
        hit = 1 in check.tools[0].blocking_modules
        if abs(check.tools[0].clearance_mm) < 0.1:
            continue  # on the boundary: the two meshes' polygons differ by 0.12 % of a radius
        assert hit == bool(acc.reason[i] == 5), acc.why(i)
        agree += 1
    assert agree > 100


def test_configuration_check_names_what_blocks_and_the_table() -> None:
    pts = np.array([[100.0, 60.0, 20.0], [30.0, 60.0, 20.0]])
    check = check_configuration(pts, 20.0 - 105.0, plate(), [UP_SCREW], SGB10_MODULE)
    (t,) = check.tools
    assert t.reachable and not t.clear
    assert t.blocking_modules == (1,)
    # coming in along its axis from below, the tool meets the table (its 1 mm top, 105 mm down) before the cup
    assert t.first_hit == "table" and t.first_hit_mm == pytest.approx(106.0, abs=1e-6)  # the 1 mm table top
    assert check.modules[0].blocks == ("under",) and check.modules[1].blocks == ()
    assert check.blocked_by_fixture == ("under",)
    # alone, the far module still leaves the tool to hit the table 105 mm down
    (alone,) = check_configuration(pts[1:], 20.0 - 105.0, plate(), [UP_SCREW], SGB10_MODULE).tools
    assert alone.first_hit == "table" and alone.first_hit_mm == pytest.approx(106.0, abs=1e-6)
    assert not alone.clear and alone.blocking_modules == ()
    short = tool_access(TriangleSoup.of(plate()), [UP_SCREW], ToolSpec(length_mm=60.0), points=pts[1:], table_z=-85.0, module=SGB10_MODULE)
    assert short[0].clear


# --- the FCL backend --------------------------------------------------------------------------


def test_missing_fcl_is_one_clear_message(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "fcl", None)  # import fcl now raises ImportError
    assert not fcl_available()
    with pytest.raises(CollisionBackendMissing, match=r"python-fcl, which is not installed.*pip install 'vacfix\[collision\]'"):
        check_backend("fcl")
    assert check_backend("exact") == "exact"
    with pytest.raises(VacfixError, match="unknown collision backend 'bullet': use one of exact, fcl"):
        check_backend("bullet")


@pytest.mark.skipif(not fcl_available(), reason="python-fcl not installed (the [collision] extra)")
def test_fcl_agrees_with_the_exact_backend_on_pockets() -> None:
    tool = ToolSpec()
    for r_in in (10.0, 14.0, 16.0, 25.0):
        mesh = pocket_block(r_in, sections=360)
        screws = [Screw("c", np.array([0.0, 0.0, 5.0]), DOWN), Screw("off", np.array([3.0, -2.0, 5.0]), DOWN)]
        exact = part_access(TriangleSoup.of(mesh), screws, tool)
        fcl = fcl_part_access(mesh.vertices, mesh.faces, screws, tool, tol=1e-4)
        for a, b in zip(exact, fcl):
            assert a.reachable == b.reachable
            assert a.clearance_mm == pytest.approx(b.clearance_mm, abs=2e-3)
            if not a.reachable:
                assert a.first_hit_mm == pytest.approx(b.first_hit_mm, abs=2e-3)


@pytest.mark.skipif(not fcl_available(), reason="python-fcl not installed (the [collision] extra)")
def test_fcl_agrees_with_the_exact_backend_on_the_example_with_tilted_tools(casing_part) -> None:
    """Random screws on and in the bundled casing, tools tilted up to 40 degrees: same verdicts,
    clearances within the bisection's tolerance."""
    rng = np.random.default_rng(11)
    lo, hi = casing_part.bounds
    screws = []
    for i in range(12):
        axis = rng.normal(size=3) * 0.35 + [0, 0, -1]
        axis /= np.linalg.norm(axis)
        screws.append(Screw(str(i), np.array([*rng.uniform(lo[:2] + 20, hi[:2] - 20), rng.uniform(40, 70)]), axis))
    mesh = casing_part.mesh
    tool = ToolSpec(diameter_mm=20.0, length_mm=80.0)
    exact = part_access(TriangleSoup.of(mesh), screws, tool)
    fcl = fcl_part_access(np.asarray(mesh.vertices), np.asarray(mesh.faces), screws, tool, tol=1e-4)
    both = 0
    for a, b in zip(exact, fcl):
        if math.isinf(a.clearance_mm) or a.clearance_mm > 90:
            assert math.isinf(b.clearance_mm) or b.clearance_mm > 89
            continue
        assert a.reachable == b.reachable
        assert a.clearance_mm == pytest.approx(b.clearance_mm, abs=2e-3)
        both += 1
    assert both >= 6
