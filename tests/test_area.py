"""The area model: ring contacts with friction and vacuum preload, LP and compliance."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vacfix.config import G
from vacfix.inputs.screws import Screw
from vacfix.models.area import (
    AreaParams,
    compliance,
    contact_generators,
    evaluate_area,
    lp_capacity,
    lp_feasible,
    make_ring,
    screw_wrenches,
)
from vacfix.models.point import build_equilibrium, build_loads, solve_point_statics

UP = np.array([0.0, 0.0, 1.0])


def equilateral(radius=60.0, z=0.0):
    t = np.radians([90, 210, 330])
    return np.column_stack([radius * np.cos(t), radius * np.sin(t), np.full(3, z)])


def loads_for(mass, com, position, axis, torque=0.0):
    s = Screw(id="s", position=np.asarray(position, float), axis=np.asarray(axis, float) / np.linalg.norm(axis), torque=torque)
    return build_loads(mass, np.asarray(com, float), [s])


@pytest.mark.parametrize("mass", [0.5, 1.19])
def test_horizontal_push_held_exactly_up_to_friction_capacity(mass):
    # Flat plate on three cups around the COM, pushed sideways in the contact plane.
    p = AreaParams(ring_points=12, facets=8)
    pts, com = equilateral(), np.zeros(3)
    ring = make_ring(pts, np.tile(UP, (3, 1)), p.radius, p.ring_points)
    g, vac = contact_generators(ring, com, p)
    loads = loads_for(mass, com, com, ring.v[0])  # along a vertex of the linearised cone
    w0, w1 = screw_wrenches(loads, 0)
    capacity = p.mu * (mass * G + 3 * p.f_max)  # mu (push + vacuum)
    lp = lp_capacity(g, w0 + vac, w1)
    assert lp.capacity == pytest.approx(capacity, rel=1e-6)
    assert lp_feasible(g, w0 + vac + capacity * (1 - 1e-6) * w1)
    assert not lp_feasible(g, w0 + vac + capacity * (1 + 1e-4) * w1)
    # Halfway between two vertices the inscribed octagon reaches cos(pi/8) of it.
    mid = np.cos(np.pi / 8) * ring.u[0] + np.sin(np.pi / 8) * ring.v[0]
    w0, w1 = screw_wrenches(loads_for(mass, com, com, mid), 0)
    assert lp_capacity(g, w0 + vac, w1).capacity == pytest.approx(capacity * np.cos(np.pi / 8), rel=1e-6)


def test_pure_torque_about_z_held_up_to_torsional_capacity():
    # One cup right below the COM: the torque about Z is resisted by the ring alone.
    p = AreaParams(ring_points=12, facets=8)
    mass, com = 0.3, np.array([0.0, 0.0, 20.0])
    ring = make_ring(np.zeros((1, 3)), UP[None], p.radius, p.ring_points)
    g, vac = contact_generators(ring, com, p)
    w_gravity = np.array([0, 0, -mass * G, 0, 0, 0])
    w_torque = np.array([0, 0, 0, 0, 0, 1.0])  # per N·mm
    torsion = p.radius * p.mu * (mass * G + p.f_max)  # r mu (push + vacuum)
    lp = lp_capacity(g, w_gravity + vac, w_torque)
    assert lp.capacity == pytest.approx(torsion, rel=1e-6)


def test_vertical_press_above_com_same_total_as_point_model():
    mass, f = 1.19, 18.0
    pts = np.array([[-60.0, -30, 0], [70, -20, 0], [0, 50, 0]])
    com = np.array([5.0, 3.0, 25.0])
    loads = loads_for(mass, com, [5, 3, 60], [0, 0, -1])
    p = AreaParams()
    v = evaluate_area(pts, np.tile(UP, (3, 1)), com, loads, p, f)[0]
    assert v.cup_forces.sum() == pytest.approx(mass * G + f, rel=1e-9)
    a = build_equilibrium(pts[None], np.tile(UP, (1, 3, 1)), com)
    point = solve_point_statics(a, loads, p.f_max, f).forces_at(f)[0, 0]
    assert point.sum() == pytest.approx(v.cup_forces.sum(), rel=1e-9)
    assert v.lp_holds and v.compliance_holds


def test_compliance_equilibrium_and_n4_indeterminate():
    p = AreaParams()
    pts = np.array([[-50.0, -40, 0], [50, -40, 1], [50, 40, 0], [-50, 40, 2]])
    nrm = np.tile(UP, (4, 1))
    com = np.array([3.0, -2.0, 30.0])
    loads = loads_for(0.8, com, [20, 10, 60], [0.3, 0, -1], torque=50.0)
    ring = make_ring(pts, nrm, p.radius, p.ring_points)
    w0, w1 = screw_wrenches(loads, 0)
    comp = compliance(ring, com, p, w0, w1)
    for f in (0.0, 7.0, 18.0):
        push = comp.push0 + f * comp.push1
        tang = comp.tang0 + f * comp.tang1
        forces = push[..., None] * ring.n[:, None, :] + tang - (p.f_max / p.ring_points) * ring.n[:, None, :]
        r = ring.q - com
        total = np.concatenate([forces.sum(axis=(0, 1)), np.cross(r, forces).sum(axis=(0, 1))])
        vac = np.zeros(6)  # the vacuum pull is inside `forces` already
        np.testing.assert_allclose(total + vac + w0 + f * w1, 0, atol=1e-9)


def test_mu_large_r_small_matches_point_model_for_three_points():
    rng = np.random.default_rng(11)
    agree = 0
    for _ in range(25):
        pts = np.column_stack([rng.uniform(-80, 80, (3, 2)), np.zeros(3)])
        com = np.array([*rng.uniform(-20, 20, 2), 25.0])
        loads = loads_for(float(rng.uniform(0.3, 1.5)), com, [*rng.uniform(-90, 90, 2), 60], [0, 0, -1])
        a = build_equilibrium(pts[None], np.tile(UP, (1, 3, 1)), com)
        point = solve_point_statics(a, loads, 5.7, 18.0)
        if abs(np.linalg.det(np.column_stack([pts[:, :2], np.ones(3)]))) < 50:
            continue  # nearly collinear
        p = AreaParams(mu=50.0, radius=1e-3)
        v = evaluate_area(pts, np.tile(UP, (3, 1)), com, loads, p, 18.0)[0]
        t_point = point.threshold[0, 0]
        t_area = v.lp.capacity if v.lp.feasible_at_zero else 0.0
        assert (t_point >= 18.0) == v.lp_holds
        if np.isfinite(t_point):
            assert t_area == pytest.approx(t_point, rel=1e-3, abs=1e-3)
        agree += 1
    assert agree >= 15


@given(
    seed=st.integers(0, 10_000),
    n=st.sampled_from([2, 3, 4]),
    press=st.floats(0.0, 40.0),
    tilt=st.floats(0.0, 0.4),
)
def test_admissible_compliance_implies_lp_feasible(seed, n, press, tilt):
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-80, 80, (n, 2)), rng.uniform(0, 5, n)])
    nrm = np.column_stack([rng.normal(0, tilt, (n, 2)), np.ones(n)])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    com = np.array([*rng.uniform(-30, 30, 2), 30.0])
    axis = rng.normal(size=3)
    loads = loads_for(float(rng.uniform(0.1, 1.5)), com, [*rng.uniform(-90, 90, 2), 60], axis, torque=float(rng.uniform(-200, 200)))
    p = AreaParams(ring_points=8, facets=6)
    ring = make_ring(pts, nrm, p.radius, p.ring_points)
    g, vac = contact_generators(ring, com, p)
    w0, w1 = screw_wrenches(loads, 0)
    comp = compliance(ring, com, p, w0, w1)
    if comp.holds_at_zero and comp.threshold >= press:
        assert lp_feasible(g, w0 + vac + press * w1)
        assert lp_feasible(g, w0 + vac)


def test_area_model_chooses_the_plan_and_both_verdicts_are_kept(casing_part):
    from vacfix.config import Config
    from vacfix.examples import CASING_SCREWS
    from vacfix.io.plan_file import plan_dict
    from vacfix.plan import plan

    paper = plan(casing_part, CASING_SCREWS, config=Config(model="point"), search_budget=300_000)
    area = plan(casing_part, CASING_SCREWS, config=Config(model="area", area_shortlist=10), search_budget=300_000)
    # The paper's point model accepts two modules on the example; its least squares is no equilibrium there.
    assert paper.chosen_n == 2 and paper.chosen.holds_all
    assert not any(v.in_equilibrium for v in paper.chosen.verdicts)
    assert not paper.chosen.area_holds_all
    # The area model needs three, and every screw is held by an admissible distribution.
    assert area.chosen_n == 3 and area.chosen.area_holds_all
    data = plan_dict(paper)
    assert data["plan"]["model"] == "point"
    assert data["plan"]["disagreements"]
    assert all("lp_capacity_n" in s for s in data["configurations"]["2"]["area"])
