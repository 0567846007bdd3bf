"""Monte-Carlo draws from the uncertainty set in MuJoCo: draws inside the set, seeded, and hold fractions on a tiny scene."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.robust import UncertaintySet, assess_robust_params
from vacfix.robust.cases import robust_params
from vacfix.sim.montecarlo import draw_members

CUP = CupModel(name="known", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
ANGLES = np.radians([90.0, 210.0, 330.0])
TRIANGLE = np.c_[40 * np.cos(ANGLES), 40 * np.sin(ANGLES), np.zeros(3)]
NORMALS = np.tile([0.0, 0.0, 1.0], (3, 1))
COM = np.array([0.0, 0.0, 15.0])
MASS = 0.5
SCREWS = [Screw("above", np.array([0.0, 0.0, 30.0]), np.array([0.0, 0.0, -1.0]), 0.0),
          Screw("far", np.array([-80.0, 0.0, 30.0]), np.array([0.0, 0.0, -1.0]), 0.0)]


@pytest.mark.parametrize("shape", ["box", "ellipsoid"])
def test_draws_lie_in_the_set_and_repeat_with_the_seed(shape):
    u = UncertaintySet(com_shape=shape)
    a = draw_members(u, 300, MASS, 0.5, 3, SCREWS, 7)
    b = draw_members(u, 300, MASS, 0.5, 3, SCREWS, 7)
    np.testing.assert_array_equal(a.com_shift, b.com_shift)
    np.testing.assert_array_equal(a.press_axis, b.press_axis)
    assert not np.array_equal(a.com_shift, draw_members(u, 300, MASS, 0.5, 3, SCREWS, 8).com_shift)
    assert np.all(np.abs(a.mass_kg / MASS - 1) <= 0.2)
    scaled = a.com_shift / np.array(u.com_mm)
    assert np.all(np.abs(scaled) <= 1) if shape == "box" else np.all(np.sum(scaled**2, axis=1) <= 1 + 1e-12)
    assert np.all((a.mu >= 0.3) & (a.mu <= 0.7))
    assert np.all((a.stiffness_scale >= 0.7) & (a.stiffness_scale <= 1.3))
    assert np.all(np.abs(a.placement) <= 1.0)
    down = np.array([0.0, 0.0, -1.0])
    np.testing.assert_allclose(np.linalg.norm(a.press_axis, axis=2), 1.0)
    assert np.degrees(np.arccos(np.clip(a.press_axis @ down, -1, 1))).max() <= 5.0 + 1e-9
    assert np.all(np.abs(a.press_shift @ down) < 1e-12) and np.all(np.abs(a.press_shift) <= 1.0 + 1e-12)


def test_exact_quantities_stay_exact():
    u = UncertaintySet().only("com")
    d = draw_members(u, 20, MASS, 0.45, 3, SCREWS, 0)
    assert np.all(d.mu == 0.45) and np.all(d.mass_kg == MASS) and np.all(d.placement == 0)
    np.testing.assert_array_equal(d.press_axis[:, 0], np.tile([0.0, 0.0, -1.0], (20, 1)))


def test_hold_fractions_beside_the_worst_case_verdict():
    """A few draws on a box on three cups: the screw above the COM holds in all of them (its worst case holds), the
    one far outside the support in none (it fails even nominally)."""
    pytest.importorskip("mujoco", reason="MuJoCo is the [sim] extra")
    from vacfix.sim import SimParams, monte_carlo

    u = UncertaintySet()
    e = np.array([0.1, 0.1, 0.03])
    inertia = MASS / 12 * np.diag([e[1] ** 2 + e[2] ** 2, e[0] ** 2 + e[2] ** 2, e[0] ** 2 + e[1] ** 2])
    fast = SimParams(settle_s=0.2, ramp_s=0.3, hold_s=0.1)
    res = monte_carlo(TRIANGLE, NORMALS, MASS, COM, inertia, SCREWS, CUP, u, 18.0, 4, seed=3, params=fast)
    assert res.n_draws == 4 and res.holds.shape == (4, 2)
    robust = assess_robust_params("compliance", TRIANGLE, NORMALS, COM, MASS, SCREWS, _params(), CUP.f_max_n, 18.0, u, polygon=False)
    above, far = robust.screws
    assert above.holds_worst and not far.holds_nominal
    assert res.fraction.tolist() == [1.0, 0.0]
    assert res.lower_bound()[0] < 1.0  # four draws prove little: the bound says so
    data = res.to_dict()
    assert data["screws"][1]["holds"] == 0 and len(data["screws"][1]["failures"]) == 3
    assert math.isclose(data["screws"][0]["fraction"], 1.0)


def _params():
    from vacfix.models.compliance import ComplianceParams

    p = ComplianceParams(radius=CUP.radius_mm, f_max=CUP.f_max_n, mu=0.5, k_normal=CUP.stiffness_normal_n_mm,
                         k_tangential=CUP.stiffness_tangential_n_mm)
    robust_params(p, UncertaintySet())  # the set is consistent with these parameters
    return p
