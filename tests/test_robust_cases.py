"""The set as load cases: the nominal case first, the vertices' worst never above any member's, the exact parameters."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from factories import CUP, random_scene
from vacfix.config import G
from vacfix.errors import ConfigError
from vacfix.inputs.screws import Screw
from vacfix.models.compliance import evaluate
from vacfix.models.loads import LoadCases, screw_loads
from vacfix.robust import UncertaintySet, robust_params, vertex_loads
from vacfix.robust.judge import case_thresholds, true_com_thresholds


def scene_screws(case) -> list[Screw]:
    s = case.scene
    return [Screw(str(k), s.screws[k], s.axes[k], float(s.torques[k])) for k in range(len(s.screws))]


def member_loads(mass, com, screw: Screw, m, delta, shift, axis) -> LoadCases:
    """One member of the set as a load case, written out from the physics (not from vertex_loads)."""
    w0 = np.zeros((1, 6))
    w0[0, :3] = (0.0, 0.0, -m * G)
    w0[0, 3:] = np.cross(delta, [0.0, 0.0, -m * G]) + screw.torque * axis
    r = screw.position + shift - com
    w1 = np.concatenate([axis, np.cross(r, axis)])[None]
    return LoadCases(w0, w1, np.zeros(1, dtype=np.int64), 1, np.array([np.linalg.norm(r)]))


def random_member(rng, uset: UncertaintySet, mass, screw: Screw):
    a = screw.axis
    m = mass * (1 + uset.mass_rel * rng.uniform(-1, 1))
    delta = rng.uniform(-1, 1, 3) * np.array(uset.com_mm)
    t1 = np.cross(a, [1.0, 0, 0]) if abs(a[0]) < 0.9 else np.cross(a, [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(a, t1)
    shift = uset.press_point_mm * (rng.uniform(-1, 1) * t1 + rng.uniform(-1, 1) * t2)
    phi = math.radians(uset.press_cone_deg) * math.sqrt(rng.uniform())
    psi = rng.uniform(0, 2 * np.pi)
    axis = math.cos(phi) * a + math.sin(phi) * (math.cos(psi) * t1 + math.sin(psi) * t2)
    return m, delta, shift, axis


def test_the_nominal_case_comes_first_and_equals_screw_loads():
    case = random_scene(3, n_screws=4)
    s = case.scene
    screws = scene_screws(case)
    vl = vertex_loads(s.mass_kg, s.com, screws, UncertaintySet())
    nominal = screw_loads(s.mass_kg, s.com, screws)
    first = np.flatnonzero(vl.nominal)
    assert first.tolist() == [int(np.flatnonzero(vl.loads.screw == k)[0]) for k in range(4)]
    np.testing.assert_allclose(vl.loads.w0[first], nominal.w0, atol=1e-12)
    np.testing.assert_allclose(vl.loads.w1[first], nominal.w1, atol=1e-12)
    np.testing.assert_allclose(vl.loads.arm[first], nominal.arm, atol=1e-12)


@pytest.mark.parametrize(("changes", "per_screw"), [
    ({}, 1 + 2 * 4 * 8 * 4),  # mass x COM corners x cone polygon x press-point corners
    ({"cone_sides": 4}, 1 + 2 * 4 * 4 * 4),
    ({"press_cone_deg": 0.0}, 1 + 2 * 4 * 4),
    ({"press_point_mm": 0.0, "press_cone_deg": 0.0}, 1 + 8),
    ({"com_shape": "ellipsoid"}, 1 + 2 * 8 * 8 * 4),
    ({"com_mm": (0.0, 0.0, 5.0), "press_point_mm": 0.0, "press_cone_deg": 0.0}, 1 + 2),  # z alone moves no load
])
def test_vertex_counts(changes, per_screw):
    screws = [Screw("a", np.array([10.0, 0, 50]), np.array([0, 0, -1.0]), 0.0)]
    vl = vertex_loads(0.5, np.zeros(3), screws, dataclasses.replace(UncertaintySet(), **changes))
    assert vl.cases_per_screw().tolist() == [per_screw]


def test_a_tool_torque_doubles_the_cone_vertices():
    screws = [Screw("a", np.array([10.0, 0, 50]), np.array([0, 0, -1.0]), 200.0)]
    assert vertex_loads(0.5, np.zeros(3), screws, UncertaintySet()).cases_per_screw().tolist() == [1 + 2 * 4 * 8 * 4 * 2]


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("shape", ["box", "ellipsoid"])
def test_no_member_of_the_set_is_worse_than_the_vertices(seed, shape):
    """Soundness: 150 random members per screw, each written out from the physics, never below the vertices' worst."""
    case = random_scene(500 + seed, n_candidates=8, n_screws=2, tilt=0.25)
    s = case.scene
    screws = scene_screws(case)
    uset = UncertaintySet(com_shape=shape, cone_sides=3 + seed % 3)
    prm = robust_params(CUP, uset)
    rng = np.random.default_rng(seed)
    sel = rng.choice(s.points.shape[0], 3, replace=False)
    pts, nrm = s.points[sel], s.normals[sel]
    vl = vertex_loads(s.mass_kg, s.com, screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))
    thr, _ = case_thresholds("compliance", pts, nrm, s.com, vl.loads, prm, CUP.f_max)
    for k, screw in enumerate(screws):
        worst = thr[vl.loads.screw == k].min()
        members = [random_member(rng, uset, s.mass_kg, screw) for _ in range(150)]
        if shape == "ellipsoid":  # keep the draws inside the ellipsoid
            members = [(m, d, sh, a) for m, d, sh, a in members if np.sum((d / np.array(uset.com_mm)) ** 2) <= 1]
        for m, delta, shift, axis in members:
            lc = member_loads(s.mass_kg, s.com, screw, m, delta, shift, axis)
            t = evaluate(pts, nrm, s.com, lc.w0, lc.w1, prm).threshold[0]
            assert t >= worst - 1e-9 * (1 + abs(worst))


