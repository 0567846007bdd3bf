"""The exact search against brute force on a separate code path, and its bound when stopped early."""

from __future__ import annotations

import math

import pytest

from factories import assert_is_the_optimum, clustered_scene, judge_of, oracle, random_scene, space_of
from vacfix.search.exact import search

CASES = ([("compliance", 3, s) for s in range(40)] + [("compliance", 2, s) for s in range(20)] + [("compliance", 4, s) for s in range(8)]
         + [("point", 3, s) for s in range(25)] + [("point", 2, s) for s in range(10)] + [("point", 4, s) for s in range(5)])


@pytest.mark.parametrize(("kind", "n", "seed"), CASES)
def test_search_equals_brute_force(kind: str, n: int, seed: int) -> None:
    size = {2: 14, 3: 10, 4: 9}[n]
    case = random_scene(1000 * n + seed, n_candidates=size, n_screws=3, z_spread=8.0 if seed % 4 else 70.0)
    best, thr, margin = oracle(case, kind, n)
    assert_is_the_optimum(search(space_of(case), judge_of(case, kind), n, seed=seed % 2 == 0), best, thr, margin)


@pytest.mark.parametrize(("kind", "n", "seed"), [("compliance", 3, s) for s in range(8)] + [("point", 3, s) for s in range(4)])
@pytest.mark.parametrize("budget", [1, 3, 10, 30])
def test_bound_when_stopped_early_is_never_below_the_optimum(kind: str, n: int, seed: int, budget: int) -> None:
    case = random_scene(7000 + seed, n_candidates=12, n_screws=3)
    best, thr, _ = oracle(case, kind, n)
    res = search(space_of(case), judge_of(case, kind), n, seed=False, max_expansions=budget)
    if best is None:
        return
    assert res.bound >= thr - 1e-6
    if res.config is not None:
        assert res.worst <= thr + 1e-6
        assert res.gap >= thr - res.worst - 1e-6  # the printed gap is never below the true gap


@pytest.mark.parametrize("seed", range(10))
def test_a_search_decided_below_the_press_only_stops_when_none_can_reach_it(seed: int) -> None:
    """decided_below: the search may stop early only once its bound is below the press; a press the
    optimum reaches is never ruled out, and the stated bound still covers the optimum."""
    case = random_scene(8100 + seed, n_candidates=14, n_screws=3)
    best, thr, _ = oracle(case, "compliance", 3)
    if best is None or not math.isfinite(thr):
        return
    for press in (0.5 * thr, 2.0 * thr + 1.0):
        res = search(space_of(case), judge_of(case, "compliance"), 3, seed=False, decided_below=press)
        assert res.bound >= thr - 1e-6
        if press <= thr:
            assert res.proven and tuple(res.config) == best  # reachable: it runs to the end
        else:
            assert res.bound < press or res.proven  # unreachable: ruled out (or proven first)


def test_distance_spacing_equals_brute_force() -> None:
    for seed in range(6):
        case = random_scene(90 + seed, n_candidates=11, n_screws=2)
        best, thr, _ = oracle(case, "compliance", 3, spacing="distance")
        res = search(space_of(case, spacing="distance"), judge_of(case, "compliance"), 3)
        assert (res.config is None and best is None) or tuple(res.config) == best


@pytest.mark.parametrize("seed", range(6))
def test_base_overlap_rule_equals_brute_force(seed: int) -> None:
    """Square bases that may not overlap, with no cell rule: the kernel's pairwise and node-box tests."""
    case = random_scene(300 + seed, n_candidates=12, n_screws=2)
    best, thr, _ = oracle(case, "compliance", 3, spacing="none", base_side=45.0)
    res = search(space_of(case, spacing="none", base_side=45.0), judge_of(case, "compliance"), 3)
    assert (res.config is None and best is None) or tuple(res.config) == best


@pytest.mark.parametrize(("n", "seed", "spread", "tilt"), [(n, s, sp, t) for n in (2, 3) for s in range(4)
                                                           for sp, t in ((1.0, 0.05), (3.0, 0.15), (6.0, 0.3))])
def test_search_equals_brute_force_on_clustered_candidates(n: int, seed: int, spread: float, tilt: float) -> None:
    """Cups in tight clusters: the search's groups hold several each, so it prunes on the group bounds
    (first order in the offsets, or the energy norm) down to the leaves, and must still find brute force's best."""
    case = clustered_scene(500 + seed, spread=spread, tilt=tilt)
    best, thr, margin = oracle(case, "compliance", n, spacing="none")
    assert_is_the_optimum(search(space_of(case, spacing="none"), judge_of(case, "compliance"), n, seed=seed % 2 == 0), best, thr, margin)


@pytest.mark.parametrize(("n", "seed"), [(n, s) for n in (2, 3) for s in range(4)])
def test_search_equals_brute_force_with_more_load_cases_than_the_group_bound_tries(n: int, seed: int) -> None:
    """Eight screws: the group bound of a tuple with an inner node tries only bounds.LAZY_CASES of the eight load
    cases (every case on a tuple of leaves), and the search must still find brute force's best and, stopped
    early, a bound no lower than it."""
    from vacfix.search.bounds import LAZY_CASES

    case = clustered_scene(800 + seed, per_cluster=6, spread=4.0, tilt=0.15, n_screws=8)
    assert case.loads.n_cases > LAZY_CASES
    best, thr, margin = oracle(case, "compliance", n, spacing="none")
    space, judge = space_of(case, spacing="none"), judge_of(case, "compliance")
    assert_is_the_optimum(search(space, judge, n, seed=seed % 2 == 0), best, thr, margin)
    for budget in (2, 10):
        res = search(space, judge, n, seed=False, max_expansions=budget)
        if best is not None:
            assert res.bound >= thr - 1e-6
