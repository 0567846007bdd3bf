"""Exact vertical rays: hit counts against independent counts, tie rule, batching."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from conftest import box_at, hollow_box_with_wall
from vacfix.candidates.raycast import GridSpec, VerticalRayCaster


def grid_counts(mesh: trimesh.Trimesh, step: float) -> tuple[GridSpec, np.ndarray, object]:
    caster = VerticalRayCaster(mesh.vertices, mesh.faces)
    grid = GridSpec.over_bounds(mesh.bounds[0], mesh.bounds[1], step)
    hits = caster.cast_grid(grid)
    return grid, np.bincount(hits.ray, minlength=grid.n_rays), hits


def closed_inside(xy: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The tie rule on an axis-aligned rectangle: its boundary belongs to it."""
    return (xy[:, 0] >= lo[0]) & (xy[:, 0] <= hi[0]) & (xy[:, 1] >= lo[1]) & (xy[:, 1] <= hi[1])


@pytest.mark.parametrize("step", [1.0, 2.0, 0.7])
def test_box_hits_every_grid_point(step):
    mesh = box_at([-5, -3, 1], [5, 3, 5])
    grid, count, hits = grid_counts(mesh, step)
    xy = grid.ray_xy(np.arange(grid.n_rays))
    expected = 2 * closed_inside(xy, np.array([-5, -3]), np.array([5, 3]))
    np.testing.assert_array_equal(count, expected)
    # Each ray enters through the bottom (z=1, facing down) and leaves through the top;
    # rays along the walls meet both ends of the wall.
    assert set(np.round(hits.z, 9)) <= {1.0, 5.0}
    np.testing.assert_array_equal(hits.facing_down, hits.z == 1.0)


@pytest.mark.parametrize("step", [1.0, 2.0, 1.5])
def test_box_with_internal_wall_hits(step):
    mesh, cavities = hollow_box_with_wall()
    grid, count, _ = grid_counts(mesh, step)
    xy = grid.ray_xy(np.arange(grid.n_rays))
    expected = 2 * closed_inside(xy, np.array([0, 0]), np.array([40, 20])).astype(int)
    for lo, hi in cavities:
        expected += 2 * closed_inside(xy, lo, hi)
    np.testing.assert_array_equal(count, expected)
    assert count.max() == 4  # the grid lands on cavity edges and in both cavities


@pytest.mark.parametrize("subdivisions", [2, 3])
def test_sphere_hits_match_projected_hull(subdivisions):
    mesh = trimesh.creation.icosphere(subdivisions, radius=20.0)
    grid, count, _ = grid_counts(mesh, 1.0)
    xy = grid.ray_xy(np.arange(grid.n_rays))
    hull = ConvexHull(mesh.vertices[:, :2])
    signed = xy @ hull.equations[:, :2].T + hull.equations[:, 2]  # (M, facets), <= 0 inside
    dist = signed.max(axis=1)
    strict_in, strict_out = dist < -1e-9, dist > 1e-9
    np.testing.assert_array_equal(count[strict_in], 2)
    np.testing.assert_array_equal(count[strict_out], 0)
    # A ray grazing the silhouette touches once (top and bottom meet there) or twice
    # (it runs along a near-vertical facet between two heights), never more.
    assert np.all(count[~strict_in & ~strict_out] <= 2)


def test_rotation_moves_hits_with_the_part():
    mesh, _ = hollow_box_with_wall()
    grid, count, hits = grid_counts(mesh, 1.0)
    turned = mesh.copy()
    turned.vertices = turned.vertices[:, [1, 0, 2]] * [-1, 1, 1]  # 90 deg about Z, exact
    grid_t, count_t, hits_t = grid_counts(turned, 1.0)
    xy = grid.ray_xy(hits.ray)
    xy_turned = np.column_stack([-xy[:, 1], xy[:, 0]])
    a = np.column_stack([xy_turned, hits.z])
    b = np.column_stack([grid_t.ray_xy(hits_t.ray), hits_t.z])
    assert sorted(map(tuple, a)) == sorted(map(tuple, b))


def test_shared_diagonal_counted_once():
    # Two triangles sharing the diagonal y = x; grid points lie exactly on it.
    v = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    caster = VerticalRayCaster(v, f)
    grid = GridSpec.over_bounds(np.zeros(2), np.array([4.0, 4.0]), 1.0)
    count = np.bincount(caster.cast_grid(grid).ray, minlength=grid.n_rays)
    xy = grid.ray_xy(np.arange(grid.n_rays))
    np.testing.assert_array_equal(count, closed_inside(xy, np.zeros(2), np.full(2, 4.0)))


def test_vertex_fan_counted_once():
    # Eight triangles meeting at the centre, which is a grid point.
    ring = [(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 9)[:-1] + 0.3]
    v = np.array([[0, 0, 1.0]] + [[3 * x, 3 * y, 1.0] for x, y in ring])
    f = np.array([[0, 1 + k, 1 + (k + 1) % 8] for k in range(8)])
    caster = VerticalRayCaster(v, f)
    hits = caster.cast_points(np.array([[0.0, 0.0]]))
    assert len(hits) == 1


def test_vertical_faces_are_never_hit():
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 1]], float)  # in the plane y = 0
    caster = VerticalRayCaster(v, np.array([[0, 1, 2]]))
    assert caster.n_faces == 0
    assert len(caster.cast_points(np.array([[0.5, 0.0]]))) == 0


def test_points_equal_grid_and_match_trimesh_on_generic_rays():
    mesh = trimesh.creation.icosphere(3, radius=15.0)
    mesh.vertices += np.random.default_rng(0).normal(scale=0.3, size=mesh.vertices.shape)
    caster = VerticalRayCaster(mesh.vertices, mesh.faces)
    grid = GridSpec.over_bounds(mesh.bounds[0], mesh.bounds[1], 1.3)
    a = caster.cast_grid(grid)
    b = caster.cast_points(grid.ray_xy(np.arange(grid.n_rays)))
    np.testing.assert_array_equal(a.ray, b.ray)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_allclose(a.z, b.z, atol=1e-12)

    # Generic (non-grid) rays against trimesh's pure-numpy intersector.
    rng = np.random.default_rng(1)
    xy = rng.uniform(-14, 14, size=(300, 2))
    hits = caster.cast_points(xy)
    origins = np.column_stack([xy, np.full(len(xy), -100.0)])
    dirs = np.tile([0.0, 0.0, 1.0], (len(xy), 1))
    ref = trimesh.ray.ray_triangle.RayMeshIntersector(mesh)
    loc, ray_idx, tri_idx = ref.intersects_location(origins, dirs, multiple_hits=True)
    np.testing.assert_array_equal(np.bincount(hits.ray, minlength=len(xy)), np.bincount(ray_idx, minlength=len(xy)))
    order = np.lexsort((loc[:, 2], ray_idx))
    np.testing.assert_allclose(hits.z, loc[order, 2], atol=1e-9)


def test_first_hit_and_hit_order():
    mesh, _ = hollow_box_with_wall()
    caster = VerticalRayCaster(mesh.vertices, mesh.faces)
    z = caster.first_hit_z(np.array([[10.0, 10.0], [20.0, 10.0], [50.0, 10.0]]))
    np.testing.assert_allclose(z[:2], 0.0)
    assert np.isinf(z[2])
    hits = caster.cast_points(np.array([[10.0, 10.0]]))
    np.testing.assert_allclose(hits.z, [0, 2, 8, 10])
    np.testing.assert_array_equal(hits.hit_order(), [0, 1, 2, 3])
    np.testing.assert_array_equal(hits.facing_down, [True, False, True, False])
