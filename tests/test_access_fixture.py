"""Fixture collisions: a column through a low rim, overlapping bases, bases off the table or under the part."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
import trimesh

from factories import CUP, judge_of, random_scene, space_of
from vacfix.access import (
    SGB10_MODULE,
    AccessSettings,
    ModuleGeometry,
    Table,
    bases_overlap,
    bases_overlap_matrix,
    candidate_filters,
    module_clearances,
    node_bases_must_overlap,
)
from vacfix.access.solids import TriangleSoup
from vacfix.config import Config
from vacfix.inputs.mesh import load_mesh
from vacfix.inputs.screws import Screw
from vacfix.pipeline import plan
from vacfix.search import reference as ref
from vacfix.search.exact import search


def box_at(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))


def rimmed_plate(length: float = 160.0, width: float = 100.0, rim_depth: float = 20.0, rim_t: float = 3.0) -> trimesh.Trimesh:
    """An 8 mm plate (underside at z = 30) with a skirt rim_depth deep along its whole edge."""
    z0 = 30.0
    parts = [box_at([0, 0, z0], [length, width, z0 + 8]),
             box_at([0, 0, z0 - rim_depth], [length, rim_t, z0]), box_at([0, width - rim_t, z0 - rim_depth], [length, width, z0]),
             box_at([0, rim_t, z0 - rim_depth], [rim_t, width - rim_t, z0]),
             box_at([length - rim_t, rim_t, z0 - rim_depth], [length, width - rim_t, z0])]
    return trimesh.util.concatenate(parts)


# --- the column through a low rim -------------------------------------------------------------


def test_the_plan_avoids_a_column_through_a_low_rim() -> None:
    """Screws at the plate's two ends pull the collision-blind optimum out to the last sealable points,
    9 mm inside the 20 mm skirt: both columns (and cups) go through it. With the checks, the plan
    moves inside the skirt by the column's radius + clearance, and is proven optimal there."""
    part = load_mesh(rimmed_plate(), mass_kg=0.4, com=[80.0, 50.0, 34.0])
    screws = [Screw(str(i), np.array([x, 50.0, 38.0]), np.array([0, 0, -1.0])) for i, x in enumerate((6.0, 154.0, 80.0))]
    cfg = Config(grid_mm=4.0, time_limit_s=0, n_min=2, n_max=2)
    blind = plan(part, screws, config=cfg, access=AccessSettings(constrain=False))
    safe = plan(part, screws, config=cfg)
    assert blind.searches[2].proven and safe.searches[2].proven
    blind_check, safe_check = blind.chosen.access, safe.chosen.access
    assert blind_check is not None and safe_check is not None
    assert all(m.column_gap_mm < 0 for m in blind_check.modules)  # both columns through the rim
    assert blind_check.collides
    assert not safe_check.collides
    rim_inner = 3.0
    for m in safe_check.modules:
        x, y = m.xy
        d = min(x - rim_inner, 160 - rim_inner - x, y - rim_inner, 100 - rim_inner - y)
        assert d >= SGB10_MODULE.column_radius_mm + SGB10_MODULE.clearance_mm - 1e-9
    counts = safe.access.counts()
    assert counts["cup"] > 0 and counts["column"] > 0
    assert safe.searched == counts["kept"] < blind.searched
    # the price of a fixture that fits: the best press drops, but it is still the optimum among fitting ones
    assert safe.chosen.worst_threshold <= blind.chosen.worst_threshold + 1e-9


def test_column_and_cup_gaps_are_the_rim_depth_less_the_module() -> None:
    soup = TriangleSoup.of(rimmed_plate())
    pts = np.array([[9.0, 50.0, 30.0], [12.0, 50.0, 30.0], [20.0, 50.0, 30.0]])  # 6, 9 and 17 mm from the skirt
    cl = module_clearances(pts, soup, SGB10_MODULE, Table())
    m = SGB10_MODULE
    # skirt bottom at z = 10: the cup (radius 10) meets it at d = 6 and 9, the column (12.5 + 1) too; at 17 nothing
    assert cl.cup_gap[:2] == pytest.approx([10 - (30 - m.cup_compliance_mm)] * 2)
    assert cl.column_gap[:2] == pytest.approx([10 - (30 - m.cup_height_mm + m.clearance_mm)] * 2)
    assert cl.cup_gap[2] == pytest.approx(30 - (30 - m.cup_compliance_mm))  # only the plate's underside
    assert cl.column_gap[2] > 0


# --- bases that overlap -----------------------------------------------------------------------


def test_bases_in_adjacent_cells_can_overlap() -> None:
    """Cells of the paper are 42.4 mm; 50 mm bases 30 mm apart in adjacent cells overlap."""
    side = Config().cell_side_mm
    a, b = np.array([side - 15.0, 10.0]), np.array([side + 15.0, 10.0])
    assert np.floor(a[0] / side) != np.floor(b[0] / side)  # different cells
    assert bases_overlap(a, b, SGB10_MODULE)
    assert not bases_overlap(a, b + [20.0, 0.0], SGB10_MODULE)  # 50 mm apart: touching, fine
    assert not bases_overlap(a, a + [10.0, 50.0], SGB10_MODULE)
    wide = ModuleGeometry(base_box_mm=(50, 50, 30), base_gap_mm=5.0)
    assert bases_overlap(a, b + [20.0, 0.0], wide)


