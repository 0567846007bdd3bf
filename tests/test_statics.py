"""Point-model statics against hand calculations."""

from __future__ import annotations

import numpy as np
import pytest

from vacfix.config import G
from vacfix.inputs.screws import Screw
from vacfix.models.point import (
    build_equilibrium,
    build_loads,
    overload_threshold,
    solve_lstsq_reference,
    solve_point_statics,
)

UP = np.array([0.0, 0.0, 1.0])


def screw(x, y, z=50.0, axis=(0, 0, -1), torque=0.0, sid="s"):
    return Screw(id=sid, position=np.array([x, y, z], float), axis=np.array(axis, float), torque=torque)


def solve(points, normals, com, mass, screws, press, f_max=5.7):
    a = build_equilibrium(np.asarray(points, float)[None], np.asarray(normals, float)[None], np.asarray(com, float))
    loads = build_loads(mass, np.asarray(com, float), screws)
    return a, loads, solve_point_statics(a, loads, f_max, press)


def test_symmetric_box_on_two_supports_carries_half_each():
    m, f = 1.0, 18.0
    pts = [[-50, 0, 0], [50, 0, 0]]
    _, _, st = solve(pts, [UP, UP], [0, 0, 20], m, [screw(0, 0)], f)
    np.testing.assert_allclose(st.forces_at(f)[0, 0], [(m * G + f) / 2] * 2, rtol=1e-12)
    assert st.residual_force[0, 0] < 1e-9 and st.residual_moment[0, 0] < 1e-7


def test_three_supports_press_above_com_sum_to_weight_plus_press():
    m, f = 1.19, 18.0
    pts = [[-60, -30, 0], [70, -20, 2], [0, 50, 1]]
    com = [5, 3, 25]
    _, _, st = solve(pts, [UP] * 3, com, m, [screw(5, 3)], f)
    forces = st.forces_at(f)[0, 0]
    assert forces.sum() == pytest.approx(m * G + f, rel=1e-12)
    # The lever rule: forces are the barycentric weights of the COM times the load.
    p = np.array(pts)[:, :2]
    lam = np.linalg.solve(np.vstack([p.T, np.ones(3)]), [5, 3, 1])
    np.testing.assert_allclose(forces, lam * (m * G + f), rtol=1e-10)


def test_press_outside_triangle_drives_far_contact_into_suction_by_hand():
    # Contacts at (0,0), (100,0), (0,100); COM at (20,20); 1 kg; press 18 N at (-30, 50).
    m, f = 1.0, 18.0
    pts = [[0, 0, 0], [100, 0, 0], [0, 100, 0]]
    com = [20, 20, 30]
    _, _, st = solve(pts, [UP] * 3, com, m, [screw(-30, 50)], f)
    forces = st.forces_at(f)[0, 0]
    # By hand: barycentric weights of a point (x, y) here are (1 - x/100 - y/100, x/100, y/100).
    w = m * G
    by_hand = w * np.array([0.6, 0.2, 0.2]) + f * np.array([1 - (-0.3) - 0.5, -0.3, 0.5])
    np.testing.assert_allclose(forces, by_hand, rtol=1e-10)
    assert forces[1] == pytest.approx(0.2 * w - 0.3 * f) and forces[1] < 0
    # Threshold: contact 2 reaches -f_max when 0.2 w - 0.3 p = -5.7.
    assert st.threshold[0, 0] == pytest.approx((0.2 * w + 5.7) / 0.3, rel=1e-10)


def test_threshold_agrees_with_fine_sweep():
    rng = np.random.default_rng(5)
    for _ in range(10):
        pts = np.column_stack([rng.uniform(-80, 80, (3, 2)), rng.uniform(0, 5, 3)])
        nrm = np.column_stack([rng.normal(0, 0.1, (3, 2)), np.ones(3)])
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        sc = [screw(*rng.uniform(-90, 90, 2), sid=str(k)) for k in range(4)]
        _, _, st = solve(pts, nrm, [0, 0, 20], 1.0, sc, 18.0)
        for k in range(4):
            t = st.threshold[0, k]
            if not np.isfinite(t) or t == 0:
                continue
            # Bisection-free check: just below t no contact is overloaded, just above one is.
            below = st.forces_at(t - 1e-9)[0, k]
            above = st.forces_at(t + 1e-9)[0, k]
            assert below.min() >= -5.7 - 1e-12
            assert above.min() < -5.7
            # And a 1e-3 N sweep finds the same first crossing.
            sweep = np.arange(0, t + 1, 1e-3)
            f = st.alpha[0, k][None] + sweep[:, None] * st.beta[0, k][None]
            first = sweep[np.argmax(f.min(axis=1) < -5.7)]
            assert abs(first - t) <= 1e-3


def test_batched_least_squares_matches_numpy_lstsq():
    rng = np.random.default_rng(2)
    for n in (2, 3, 4):
        pts = np.concatenate([rng.uniform(-80, 80, (50, n, 2)), rng.uniform(0, 5, (50, n, 1))], axis=2)
        nrm = rng.normal(0, 0.2, (50, n, 3)) + UP
        nrm /= np.linalg.norm(nrm, axis=2, keepdims=True)
        # Include degenerate rows: vertical normals on collinear contacts.
        nrm[:5] = UP
        pts[:5, :, 1] = 0.0
        com = np.array([1.0, 2.0, 30.0])
        a = build_equilibrium(pts, nrm, com)
        sc = [screw(10, -20, sid="a"), screw(-40, 30, axis=(1, 0, 0), torque=100, sid="b")]
        loads = build_loads(1.2, com, sc)
        st = solve_point_statics(a, loads, 5.7, 18.0)
        for mi in range(50):
            for k in range(2):
                b = loads.b_gravity + loads.b_torque[k] + 18.0 * loads.b_press[k]
                ref = solve_lstsq_reference(a[mi], b)
                np.testing.assert_allclose(st.forces_at(18.0)[mi, k], ref, rtol=1e-6, atol=1e-6)


def test_overload_threshold_cases():
    alpha = np.array([[-6.0, 1.0], [1.0, 2.0], [1.0, 2.0]])
    beta = np.array([[1.0, 1.0], [1.0, 2.0], [-1.0, 0.5]])
    t = overload_threshold(alpha, beta, 5.7)
    assert t[0] == 0.0  # already overloaded under gravity
    assert np.isinf(t[1])  # forces only grow
    assert t[2] == pytest.approx(6.7)


def test_units_matter_two_point_least_squares():
    # Two contacts; screw far from their line: the moment about the line cannot be balanced.
    pts = np.array([[-50.0, 0, 0], [50.0, 0, 0]])
    com = np.array([0.0, 5.0, 30.0])
    sc = [screw(0, 60)]
    _, _, st_mm = solve(pts, [UP, UP], com, 1.19, sc, 18.0)
    _, _, st_m = solve(pts / 1000, [UP, UP], com / 1000, 1.19, [screw(0, 0.06, 0.05)], 18.0)
    w = 1.19 * G + 18.0
    sum_mm = st_mm.forces_at(18.0)[0, 0].sum()
    sum_m = st_m.forces_at(18.0)[0, 0].sum()
    # In metres the force row dominates: the sum is the load. In mm the moment rows dominate.
    assert sum_m == pytest.approx(w, rel=1e-3)
    assert abs(sum_mm - w) > 0.05 * w
