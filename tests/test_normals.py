"""SVD normals: accuracy on a sphere, orientation, deterministic ties."""

from __future__ import annotations

import numpy as np
import trimesh

from vacfix.candidates import find_candidates
from vacfix.candidates.normals import estimate_normals, inclination_deg, knn_indices
from vacfix.config import Config
from vacfix.inputs.mesh import load_mesh


def sphere_points(radius=40.0, step=2.0):
    mesh = trimesh.creation.icosphere(5, radius=radius)
    part = load_mesh(mesh, mass_kg=1.0)
    record = find_candidates(part, Config(grid_mm=step))
    return record, radius


def test_sphere_normals_within_two_degrees_of_analytic():
    record, radius = sphere_points()
    pts, n = record.points, record.normals
    analytic = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    analytic[analytic[:, 2] < 0] *= -1  # oriented up like the estimate
    angle = np.degrees(np.arccos(np.clip(np.sum(n * analytic, axis=1), -1, 1)))
    # Away from the silhouette (where a 50-point patch spans both hemispheres).
    interior = np.abs(analytic[:, 2]) > 0.5
    assert interior.sum() > 500
    assert angle[interior].max() < 2.0


def test_normals_point_up_and_are_unit():
    record, _ = sphere_points(step=3.0)
    assert np.all(record.normals[:, 2] >= 0)
    np.testing.assert_allclose(np.linalg.norm(record.normals, axis=1), 1.0, atol=1e-12)


def test_plane_normal_is_z():
    x, y = np.meshgrid(np.arange(10.0), np.arange(10.0))
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(100)])
    n = estimate_normals(pts, 20)
    np.testing.assert_allclose(n, np.tile([0, 0, 1.0], (100, 1)), atol=1e-12)
    np.testing.assert_allclose(inclination_deg(n), 0.0, atol=1e-6)


def test_knn_ties_broken_by_index_and_order_free():
    # On a regular grid many neighbours tie at the k-th distance.
    x, y = np.meshgrid(np.arange(12.0), np.arange(12.0))
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(144)])
    idx = knn_indices(pts, 10)
    d2 = np.sum((pts[idx] - pts[:, None]) ** 2, axis=2)
    assert np.all(np.diff(d2, axis=1) >= 0)
    # Among equal distances the lower index comes first, and the k-th tie is resolved the same way.
    for row in range(144):
        full = np.lexsort((np.arange(144), np.sum((pts - pts[row]) ** 2, axis=1)))[:10]
        np.testing.assert_array_equal(idx[row], full)
    assert idx[:, 0].tolist() == list(range(144))  # itself first


def test_knn_matches_brute_force_on_random_points():
    pts = np.random.default_rng(3).normal(size=(400, 3))
    idx = knn_indices(pts, 50)
    d2 = np.sum((pts[:, None] - pts[None]) ** 2, axis=2)
    ref = np.argsort(d2, axis=1, kind="stable")[:, :50]
    np.testing.assert_array_equal(idx, ref)
