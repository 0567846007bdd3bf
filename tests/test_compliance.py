"""The compliance judge: analytic cases, the bisection oracle, and the LP as its upper bound."""

from __future__ import annotations

import math

import numpy as np
import pytest

from factories import CUP, random_scene
from vacfix.config import G
from vacfix.models.compliance import LIMITS, ComplianceParams, evaluate
from vacfix.models.lp import lp_bounds
from vacfix.models.point import candidate_columns, point_cases
from vacfix.search import reference as ref

UP = np.array([0.0, 0.0, 1.0])


def _triangle(d: float = 60.0) -> np.ndarray:
    """Three contacts on an equilateral triangle around the origin, in the plane z = 0."""
    a = np.radians([90.0, 210.0, 330.0])
    return np.column_stack([d * np.cos(a), d * np.sin(a), np.zeros(3)])


def _loads(mass: float, com: np.ndarray, point: np.ndarray, axis: np.ndarray, torque: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    w0 = np.array([[0.0, 0.0, -mass * G, *(torque * axis)]])
    w1 = np.array([[*axis, *np.cross(point - com, axis)]])
    return w0, w1


def test_flat_part_on_three_vertical_cups_equals_the_point_model() -> None:
    """Vertical cups, loads in the contacts' plane: both models are the statically determinate distribution."""
    pts = _triangle() + [[5.0, -3.0, 0.0], [0.0, 4.0, 0.0], [-2.0, 0.0, 0.0]]
    com = np.array([4.0, 2.0, 0.0])
    nrm = np.tile(UP, (3, 1))
    point = np.array([10.0, -12.0, 0.0])
    w0, w1 = _loads(1.0, com, point, -UP)
    tiny = ComplianceParams(radius=1e-3, f_max=5.7, mu=0.5, k_normal=30, k_tangential=15, move_tol_mm=1e9, tilt_tol_deg=1e9)
    comp = evaluate(pts, nrm, com, w0, w1, tiny)
    out, forces = np.zeros((1, 3)), np.zeros((1, 2, 3))
    point_cases(candidate_columns(pts, nrm, com), np.arange(3), np.zeros(3), -w0, -w1, np.arange(1), 5.7, -math.inf, out, True, forces)
    np.testing.assert_allclose(comp.wrench0[0, :, 2], forces[0, 0], atol=1e-6)
    np.testing.assert_allclose(comp.wrench1[0, :, 2], forces[0, 1], atol=1e-8)
    assert comp.wrench0[0, :, 2].sum() == pytest.approx(1.0 * G)


def test_sideways_push_slides_exactly_at_mu_times_the_ring_loads() -> None:
    """Symmetric cups, a push through the centroid in their plane: all three slide together at mu (m g + 3 f_max)."""
    pts = _triangle()
    com = np.zeros(3)
    w0, w1 = _loads(1.2, com, com, np.array([1.0, 0.0, 0.0]))
    comp = evaluate(pts, np.tile(UP, (3, 1)), com, w0, w1, CUP)
    assert LIMITS[int(comp.limit[0])] == "slide"
    assert comp.threshold[0] == pytest.approx(CUP.mu * (1.2 * G + 3 * CUP.f_max), rel=1e-9)


def test_pull_off_exactly_at_f_max_per_cup() -> None:
    """An upward pull at the centroid: each cup pulls off when its net normal force reaches -f_max."""
    pts = _triangle()
    com = np.zeros(3)
    w0, w1 = _loads(0.8, com, com, UP)
    comp = evaluate(pts, np.tile(UP, (3, 1)), com, w0, w1, CUP)
    assert LIMITS[int(comp.limit[0])] == "pull-off"
    assert comp.threshold[0] == pytest.approx(0.8 * G + 3 * CUP.f_max, rel=1e-9)
    assert comp.cup_forces(0, comp.threshold[0]) == pytest.approx([-CUP.f_max] * 3, abs=1e-9)


def test_two_cups_under_a_moment_about_their_line_peel_where_the_ring_bound_says() -> None:
    """Two vertical cups on the x axis, a press off the line: their bending carries the moment until the ring lifts."""
    d, e, mass = 40.0, 6.0, 0.2
    pts = np.array([[-d, 0.0, 0.0], [d, 0.0, 0.0]])
    com = np.zeros(3)
    w0, w1 = _loads(mass, com, np.array([0.0, e, 0.0]), -UP)
    loose = ComplianceParams(radius=8.7, f_max=5.7, mu=0.5, k_normal=30, k_tangential=15, move_tol_mm=1e9, tilt_tol_deg=1e9)
    comp = evaluate(pts, np.tile(UP, (2, 1)), com, w0, w1, loose)
    r, v = loose.radius, loose.f_max
    # per cup: M = f e / 2 (bending k_b each, nothing else resists), N = (m g + f) / 2; peel at |M| = (r/2)(N + V)
    expect = r * (mass * G / 2 + v) / (e - r / 2)
    assert LIMITS[int(comp.limit[0])] == "peel"
    assert comp.threshold[0] == pytest.approx(expect, rel=1e-9)
    # with the default tilt tolerance the part tilts 1 degree first: theta = f e / (2 k_b)
    strict = evaluate(pts, np.tile(UP, (2, 1)), com, w0, w1, CUP)
    assert LIMITS[int(strict.limit[0])] == "tilts"
    assert strict.threshold[0] == pytest.approx(2 * CUP.k_bending * math.radians(1.0) / e, rel=1e-9)


def test_a_part_on_two_cups_is_an_inverted_pendulum_on_their_bending_stiffness() -> None:
    """Gravity's geometric stiffness: two vertical cups on the x axis, the COM h above their line.

    About that line only the cups' bending resists (2 k_b: the part's tangential
    give lets it turn about the contact line), and the weight W at the COM turns
    it further as it tilts, a moment W h theta. A tool torque tau about x then
    turns it by tau / (2 k_b - W h), and past W h = 2 k_b it tips over under its
    own weight.
    """
    d, h, tau = 40.0, 50.0, 30.0
    pts = np.array([[-d, 0.0, 0.0], [d, 0.0, 0.0]])
    com = np.array([0.0, 0.0, h])
    loose = ComplianceParams(radius=8.7, f_max=5.7, mu=0.5, k_normal=30, k_tangential=15, move_tol_mm=1e9, tilt_tol_deg=1e9)
    hinge = 2 * loose.k_bending
    w1 = np.array([[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]])
    for frac in (0.0, 0.3, 0.8):
        weight = frac * hinge / h
        w0 = np.array([[0.0, 0.0, -weight, tau, 0.0, 0.0]])
        comp = evaluate(pts, np.tile(UP, (2, 1)), com, w0, w1, loose)
        assert comp.twist0[0, 3] == pytest.approx(tau / (hinge - weight * h), rel=1e-9)
        assert comp.threshold[0] > 0
    for frac, tips in ((0.99, False), (1.01, True)):
        w0 = np.array([[0.0, 0.0, -frac * hinge / h, 0.0, 0.0, 0.0]])
        comp = evaluate(pts, np.tile(UP, (2, 1)), com, w0, w1, loose)
        assert bool(comp.threshold[0] == 0.0) is tips
        if tips:
            assert LIMITS[int(comp.limit[0])] == "tilts"


@pytest.mark.parametrize("seed", range(25))
def test_closed_form_exits_equal_bisection_on_the_limits(seed: int) -> None:
    case = random_scene(seed, n_candidates=4, n_screws=3)
    s = case.scene
    n = 2 + seed % 3
    sel = list(range(n))
    comp = evaluate(s.points[sel], s.normals[sel], s.com, case.loads.w0, case.loads.w1, CUP)
    expect = ref.compliance_thresholds(s, sel, CUP.radius, CUP.f_max, CUP.mu, CUP.k_normal, CUP.k_tangential, 1.0, 1.0)
    np.testing.assert_allclose(comp.threshold, expect, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("seed", range(15))
def test_the_lp_bounds_the_judge(seed: int) -> None:
    """Whatever the compliant balloons do is an admissible distribution, so the LP's capacity is at least the judge's."""
    case = random_scene(100 + seed, n_candidates=4, n_screws=3)
    s = case.scene
    n = 2 + seed % 3
    comp = evaluate(s.points[:n], s.normals[:n], s.com, case.loads.w0, case.loads.w1, CUP)
    lp = lp_bounds(s.points[:n], s.normals[:n], s.com, case.loads.w0, case.loads.w1, CUP.radius, CUP.f_max, CUP.mu)
    for judge, bound in zip(comp.threshold, lp):
        assert judge <= bound.capacity * (1 + 1e-7) + 1e-7
