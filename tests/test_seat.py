"""The cup-seat fit (candidates/seat.py): known planes, and against a plain per-contact fit."""

from __future__ import annotations

import numpy as np
import pytest

from vacfix.candidates.seat import fit_seats


def _plain_fit(contacts, visible, radius, same_surface, fallback):
    """Each contact on its own: the points within radius in XY and same_surface in z, their plane by SVD."""
    normals = np.array(fallback, dtype=float)
    flat = np.zeros(len(contacts))
    count = np.zeros(len(contacts), dtype=int)
    for i, p in enumerate(contacts):
        near = visible[(np.hypot(*(visible[:, :2] - p[:2]).T) <= radius) & (np.abs(visible[:, 2] - p[2]) <= same_surface)]
        count[i] = len(near)
        if len(near) < 3:
            continue
        centred = near - near.mean(axis=0)
        n = np.linalg.svd(centred)[2][-1]
        normals[i] = n if n[2] > 0 else -n
        flat[i] = np.abs(centred @ normals[i]).max()
    return normals, flat, count


def test_a_tilted_plane_gives_its_normal_and_no_flatness():
    xs, ys = np.meshgrid(np.arange(-20.0, 20.5, 1.0), np.arange(-20.0, 20.5, 1.0))
    slope = np.tan(np.radians(12.0))
    visible = np.column_stack([xs.ravel(), ys.ravel(), slope * xs.ravel()])
    contacts = np.array([[0.0, 0.0, 0.0], [5.0, -3.0, 5.0 * slope]])
    seats = fit_seats(contacts, visible, 8.7, 2.5, np.tile([0.0, 0.0, 1.0], (2, 1)))
    expect = np.array([-slope, 0.0, 1.0]) / np.hypot(slope, 1.0)
    np.testing.assert_allclose(seats.normals, [expect, expect], atol=1e-12)
    np.testing.assert_allclose(seats.flatness_mm, 0.0, atol=1e-12)
    np.testing.assert_allclose(seats.tilt_deg, 12.0, atol=1e-9)
    assert seats.n_points[0] == np.count_nonzero(np.hypot(xs, ys) <= 8.7)


def test_a_contact_with_fewer_than_three_seat_points_keeps_its_fallback_normal():
    visible = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 9.0], [50.0, 50.0, 0.0]])
    fallback = np.array([[0.0, 0.6, 0.8], [0.6, 0.0, 0.8]])
    seats = fit_seats(np.array([[0.0, 0.0, 0.0], [50.0, 50.0, 0.0]]), visible, 8.7, 2.5, fallback)
    np.testing.assert_array_equal(seats.n_points, [2, 1])  # the point 9 mm up is another surface
    np.testing.assert_array_equal(seats.normals, fallback)
    np.testing.assert_array_equal(seats.flatness_mm, [0.0, 0.0])


@pytest.mark.parametrize("seed", range(6))
def test_the_fit_equals_a_plain_fit_of_each_contact(seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-40.0, 40.0, size=(3000, 2))
    z = 0.15 * xy[:, 0] + 2.0 * np.sin(xy[:, 1] / 7.0) + rng.normal(0.0, 0.2, 3000)
    z[rng.random(3000) < 0.2] += rng.uniform(3.0, 12.0)  # ribs: points of another surface
    visible = np.column_stack([xy, z])
    contacts = visible[rng.choice(3000, 200, replace=False)] + [0.0, 0.0, 0.0]
    contacts = np.vstack([contacts, [[100.0, 100.0, 0.0]]])  # no seat points at all
    fallback = np.tile([0.0, 0.0, 1.0], (len(contacts), 1))
    seats = fit_seats(contacts, visible, 8.7, 2.5, fallback)
    normals, flat, count = _plain_fit(contacts, visible, 8.7, 2.5, fallback)
    np.testing.assert_array_equal(seats.n_points, count)
    np.testing.assert_allclose(seats.normals, normals, atol=1e-9)
    np.testing.assert_allclose(seats.flatness_mm, flat, atol=1e-9)
    assert np.all(seats.normals[:, 2] > 0)
