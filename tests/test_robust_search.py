"""``--robust``: the exact search by the worst-case key against brute force on the reference code path.

The oracle scores every admissible configuration by the smallest threshold
over every load case of the set, each found by bisection on the limit
functions of :mod:`vacfix.search.reference` (its ``loads`` replaced by the
set's cases), and ranks them with its brute force (hull margin by scipy,
tie rule by indices).
"""

from __future__ import annotations

from unittest import mock

import numpy as np
import pytest

from factories import CUP, assert_is_the_optimum, random_scene, space_of
from vacfix.inputs.screws import Screw
from vacfix.robust import UncertaintySet, robust_judge, robust_params, search_robust, vertex_loads
from vacfix.search import reference as ref
from vacfix.search.exact import search
from vacfix.search.key import holds

USET = UncertaintySet(cone_sides=3, press_point_mm=0.0, com_mm=(8.0, 8.0, 4.0), mass_rel=0.2)
"""Small enough for the oracle: 1 + 2 x 4 x 3 = 25 cases per screw."""


def robust_oracle(case, kind: str, n: int, uset: UncertaintySet):
    s = case.scene
    screws = [Screw(str(k), s.screws[k], s.axes[k], float(s.torques[k])) for k in range(len(s.screws))]
    prm = robust_params(CUP, uset)
    vl = vertex_loads(s.mass_kg, s.com, screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))
    cases = list(zip(vl.loads.w0, vl.loads.w1))

    def score(combo):
        with mock.patch.object(ref, "loads", lambda _scene: cases):
            if kind == "compliance":
                return min(ref.compliance_thresholds(s, combo, prm.radius, prm.f_max, prm.mu, prm.k_normal, prm.k_tangential,
                                                     prm.move_tol_mm, prm.tilt_tol_deg))
            return min(ref.point_thresholds(s, combo, CUP.f_max))

    def admissible(combo):
        idx = list(combo)
        return np.ptp(s.points[idx, 2]) <= case.stroke and len({int(case.cells[i]) for i in idx}) == len(idx)

    best, thr, margin = ref.brute_force(s, n, score, CUP.radius, admissible)
    return best, thr, margin, vl, prm


SCENES = [("compliance", 3, s) for s in range(5)] + [("compliance", 2, s) for s in range(3)] + [("point", 3, s) for s in range(3)]


@pytest.mark.parametrize(("kind", "n", "seed"), SCENES)
def test_robust_search_equals_brute_force(kind, n, seed):
    case = random_scene(4200 + 10 * n + seed, n_candidates={2: 9, 3: 7}[n], n_screws=2, tilt=0.2)
    best, thr, margin, vl, prm = robust_oracle(case, kind, n, USET)
    space = space_of(case)
    res = search_robust(space, kind, vl, prm, CUP.f_max, n, seed=seed % 2 == 0, warm=0)
    out = res.outcome
    assert_is_the_optimum(out, best, thr, margin)
    if best is None:
        return
    # never a failing plan when one holds: the press the best configuration holds over the whole set
    for press in (5.0, 10.0, 18.0):
        if holds(thr, press):
            assert holds(out.worst, press)
    # the same answer from every load case at once
    full = search(space, robust_judge(kind, vl, prm, CUP.f_max), n)
    assert tuple(full.config) == best
    assert res.cases_used <= res.cases_total == vl.n_cases


def test_the_warm_start_on_a_lattice_finds_the_same_optimum():
    for seed in range(3):
        case = random_scene(4300 + seed, n_candidates=60, n_screws=3)
        s = case.scene
        screws = [Screw(str(k), s.screws[k], s.axes[k], float(s.torques[k])) for k in range(3)]
        uset = UncertaintySet()
        prm = robust_params(CUP, uset)
        vl = vertex_loads(s.mass_kg, s.com, screws, uset)
        space = space_of(case)
        cold = search_robust(space, "compliance", vl, prm, CUP.f_max, 3, warm=0)
        warm = search_robust(space, "compliance", vl, prm, CUP.f_max, 3, warm=25)
        assert warm.warm_rounds >= 1
        assert cold.outcome.proven and warm.outcome.proven
        assert tuple(cold.outcome.config) == tuple(warm.outcome.config)
        assert cold.outcome.worst == warm.outcome.worst
        # the first round of a cold start is a search on each screw's nominal case
        assert cold.rounds >= 1 and cold.cases_used < vl.n_cases


def test_a_search_stopped_after_one_round_keeps_a_sound_bound():
    stopped = 0
    for seed in range(3):
        case = random_scene(4400 + seed, n_candidates=7, n_screws=2, tilt=0.2)
        best, thr, _, vl, prm = robust_oracle(case, "compliance", 3, USET)
        res = search_robust(space_of(case), "compliance", vl, prm, CUP.f_max, 3, max_rounds=1, warm=0).outcome
        assert best is not None
        assert res.bound >= thr - 1e-6
        assert res.worst <= thr + 1e-6  # the configuration's key is its key over every case
        stopped += not res.proven
    assert stopped  # one round on the nominal cases is not enough: the rounds matter
