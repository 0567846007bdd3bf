"""Scan conversion of the vertical rays: every hit of an exhaustive test, and a large face costs its rays only.

The oracles here do not scan: exact integer arithmetic for closed triangles,
every (face, ray) pair put through the edge test, and the same surface cut
into many small triangles.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from vacfix.candidates import find_candidates
from vacfix.candidates.filters.seal import seal_ring_offsets
from vacfix.candidates.raycast import GridSpec, Hits, VerticalRayCaster
from vacfix.inputs.mesh import load_mesh


def exhaustive(caster: VerticalRayCaster, xy: np.ndarray) -> Hits:
    """Every (face, ray) pair through the closed edge test: no scan, no candidates."""
    f = np.repeat(np.arange(caster.n_faces), xy.shape[0])
    ray = np.tile(np.arange(xy.shape[0]), caster.n_faces)
    return caster._finish([caster._collect(f, ray, xy[ray, 0], xy[ray, 1])])


def assert_same_hits(a: Hits, b: Hits) -> None:
    for name in ("ray", "z", "face", "facing_down"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def plate(extents=(200.0, 150.0, 5.0)) -> trimesh.Trimesh:
    """A 12-triangle box standing on z = 0 at the origin corner: two triangles per face."""
    e = np.asarray(extents)
    return trimesh.creation.box(extents=e, transform=trimesh.transformations.translation_matrix(e / 2))


def subdivided(mesh: trimesh.Trimesh, levels: int) -> trimesh.Trimesh:
    v, f = mesh.vertices, mesh.faces
    for _ in range(levels):
        v, f = trimesh.remesh.subdivide(v, f)
    return trimesh.Trimesh(v, f, process=False)


def pairs_tested(caster: VerticalRayCaster, run) -> int:
    """How many (face, ray) pairs the edge test sees while ``run()`` casts."""
    seen = [0]
    test = caster._test

    def counting(f, px, py):
        seen[0] += f.shape[0]
        return test(f, px, py)

    caster._test = counting  # type: ignore[method-assign]
    try:
        run()
    finally:
        del caster._test
    return seen[0]


# --- exact oracle: integer triangles, grid points on their edges and corners ----------


def inside_closed(tri: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """(T, P) exact closed point-in-triangle for integer coordinates (Python ints, no rounding)."""
    out = np.zeros((len(tri), len(xy)), dtype=bool)
    for t, ((ax, ay), (bx, by), (cx, cy)) in enumerate(tri.astype(int).tolist()):
        area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        for p, (x, y) in enumerate(xy.astype(int).tolist()):
            e = [(bx - ax) * (y - ay) - (by - ay) * (x - ax), (cx - bx) * (y - by) - (cy - by) * (x - bx),
                 (ax - cx) * (y - cy) - (ay - cy) * (x - cx)]
            out[t, p] = all(v >= 0 for v in e) if area > 0 else all(v <= 0 for v in e)
    return out


@given(st.lists(st.lists(st.integers(-12, 12), min_size=6, max_size=6), min_size=1, max_size=12))
def test_integer_triangles_hit_exactly_the_closed_footprint(corners):
    tri = np.array(corners, dtype=float).reshape(-1, 3, 2)
    area = (tri[:, 1, 0] - tri[:, 0, 0]) * (tri[:, 2, 1] - tri[:, 0, 1]) - (tri[:, 1, 1] - tri[:, 0, 1]) * (tri[:, 2, 0] - tri[:, 0, 0])
    tri = tri[area != 0]
    if len(tri) == 0:
        return
    # Each triangle at its own height, so no two hits merge: hits are (ray, face) pairs.
    z = np.repeat(np.arange(len(tri), dtype=float), 3)[:, None]
    vertices = np.column_stack([tri.reshape(-1, 2), z])
    caster = VerticalRayCaster(vertices, np.arange(len(vertices)).reshape(-1, 3))
    grid = GridSpec(-13.0, -13.0, 1.0, 27, 27)
    xy = grid.ray_xy(np.arange(grid.n_rays))
    expected = inside_closed(tri, xy)  # (T, P)
    for hits in (caster.cast_grid(grid), caster.cast_points(xy)):
        got = np.zeros_like(expected)
        got[hits.face, hits.ray] = True
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(hits.z, hits.face.astype(float))


def test_large_fan_on_grid_vertices_counts_each_ray_once():
    # A 100 x 100 square cut into a fan of 8 large triangles about its centre: every
    # vertex is a grid point and the diagonals pass through grid points all along.
    ring = np.array([[0, 0], [50, 0], [100, 0], [100, 50], [100, 100], [50, 100], [0, 100], [0, 50]], float)
    v = np.vstack([[[50.0, 50.0, 3.0]], np.column_stack([ring, np.full(8, 3.0)])])
    f = np.array([[0, 1 + k, 1 + (k + 1) % 8] for k in range(8)])
    for step in (1.0, 2.0, 5.0, 12.5):
        caster = VerticalRayCaster(v, f)
        grid = GridSpec.over_bounds(np.array([-10.0, -10.0]), np.array([110.0, 110.0]), step)
        xy = grid.ray_xy(np.arange(grid.n_rays))
        inside = np.all((xy >= 0) & (xy <= 100), axis=1)
        for hits in (caster.cast_grid(grid), caster.cast_points(xy)):
            np.testing.assert_array_equal(np.bincount(hits.ray, minlength=grid.n_rays), inside)
            np.testing.assert_array_equal(hits.z, 3.0)


# --- exhaustive oracle: float triangles of every shape ----------------------------------


@st.composite
def soups(draw):
    """Triangles from tiny to larger than the grid, slivers and needles included."""
    n = draw(st.integers(1, 8))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    size = 10.0 ** rng.uniform(-2, 1.5, n)
    centre = rng.uniform(-20, 20, (n, 1, 2))
    tri = centre + size[:, None, None] * rng.normal(size=(n, 3, 2))
    squash = draw(st.sampled_from([1.0, 1e-3, 1e-7]))  # fat, sliver, needle
    tri[:, 2] = tri[:, 0] + squash * (tri[:, 2] - tri[:, 0]) + (1 - squash) * (tri[:, 1] - tri[:, 0]) * rng.uniform(0, 1, (n, 1))
    if draw(st.booleans()):
        tri = np.round(tri * 2) / 2  # corners on a half-millimetre lattice: on grid lines
    z = rng.uniform(-5, 5, (n, 3, 1))
    return np.concatenate([tri, z], axis=2).reshape(-1, 3)


@given(soups(), st.sampled_from([0.5, 1.0, 0.7, 2.0]), st.integers(0, 3))
def test_grid_scan_equals_every_pair_tested(vertices, step, shift):
    faces = np.arange(len(vertices)).reshape(-1, 3)
    caster = VerticalRayCaster(vertices, faces)
    lo = np.floor(vertices[:, :2].min(axis=0)) - 0.5 * shift
    grid = GridSpec.over_bounds(lo, vertices[:, :2].max(axis=0) + 1.0, step)
    assert_same_hits(caster.cast_grid(grid), exhaustive(caster, grid.ray_xy(np.arange(grid.n_rays))))


@given(soups(), st.integers(0, 2**32 - 1))
def test_point_rays_equal_every_pair_tested(vertices, seed):
    faces = np.arange(len(vertices)).reshape(-1, 3)
    caster = VerticalRayCaster(vertices, faces)
    rng = np.random.default_rng(seed)
    lo, hi = vertices[:, :2].min(axis=0) - 1, vertices[:, :2].max(axis=0) + 1
    xy = np.vstack([rng.uniform(lo, hi, (300, 2)), np.round(vertices[:, :2] * 2) / 2, vertices[:, :2]])
    assert_same_hits(caster.cast_points(xy), exhaustive(caster, xy))
    reference = exhaustive(caster, xy)
    # The lowest hit of every ray (faces are taken lowest first and pruned): exactly the minimum.
    lowest_all = np.full(len(xy), np.inf)
    np.minimum.at(lowest_all, reference.ray, reference.z)
    np.testing.assert_array_equal(caster.first_hit_z(xy), lowest_all)
    z_max = rng.uniform(-6, 6, len(xy))
    first = caster.first_hit_z(xy, z_max)
    below = reference.z <= z_max[reference.ray]
    lowest = np.full(len(xy), np.inf)
    np.minimum.at(lowest, reference.ray[below], reference.z[below])
    # A ray whose lowest hit is below its z_max reports exactly that hit.
    sure = np.isfinite(lowest)
    np.testing.assert_array_equal(first[sure], lowest[sure])
    assert np.all(~np.isfinite(first[~sure]) | (first[~sure] > z_max[~sure]))


# --- a large face costs what it covers -----------------------------------------------


def test_large_triangle_costs_its_covered_rays():
    # One 200 mm diagonal triangle: its bounding box holds twice the rays it covers.
    v = np.array([[0.0, 0, 1], [200, 0, 1], [200, 150, 1]])
    caster = VerticalRayCaster(v, np.array([[0, 1, 2]]))
    grid = GridSpec.over_bounds(np.zeros(2), np.array([200.0, 150.0]), 0.5)
    hits = caster.cast_grid(grid)
    tested = pairs_tested(caster, lambda: caster.cast_grid(grid))
    assert len(hits) > 50_000
    assert tested <= len(hits) + 2 * 301  # at most a boundary point per row end
    # Arbitrary rays (a dense ring pattern under the face): also about what it covers.
    centres = grid.ray_xy(np.arange(0, grid.n_rays, 97))
    xy = (centres[:, None, :] + seal_ring_offsets(8.7, 60)[None]).reshape(-1, 2)
    ring_hits = caster.cast_points(xy)
    tested = pairs_tested(caster, lambda: caster.cast_points(xy))
    assert tested <= 1.2 * len(ring_hits) + 2_000


def plate_with_fine_patch() -> trimesh.Trimesh:
    """The 12-triangle plate with a patch of 12,288 small (0.3 mm) triangles on top, as CAD
    exporters write a flat underside next to fine detail: the typical face is tiny, a few are huge."""
    top = subdivided(trimesh.creation.box(extents=(10, 10, 0.1)), 5)
    top.apply_translation([100, 75, 5.1])
    return trimesh.util.concatenate([plate(), top])


def test_big_faces_among_tiny_ones_cost_their_rays():
    mesh = plate_with_fine_patch()
    caster = VerticalRayCaster(mesh.vertices, mesh.faces)
    xy = np.random.default_rng(3).uniform([0, 0], [200, 150], (20_000, 2))
    hits = caster.cast_points(xy)
    tested = pairs_tested(caster, lambda: caster.cast_points(xy))
    assert tested <= 1.5 * len(hits) + 20_000
    some = np.r_[0:200, np.flatnonzero(np.all(np.abs(xy - [100, 75]) < 6, axis=1))]
    assert_same_hits(caster.cast_points(xy[some]), exhaustive(caster, xy[some]))


def test_memory_does_not_scale_with_face_area():
    # A bucket grid sized by the tiny faces put each plate face into ~10^6 buckets
    # (hundreds of MB here); rays sorted into strips need O(faces + rays).
    mesh = plate_with_fine_patch()
    rng = np.random.default_rng(4)
    centres = rng.uniform([0, 0], [200, 150], (2_000, 2))
    xy = (centres[:, None, :] + seal_ring_offsets(8.7, 60)[None]).reshape(-1, 2)  # 120,000 rays
    tracemalloc.start()
    try:
        caster = VerticalRayCaster(mesh.vertices, mesh.faces)
        base = tracemalloc.get_traced_memory()[0]
        z = caster.first_hit_z(xy, np.full(len(xy), 1.0))
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    inside = np.all((xy >= 0) & (xy <= [200, 150]), axis=1)
    np.testing.assert_array_equal(z, np.where(inside, 0.0, np.inf))
    assert peak < 64 * 2**20, f"{peak / 2**20:.0f} MB"


# --- the same surface in large and in small triangles ---------------------------------


@pytest.mark.parametrize("step", [2.0, 0.7])
def test_box_of_12_triangles_equals_its_subdivision(step):
    big, small = plate(), subdivided(plate(), 4)  # 12 and 3,072 triangles
    a, b = (VerticalRayCaster(m.vertices, m.faces) for m in (big, small))
    grid = GridSpec.over_bounds(np.zeros(2), np.array([200.0, 150.0]), step)
    ha, hb = a.cast_grid(grid), b.cast_grid(grid)
    # One hit per surface crossed, at the same heights: the plane's height is
    # interpolated from edge functions that differ between the two, so to an ulp.
    np.testing.assert_array_equal(ha.ray, hb.ray)
    np.testing.assert_array_equal(ha.facing_down, hb.facing_down)
    np.testing.assert_allclose(ha.z, hb.z, atol=1e-12)
    np.testing.assert_allclose(ha.z, np.where(ha.facing_down, 0.0, 5.0), atol=1e-12)
    assert set(np.unique(np.bincount(ha.ray))) == {2}
    rng = np.random.default_rng(0)
    centres = rng.uniform([-5, -5], [205, 155], (400, 2))
    xy = (centres[:, None, :] + seal_ring_offsets(8.7, 60)[None]).reshape(-1, 2)
    pa, pb = a.cast_points(xy), b.cast_points(xy)
    np.testing.assert_array_equal(pa.ray, pb.ray)
    np.testing.assert_array_equal(pa.facing_down, pb.facing_down)
    np.testing.assert_allclose(pa.z, pb.z, atol=1e-12)
    z_max = np.repeat(rng.uniform(-1, 6, len(centres)), 60)
    np.testing.assert_allclose(a.first_hit_z(xy, z_max), b.first_hit_z(xy, z_max), atol=1e-12)


def test_tilted_plane_in_large_and_small_triangles():
    # A ramp z = 0.1 x + 0.05 y: the heights agree to rounding, the hit counts exactly.
    big = trimesh.Trimesh([[0, 0, 0], [100, 0, 10], [100, 60, 13], [0, 60, 3]], [[0, 1, 2], [0, 2, 3]], process=False)
    small = subdivided(big, 5)
    a, b = (VerticalRayCaster(m.vertices, m.faces) for m in (big, small))
    grid = GridSpec.over_bounds(np.zeros(2), np.array([100.0, 60.0]), 1.0)
    ha, hb = a.cast_grid(grid), b.cast_grid(grid)
    np.testing.assert_array_equal(ha.ray, hb.ray)
    assert len(ha) == grid.n_rays
    xy = grid.ray_xy(ha.ray)
    np.testing.assert_allclose(ha.z, 0.1 * xy[:, 0] + 0.05 * xy[:, 1], atol=1e-9)
    np.testing.assert_allclose(hb.z, ha.z, atol=1e-9)


def test_stage_counts_of_a_box_do_not_depend_on_its_triangles():
    big = load_mesh(plate(), mass_kg=0.2)
    small = load_mesh(subdivided(plate(), 5), mass_kg=0.2)  # 12,288 triangles
    rb, rs = find_candidates(big), find_candidates(small)
    assert rb.counts() == rs.counts()
    assert rb.counts()["P4"] > 0
    np.testing.assert_array_equal(rb.points, rs.points)
    np.testing.assert_array_equal(rb.dropped_at, rs.dropped_at)
    np.testing.assert_array_equal(rb.seal_ratio, rs.seal_ratio)