@pytest.mark.parametrize("seed", range(10))
def test_search_with_bases_equals_brute_force_filtered_by_bases_overlap(seed: int) -> None:
    """The search's base rule (``SearchSpace.base_side``) is ``bases_overlap``: brute force over
    configurations filtered by it finds the same optimum."""
    case = random_scene(500 + seed, n_candidates=12, n_screws=2)
    s = case.scene
    module = SGB10_MODULE

    def score(combo):
        return min(ref.compliance_thresholds(s, combo, CUP.radius, CUP.f_max, CUP.mu, CUP.k_normal, CUP.k_tangential, 1.0, 1.0))

    def admissible(combo):
        idx = list(combo)
        if np.ptp(s.points[idx, 2]) > case.stroke or len({int(case.cells[i]) for i in idx}) < len(idx):
            return False
        return not any(bases_overlap(s.points[i, :2], s.points[j, :2], module) for i, j in combinations(idx, 2))

    best, thr, _ = ref.brute_force(s, 3, score, CUP.radius, admissible)
    res = search(space_of(case, spacing="cells", base_side=module.base_pitch[0]), judge_of(case, "compliance"), 3)
    assert res.proven
    assert (res.config is None and best is None) or tuple(res.config) == best


def test_some_blind_optimum_has_overlapping_bases_in_different_cells() -> None:
    """Not a vacuous rule: among these scenes the paper's cells rule alone picks overlapping bases."""
    overlapping = 0
    for seed in range(500, 510):
        case = random_scene(seed, n_candidates=12, n_screws=2)
        res = search(space_of(case, spacing="cells"), judge_of(case, "compliance"), 3)
        if res.config is None:
            continue
        xy = case.scene.points[res.config, :2]
        if bases_overlap_matrix(xy, SGB10_MODULE).any():
            assert len({int(case.cells[i]) for i in res.config}) == 3
            overlapping += 1
    assert overlapping >= 1


def test_node_rule_is_exactly_all_pairs_overlap() -> None:
    """For two XY boxes: the node rule says 'every pair overlaps' iff the farthest corners do."""
    rng = np.random.default_rng(3)
    module = SGB10_MODULE
    for _ in range(400):
        lo = rng.uniform(-60, 60, (2, 2))
        box_a = np.r_[lo[0], lo[0] + rng.uniform(0, 30, 2)]
        box_b = np.r_[lo[1], lo[1] + rng.uniform(0, 30, 2)]
        corners_a = np.array([[x, y] for x in box_a[[0, 2]] for y in box_a[[1, 3]]])
        corners_b = np.array([[x, y] for x in box_b[[0, 2]] for y in box_b[[1, 3]]])
        pairs = [bases_overlap(p, q, module) for p in corners_a for q in corners_b]
        assert node_bases_must_overlap(box_a, box_b, module) == all(pairs)
        if all(pairs):  # then so does every pair of inner points
            p = box_a[:2] + rng.uniform(0, 1, 2) * (box_a[2:] - box_a[:2])
            q = box_b[:2] + rng.uniform(0, 1, 2) * (box_b[2:] - box_b[:2])
            assert bases_overlap(p, q, module)


# --- the table ----------------------------------------------------------------------------------


def flat_plate() -> trimesh.Trimesh:
    return box_at([0, 0, 20], [200, 120, 26])


def test_bases_off_the_table_are_dropped() -> None:
    xs, ys = np.meshgrid(np.arange(5.0, 200, 10), np.arange(5.0, 120, 10), indexing="ij")
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 20.0)])
    table = Table(0.0, -50.0, 150.0, 100.0)
    acc = candidate_filters(pts, flat_plate(), [], SGB10_MODULE, table)
    off = (pts[:, 0] - 25 < 0) | (pts[:, 0] + 25 > 150) | (pts[:, 1] + 25 > 100)
    assert np.array_equal(acc.reason == 3, off)  # 'off_table'
    assert acc.counts()["off_table"] == int(off.sum())
    i = int(np.flatnonzero(off)[0])
    assert "the base hangs off the table" in acc.why(i)


@pytest.mark.parametrize(("depth", "dropped"), [(60.0, False), (110.0, True)])
def test_a_deep_skirt_over_the_base_caps_the_table(depth: float, dropped: bool) -> None:
    """A skirt 20 mm from the contact (clear of the column, over the base): the table must go lower;
    60 mm deep it can (the interval narrows), 110 mm deep not even at full stroke."""
    plate = box_at([0, 0, 100], [100, 100, 106])
    skirt = box_at([68, 0, 100 - depth], [71, 100, 100])
    pts = np.array([[48.0, 50.0, 100.0]])
    acc = candidate_filters(pts, trimesh.util.concatenate([plate, skirt]), [], SGB10_MODULE)
    m = SGB10_MODULE
    cap = 100 - depth - m.base_height - m.clearance_mm
    assert acc.table_hi[0] == pytest.approx(min(100 - m.zero_height_mm, cap))
    assert acc.table_lo[0] == pytest.approx(100 - m.zero_height_mm - m.stroke_mm)
    assert bool(acc.reason[0] == 4) == dropped  # 'no_table_height'
    assert bool(acc.capped[0]) == (not dropped)  # kept, but the search's z-spread rule alone does not see the cap
    assert acc.clearances.column_gap[0] > 0


def test_filters_move_with_the_part() -> None:
    """Translating the part, the candidates and the table moves nothing in the answer."""
    mesh = rimmed_plate()
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0, 160, 80), rng.uniform(0, 100, 80), np.full(80, 30.0)])
    shift = np.array([123.4, -56.7, 8.9])
    moved = mesh.copy()
    moved.apply_translation(shift)
    a = candidate_filters(pts, mesh, [], SGB10_MODULE, Table(-10, -10, 170, 110))
    b = candidate_filters(pts + shift, moved, [], SGB10_MODULE, Table(-10 + shift[0], -10 + shift[1], 170 + shift[0], 110 + shift[1]))
    assert np.array_equal(a.reason, b.reason)
    assert np.allclose(a.clearances.column_gap, b.clearances.column_gap)
    assert np.allclose(a.table_hi + shift[2], b.table_hi)