@pytest.mark.parametrize("seed", range(4))
def test_inscribed_cases_are_members_and_never_below_the_sound_worst(seed):
    case = random_scene(600 + seed, n_candidates=8, n_screws=2)
    s = case.scene
    screws = scene_screws(case)
    uset = UncertaintySet(com_shape="ellipsoid" if seed % 2 else "box")
    inner = vertex_loads(s.mass_kg, s.com, screws, uset, inscribed=True)
    outer = vertex_loads(s.mass_kg, s.com, screws, uset)
    assert not inner.sound and outer.sound
    unit = np.linalg.norm(inner.axis, axis=1)
    np.testing.assert_allclose(unit, 1.0, atol=1e-12)
    assert inner.tilt_deg.max() <= uset.press_cone_deg + 1e-9
    assert outer.tilt_deg.max() > uset.press_cone_deg  # the circumscribing polygon reaches beyond the cone
    inside = (inner.com_shift[:, 0] / 10) ** 2 + (inner.com_shift[:, 1] / 10) ** 2 <= 1 + 1e-9 if seed % 2 else np.all(
        np.abs(inner.com_shift) <= np.array(uset.com_mm) + 1e-12, axis=1)
    assert np.all(inside)
    prm = robust_params(CUP, uset)
    sel = np.arange(3)
    lo, _ = case_thresholds("compliance", s.points[sel], s.normals[sel], s.com, outer.loads, prm, CUP.f_max)
    hi, _ = case_thresholds("compliance", s.points[sel], s.normals[sel], s.com, inner.loads, prm, CUP.f_max)
    for k in range(2):
        assert hi[inner.loads.screw == k].min() >= lo[outer.loads.screw == k].min() - 1e-9


def test_robust_params_take_the_exact_worst():
    u = UncertaintySet()
    p = robust_params(CUP, u)
    assert p.mu == 0.3
    assert p.k_normal == pytest.approx(0.7 * CUP.k_normal) and p.k_tangential == pytest.approx(0.7 * CUP.k_tangential)
    assert p.move_tol_mm == pytest.approx(1.0 - math.radians(1.0) * math.sqrt(10**2 + 10**2 + 5**2))
    assert robust_params(CUP, u, ratio=1.3).k_tangential == pytest.approx(0.7 * 1.3 * CUP.k_tangential)
    assert robust_params(CUP, u.only()) == CUP


