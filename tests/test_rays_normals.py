"""The batching of the k-NN normals changes nothing: same neighbourhoods, same bits."""

from __future__ import annotations

import numpy as np
import pytest

from vacfix.candidates import normals
from vacfix.candidates.raycast import GridSpec, VerticalRayCaster


@pytest.fixture(scope="module")
def grid_points(casing_part):
    mesh = casing_part.mesh
    caster = VerticalRayCaster(mesh.vertices, mesh.faces)
    grid = GridSpec.over_bounds(mesh.bounds[0], mesh.bounds[1], 3.0)
    hits = caster.cast_grid(grid)
    return np.column_stack([grid.ray_xy(hits.ray), hits.z])  # a regular grid: ties at every distance


@pytest.mark.parametrize("ties", ["include", "index"])
def test_normals_do_not_depend_on_batching(grid_points, ties, monkeypatch):
    reference = normals.estimate_normals(grid_points, 50, ties)
    idx_ref, member_ref = normals.knn_neighbourhoods(grid_points, 50, ties)
    # Tiny batches, and a first query so short that most ties need a second one.
    monkeypatch.setattr(normals, "_ROWS_PER_CHUNK", 97)
    monkeypatch.setattr(normals, "_KNN_ROWS_PER_CHUNK", 1_000)
    monkeypatch.setattr(normals, "_KNN_EXTRA", 1)
    np.testing.assert_array_equal(normals.estimate_normals(grid_points, 50, ties), reference)
    idx, member = normals.knn_neighbourhoods(grid_points, 50, ties)
    np.testing.assert_array_equal(member, member_ref)
    np.testing.assert_array_equal(np.where(member, idx, -1), np.where(member_ref, idx_ref, -1))


def test_include_keeps_every_point_tied_with_the_kth(grid_points):
    idx, member = normals.knn_neighbourhoods(grid_points, 50, "include")
    d2 = np.sum((grid_points[idx] - grid_points[:, None, :]) ** 2, axis=2)
    kth = np.sort(np.where(member, d2, np.inf), axis=1)[:, 49]
    outside = np.where(member | (idx == 0), np.inf, d2)  # index 0 also pads short rows
    # Members: at least k, all within the k-th distance; no listed non-member at or inside it.
    assert np.all(member.sum(axis=1) >= 50)
    assert np.all(np.where(member, d2, -np.inf).max(axis=1) == kth)
    assert np.all(outside.min(axis=1) > kth)
