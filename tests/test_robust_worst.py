"""Worst-case verdicts against hand computation: a flat box on three vertical cups, its COM in a box of +- d.

With the COM in the cups' plane and vertical normals and loads, the vertical
twist (w, theta_x, theta_y) decouples from the horizontal one, and with the
cups on an equilateral triangle of radius R about the COM the stiffness is
diagonal: 3 k_n and k_theta = 1.5 k_n R^2 + 3 k_b. Each cup's normal force,
the bending moment k_b |theta| and the part's motion are then closed forms,
affine in the press, and each limit's exit press is a root of a line or a
quadratic (peel). The worst case over the COM box is the smallest over its
corners: that is what the assessment must find.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from factories import CUP
from vacfix.config import G
from vacfix.inputs.screws import Screw
from vacfix.robust import UncertaintySet, assess_robust_params, vertex_loads

R = 40.0
MASS = 0.5
ANGLES = np.radians([90.0, 210.0, 330.0])
CUPS = np.c_[R * np.cos(ANGLES), R * np.sin(ANGLES), np.zeros(3)]
NORMALS = np.tile([0.0, 0.0, 1.0], (3, 1))
COM = np.zeros(3)
K_B = CUP.k_normal * CUP.radius**2 / 2
K_THETA = 1.5 * CUP.k_normal * R**2 + 3 * K_B


def screw(x: float, y: float) -> Screw:
    return Screw("s", np.array([x, y, 30.0]), np.array([0.0, 0.0, -1.0]), 0.0)


def _first_root(a: float, b: float, c: float) -> float:
    """Smallest positive root of a f^2 + b f + c."""
    roots = np.roots([a, b, c]) if abs(a) > 1e-15 else (np.array([-c / b]) if b else np.array([]))
    real = [float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-9 and r.real > 1e-12]
    return min(real, default=math.inf)


def hand_threshold(m: float, dx: float, dy: float, sx: float, sy: float, f_max: float, move_tol: float) -> float:
    """First-limit press of the box with its COM at (dx, dy) and the press at (sx, sy), in closed form."""
    mg = m * G
    theta0 = np.array([-mg * dy, mg * dx]) / K_THETA
    theta1 = np.array([-sy, sx]) / K_THETA
    exits = [move_tol * 3 * CUP.k_normal]  # the COM sinks by f / (3 k_n)
    if np.linalg.norm(theta1) > 0:
        exits.append(math.radians(CUP.tilt_tol_deg) / float(np.linalg.norm(theta1)))
    half = CUP.radius / 2
    for x, y, _ in CUPS:
        a = mg / 3 + CUP.k_normal * mg * (y * dy + x * dx) / K_THETA  # normal force at f = 0
        b = 1 / 3 + CUP.k_normal * (y * sy + x * sx) / K_THETA  # per newton
        c0, c1 = a + f_max, b  # the ring's load N + f_max
        if c0 < 0:
            return 0.0  # pulled off by gravity alone
        exits.append(-c0 / c1 if c1 < 0 else math.inf)
        # peel: k_b |theta0 + f theta1| = (r / 2)(c0 + c1 f)
        if K_B * np.linalg.norm(theta0) > half * c0:
            return 0.0
        qa = K_B**2 * theta1 @ theta1 - half**2 * c1**2
        qb = 2 * (K_B**2 * theta0 @ theta1 - half**2 * c0 * c1)
        qc = K_B**2 * theta0 @ theta0 - half**2 * c0**2
        exits.append(_first_root(qa, qb, qc))
    return min(exits)


def hand_reach(v: np.ndarray, f_max: float, press: float, move_tol: float, tilt_reach: float) -> float:
    """A screw at the centroid: the largest s such that the COM at s v holds (the binding press is 0, then 'moves')."""
    mg = MASS * G
    best = (move_tol - press / (3 * CUP.k_normal)) / (math.radians(CUP.tilt_tol_deg) * tilt_reach)
    for x, y, _ in CUPS:
        p = x * v[0] + y * v[1]
        slope_n = CUP.k_normal * mg * p / K_THETA  # normal force per unit s
        if slope_n < 0:
            best = min(best, (f_max + mg / 3) / -slope_n)  # pull-off
        coef = K_B * mg * np.linalg.norm(v) / K_THETA - CUP.radius / 2 * slope_n  # peel: coef s <= (r/2)(mg/3 + f_max)
        if coef > 0:
            best = min(best, CUP.radius / 2 * (mg / 3 + f_max) / coef)
    return best


@pytest.mark.parametrize("place", [(0.0, -55.0), (10.0, 5.0), (30.0, -30.0), (-25.0, 20.0)])
@pytest.mark.parametrize("d", [5.0, 12.0])
@pytest.mark.parametrize("with_mass", [False, True])
def test_worst_case_is_the_hand_computed_vertex_value(place, d, with_mass):
    uset = UncertaintySet(com_mm=(d, d, 0.0))
    uset = uset.only("com", "mass") if with_mass else uset.only("com")
    res = assess_robust_params("compliance", CUPS, NORMALS, COM, MASS, [screw(*place)], CUP, CUP.f_max, 18.0, uset, polygon=False)
    (s,) = res.screws
    move_tol = 1.0 - math.radians(1.0) * d * math.sqrt(2)
    masses = [MASS * 0.8, MASS * 1.2] if with_mass else [MASS]
    corners = [(sx * d, sy * d) for sx in (-1, 1) for sy in (-1, 1)]
    vertex = {(m, c): hand_threshold(m, c[0], c[1], *place, CUP.f_max, move_tol) for m in masses for c in corners}
    worst_vertex = min(vertex, key=vertex.__getitem__)
    assert s.nominal_n == pytest.approx(hand_threshold(MASS, 0, 0, *place, CUP.f_max, 1.0), rel=1e-7)
    assert s.worst_n == pytest.approx(vertex[worst_vertex], rel=1e-7)
    assert s.worst_case["com_shift_mm"][:2] == pytest.approx(list(worst_vertex[1])) or math.isinf(vertex[worst_vertex]) \
        or sorted(vertex.values())[0] == pytest.approx(sorted(vertex.values())[1])
    assert s.driver in (("com", "mass") if with_mass else ("com",)) or s.worst_n == pytest.approx(s.nominal_n)
    # the interior of the box is never worse than its corners
    for dx, dy in np.random.default_rng(1).uniform(-d, d, (40, 2)):
        for m in masses:
            assert hand_threshold(m, dx, dy, *place, CUP.f_max, move_tol) >= s.worst_n - 1e-7


def test_a_com_tolerance_past_the_support_edge_fails_and_the_margin_says_by_how_much():
    """Weak suction (0.5 N) and a screw at the centroid: the COM region that holds is about the support triangle."""
    weak = 0.5
    prm = type(CUP)(**{**CUP.__dict__, "f_max": weak})
    press = 18.0
    small = UncertaintySet(com_mm=(8.0, 8.0, 0.0)).only("com")
    big = UncertaintySet(com_mm=(25.0, 25.0, 0.0)).only("com")  # past the triangle's inscribed circle (20 mm)
    ok = assess_robust_params("compliance", CUPS, NORMALS, COM, MASS, [screw(0, 0)], prm, weak, press, small)
    bad = assess_robust_params("compliance", CUPS, NORMALS, COM, MASS, [screw(0, 0)], prm, weak, press, big)
    print(bad.message(3))
    print(f"COM margin: {bad.polygon.min_radius_mm:.3f} mm towards {bad.polygon.worst_direction.round(3)}, "
          f"COM region scale {bad.polygon.com_scale:.3f}")
    assert ok.holds_worst and ok.holds_nominal
    assert bad.holds_nominal and not bad.holds_worst
    assert bad.screws[0].worst_n == 0.0  # it fails under gravity alone at the worst corner
    assert "fails within the tolerances" in bad.message(3) and "COM margin: the COM may move" in bad.message(3)
    # the polygon's radii are the hand-computed reach along each direction (to the bisection's 1e-3 mm)
    poly = bad.polygon_nominal
    for u, r in zip(poly.directions, poly.radius_mm):
        assert r == pytest.approx(hand_reach(u, weak, press, 1.0, 1.0), abs=2e-3)
    assert poly.min_radius_mm == pytest.approx(hand_reach(np.array([0.0, -1.0]), weak, press, 1.0, 1.0), abs=2e-3)
    assert 20.0 < poly.min_radius_mm < 25.0  # past the triangle's edge, short of the tolerance
    # the COM region scale: the corners of the box, each along its own ray
    corners = [np.array([sx, sy]) * 25.0 for sx in (-1, 1) for sy in (-1, 1)]
    scale = min(hand_reach(c, weak, press, 1.0, float(np.linalg.norm(c))) for c in corners)
    assert bad.polygon.com_scale == pytest.approx(scale, abs=2e-3 / 25)
    assert bad.polygon.com_scale < 1.0 < ok.polygon.com_scale
    # every point of the polygon holds (it lies in the convex region that does), and a little beyond fails
    inside = bad.polygon_nominal.vertices() * 0.999
    outside = bad.polygon_nominal.vertices() * 1.01
    res = assess_robust_params("compliance", CUPS, NORMALS, COM, MASS, [screw(0, 0)], prm, weak, press, big.only(), polygon=False)
    assert res.holds_worst
    for xy in inside[::4]:
        shifted = assess_robust_params("compliance", CUPS, NORMALS, np.array([*xy, 0.0]), MASS, [screw(0, 0)], prm, weak, press,
                                       big.only(), polygon=False)
        assert shifted.holds_worst
    for xy in outside[::4]:
        assert not assess_robust_params("compliance", CUPS, NORMALS, np.array([*xy, 0.0]), MASS, [screw(0, 0)], prm, weak, press,
                                        big.only(), polygon=False).holds_worst


def test_the_assessment_reads_as_json_and_names_its_samples():
    uset = UncertaintySet()
    res = assess_robust_params("compliance", CUPS, NORMALS, COM + [0, 0, 5.0], MASS, [screw(0, -10), screw(20, 20)], CUP,
                               CUP.f_max, 18.0, uset)
    data = json.loads(json.dumps(res.to_dict()))
    assert data["samples"]["load_cases_per_screw"] == [257, 257]
    assert data["samples"]["ratio_grid"] == [0.7, 1.0, 1.3]
    assert data["samples"]["placement_draws"] == 1 + 64
    assert set(data["screws"][0]["by_group_n"]) == set(uset.active())
    for s in res.screws:
        assert s.worst_n <= s.nominal_n + 1e-9
        assert s.worst_n <= s.upper_n + 1e-9
        assert all(v >= s.worst_n - 1e-9 for v in s.by_group.values())
    assert len(data["polygon"]["radius_mm"]) == uset.polygon_directions


def test_point_judge_robust_verdicts():
    """The paper's point model: three vertical contacts carry the statics exactly, so a contact overloads when its force
    m g / 3 + ... drops below -f_max; the worst COM corner lowers it."""
    uset = UncertaintySet(com_mm=(10.0, 10.0, 0.0)).only("com")
    res = assess_robust_params("point", CUPS, NORMALS, COM, MASS, [screw(0.0, -55.0)], CUP, CUP.f_max, 18.0, uset, polygon=False)
    (s,) = res.screws
    # statics of three vertical contacts f_j: sum f_j = m g + f, sum y_j f_j = m g dy - 55 f, sum -x_j f_j = -m g dx
    a = np.vstack([np.ones(3), CUPS[:, 1], -CUPS[:, 0]])  # rows: Fz, Mx, My per unit contact force

    def thr(dx, dy):
        mg = MASS * G
        f0 = np.linalg.solve(a, [mg, mg * dy, -mg * dx])
        f1 = np.linalg.solve(a, [1.0, -55.0, 0.0])
        return min(((-CUP.f_max - x0) / x1 for x0, x1 in zip(f0, f1) if x1 < 0), default=math.inf)

    assert s.nominal_n == pytest.approx(thr(0, 0), rel=1e-7)
    assert s.worst_n == pytest.approx(min(thr(x, y) for x in (-10, 10) for y in (-10, 10)), rel=1e-7)
    assert vertex_loads(MASS, COM, [screw(0, -55)], uset).cases_per_screw().tolist() == [5]


def test_choose_robust_says_fewer_modules_are_not_worth_a_plan_that_fails_within_the_tolerances():
    from vacfix.robust import choose_robust

    uset = UncertaintySet(com_mm=(25.0, 25.0, 0.0)).only("com")
    weak = type(CUP)(**{**CUP.__dict__, "f_max": 0.5})
    fragile = assess_robust_params("compliance", CUPS, NORMALS, COM, MASS, [screw(0, 0)], weak, 0.5, 18.0, uset)
    wide = np.c_[70 * np.cos(np.radians([45, 135, 225, 315])), 70 * np.sin(np.radians([45, 135, 225, 315])), np.zeros(4)]
    sturdy = assess_robust_params("compliance", wide, np.tile([0, 0, 1.0], (4, 1)), COM, MASS, [screw(0, 0)], weak, 0.5, 18.0, uset)
    assert fragile.holds_nominal and not fragile.holds_worst and sturdy.holds_worst
    choice = choose_robust({3: fragile, 4: sturdy}, nominal_n=3)
    assert choice.n == 4 and choice.robust
    assert "the 3-module plan holds only at the nominal point" in choice.messages[0]
    assert "fewer modules are not worth a plan that fails within the tolerances" in choice.messages[0]
    assert choose_robust({4: sturdy}, nominal_n=4).messages[0].startswith("the plan is robust")
    none = choose_robust({3: fragile})
    assert none.n == 3 and not none.robust and "no configuration of 3-3 modules holds every screw over the uncertainty set" in none.messages[0]


def test_figures_draw_the_region_the_polygons_and_the_bars():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vacfix.robust.figures import draw_com_region, draw_worst_bars, tolerance_outline

    uset = UncertaintySet(com_mm=(25.0, 25.0, 0.0)).only("com")
    weak = type(CUP)(**{**CUP.__dict__, "f_max": 0.5})
    a = assess_robust_params("compliance", CUPS, NORMALS, COM, MASS, [screw(0, 0), screw(0, -55)], weak, 0.5, 18.0, uset)
    fig, (left, right) = plt.subplots(1, 2)
    draw_com_region(left, a, CUPS, CUP.radius, screws_xy=np.array([[0, 0], [0, -55.0]]), title="top view")
    draw_worst_bars(right, a, mc_fraction=[1.0, 0.0])
    labels = [t.get_text() for t in left.get_legend().get_texts()]
    assert "COM tolerance" in labels and any("COM may move" in x for x in labels)
    assert len(right.patches) == 4  # two screws, nominal and worst bars
    outline = tolerance_outline(np.zeros(2), a)
    assert np.abs(outline).max() == pytest.approx(25.0)
    plt.close(fig)