def test_robust_params_refuse_a_mu_outside_the_range_and_a_com_region_beyond_the_tolerance():
    with pytest.raises(ConfigError, match=r"the plan's mu 0.8 lies outside the uncertainty set's mu_range \[0.3, 0.7\]: widen mu_range"):
        robust_params(dataclasses.replace(CUP, mu=0.8), UncertaintySet())
    with pytest.raises(ConfigError, match=r"a COM anywhere within 60 mm of the nominal one moves by more than the 1 mm tolerance"):
        robust_params(CUP, UncertaintySet(com_mm=(60.0, 0.0, 0.0)))


@pytest.mark.parametrize("seed", range(5))
def test_stiffness_scale_changes_only_the_motion_and_mu_only_loosens(seed):
    """Why the smallest scale and the smallest mu are the worst cases.

    The springs alone (the COM level with the contacts: no geometric stiffness) share
    the load the same way at any scale and only move more; gravity's geometric
    stiffness W h then weighs more against softer springs, which shifts the shares a
    little: softer is worse up to that shift (measured: at most 0.16 % better, in 20
    of 1,200 random configurations at scales 0.6 and 0.7).
    """
    case = random_scene(700 + seed, n_candidates=6, n_screws=3, tilt=0.3)
    s = case.scene
    sel = np.arange(3)
    soft = dataclasses.replace(CUP, k_normal=0.6 * CUP.k_normal, k_tangential=0.6 * CUP.k_tangential)
    level = np.array([*s.com[:2], s.points[sel, 2].mean()])  # mean lever 0
    a = evaluate(s.points[sel], s.normals[sel], level, case.loads.w0, case.loads.w1, CUP)
    b = evaluate(s.points[sel], s.normals[sel], level, case.loads.w0, case.loads.w1, soft)
    np.testing.assert_allclose(b.wrench0, a.wrench0, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.wrench1, a.wrench1, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.twist1, a.twist1 / 0.6, rtol=1e-9, atol=1e-12)
    a = evaluate(s.points[sel], s.normals[sel], s.com, case.loads.w0, case.loads.w1, CUP)
    b = evaluate(s.points[sel], s.normals[sel], s.com, case.loads.w0, case.loads.w1, soft)
    assert np.all(b.threshold <= a.threshold * 1.005 + 1e-9)
    last = np.zeros(3)
    for mu in (0.1, 0.3, 0.5, 0.7, 1.0):
        t = evaluate(s.points[sel], s.normals[sel], s.com, case.loads.w0, case.loads.w1, dataclasses.replace(CUP, mu=mu)).threshold
        assert np.all(t >= last - 1e-9)
        last = t


def test_the_lowered_move_tolerance_covers_the_true_com():
    """'moves' at the nominal COM with move_tol - tilt_tol |Δ| is never less safe than the motion of the true COM c + Δ."""
    binding = 0
    for seed in range(6):
        case = random_scene(800 + seed, n_candidates=6, n_screws=2, tilt=0.3)
        s = case.scene
        screws = scene_screws(case)
        uset = UncertaintySet(com_mm=(15.0, 10.0, 8.0))
        prm = robust_params(dataclasses.replace(CUP, k_normal=3.0, k_tangential=1.5), uset)  # soft: 'moves' binds
        sel = np.arange(3)
        vl = vertex_loads(s.mass_kg, s.com, screws, uset, inscribed=True)
        judged, limits = case_thresholds("compliance", s.points[sel], s.normals[sel], s.com, vl.loads, prm, CUP.f_max)
        true = true_com_thresholds(s.points[sel], s.normals[sel], s.com, vl, dataclasses.replace(prm, move_tol_mm=1.0), 8.0)
        binding += limits.count("moves")
        assert np.all(true >= judged - 1e-9)
    assert binding > 20  # the comparison is about the 'moves' limit
