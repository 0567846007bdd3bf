"""The search's driver: heaps expanded side by side give the single heap's answer, the same every run."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

from factories import assert_is_the_optimum, clustered_scene, judge_of, oracle, random_scene, space_of
from vacfix.search import driver, kernels
from vacfix.search.exact import search
from vacfix.search.heap import make_state, pop, push, transfer


@pytest.fixture
def short_rounds(monkeypatch: pytest.MonkeyPatch) -> None:
    """Rounds of a few tuples, so that small scenes meet, share and balance many times."""
    monkeypatch.setattr(driver, "ROUND", 3)


CASES = ([("compliance", n, s) for n in (2, 3, 4) for s in range(6)] + [("point", n, s) for n in (2, 3) for s in range(4)])


@pytest.mark.parametrize(("kind", "n", "seed"), CASES)
def test_heaps_side_by_side_equal_brute_force(short_rounds: None, kind: str, n: int, seed: int) -> None:
    size = {2: 14, 3: 11, 4: 9}[n]
    case = random_scene(5100 * n + seed, n_candidates=size, n_screws=3)
    best, thr, margin = oracle(case, kind, n)
    assert_is_the_optimum(search(space_of(case), judge_of(case, kind), n, seed=False), best, thr, margin)


@pytest.mark.parametrize("seed", range(4))
def test_heaps_side_by_side_equal_brute_force_on_clustered_candidates(short_rounds: None, seed: int) -> None:
    case = clustered_scene(9300 + seed, spread=2.0, tilt=0.2)
    best, thr, _ = oracle(case, "compliance", 3)
    res = search(space_of(case), judge_of(case, "compliance"), 3, seed=False)
    assert res.proven and best is not None and res.config is not None
    assert tuple(res.config) == best
    assert res.worst == pytest.approx(thr, rel=1e-7, abs=1e-6)


@pytest.mark.parametrize("budget", [2, 7, 25])
def test_a_budget_stops_at_the_same_point_every_run_and_bounds_the_optimum(short_rounds: None, budget: int) -> None:
    case = random_scene(5300 + budget, n_candidates=12, n_screws=3)
    best, thr, _ = oracle(case, "compliance", 3)
    runs = [search(space_of(case), judge_of(case, "compliance"), 3, seed=False, max_expansions=budget) for _ in range(3)]
    first = runs[0]
    for res in runs[1:]:
        assert res.counts == first.counts
        assert res.bound == first.bound and res.worst == first.worst
        assert (res.config is None) == (first.config is None)
        if res.config is not None:
            assert tuple(res.config) == tuple(first.config)
    assert first.counts["expanded"] <= budget + driver.WORKERS - 1
    if best is not None:
        assert first.bound >= thr - 1e-6


def test_the_second_heap_takes_work_and_the_counts_repeat(short_rounds: None, monkeypatch: pytest.MonkeyPatch) -> None:
    """On a scene large enough to split, both heaps expand tuples, and two runs count the same."""
    case = random_scene(5400, n_candidates=40, n_screws=3)
    states_seen: list[list[int]] = []
    real_round = driver._round

    def spy(problem: kernels.Problem, states: list[kernels.State], steps: int) -> list[kernels.State]:
        out = real_round(problem, states, steps)
        states_seen.append([int(s.ist[kernels.POPPED]) for s in out])
        return out

    monkeypatch.setattr(driver, "_round", spy)
    a = search(space_of(case), judge_of(case, "compliance"), 3, seed=False)
    monkeypatch.setattr(driver, "_round", real_round)
    b = search(space_of(case), judge_of(case, "compliance"), 3, seed=False)
    assert a.proven and b.proven
    assert min(states_seen[-1]) > 0  # every heap did some of the work
    assert a.counts == b.counts
    assert tuple(a.config) == tuple(b.config)


def test_transfer_moves_the_best_tuples_with_their_keys() -> None:
    rng = np.random.default_rng(3)
    src, dst = make_state(1, 64), make_state(1, 64)
    keys = rng.uniform(0, 10, 40)
    for k, key in enumerate(keys):
        push(src, np.array([k, 0, 0, 0]), float(key), float(-key), 1.0, -1)
    push(dst, np.array([99, 0, 0, 0]), 5.0, -5.0, 1.0, -1)
    transfer(src, dst, 10)
    assert src.ist[kernels.SIZE] == 30 and dst.ist[kernels.SIZE] == 11
    nodes = np.zeros(4, dtype=np.int64)
    moved = []
    while dst.ist[kernels.SIZE]:
        key, margin = float(dst.heap_key[0, 0]), float(dst.heap_key[0, 1])
        pop(dst, nodes)
        moved.append(int(nodes[0]))
        assert margin == -key  # its keys came with it
        if nodes[0] != 99:
            assert key == keys[nodes[0]]
    top10 = set(np.argsort(-keys)[:10].tolist())
    assert set(moved) - {99} == top10
    assert float(src.heap_key[0, 0]) == pytest.approx(np.sort(keys)[-11])  # src keeps the rest, best first


def test_balance_gives_an_empty_heap_half_of_a_full_one() -> None:
    states = driver.spawn(make_state(1, 16))
    for k in range(12):
        push(states[0], np.array([k, 0, 0, 0]), float(k), 0.0, 1.0, -1)
    states = driver._balance(states)
    assert [int(s.ist[kernels.SIZE]) for s in states] == [6, 6]
    assert float(states[1].heap_key[0, 0]) == 11.0  # the best tuples went over
    assert driver.bound(states) == 11.0
    assert driver._balance(states)[0].ist[kernels.SIZE] == 6  # balanced: nothing moves


def test_one_thread_runs_the_states_in_turn_with_the_same_counts(short_rounds: None, monkeypatch: pytest.MonkeyPatch) -> None:
    """VACFIX_WORKERS=1 (a batch's workers): the same search, its states run one after the other."""
    case = random_scene(5500, n_candidates=30, n_screws=3)
    two = search(space_of(case), judge_of(case, "compliance"), 3, seed=False)
    monkeypatch.setenv("VACFIX_WORKERS", "1")
    assert driver.threads() == 1
    one = search(space_of(case), judge_of(case, "compliance"), 3, seed=False)
    assert one.counts == two.counts
    assert tuple(one.config) == tuple(two.config) and one.worst == two.worst


def test_a_forked_child_searches_with_its_own_threads(short_rounds: None) -> None:
    """A process forked after a search (a pool of workers started by the user's own code) does not
    wait on its parent's search threads, which it does not have."""
    import multiprocessing

    case = random_scene(5600, n_candidates=30, n_screws=3)
    parent = search(space_of(case), judge_of(case, "compliance"), 3, seed=False)
    if driver.threads() < 2:
        pytest.skip("one usable core: the search runs no second thread to lose")
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        child = pool.apply_async(_search_worst, (5600,)).get(timeout=120)
    assert child == parent.worst


def _search_worst(seed: int) -> float:
    case = random_scene(seed, n_candidates=30, n_screws=3)
    return search(space_of(case), judge_of(case, "compliance"), 3, seed=False).worst


def test_a_round_that_finishes_the_proof_is_a_proof_whatever_the_clock_says() -> None:
    """A search whose last round empties the heaps is proven, even if that round also ran past the time
    limit or left the bound below decided_below (small scenes finish in their first round)."""
    case = random_scene(5700, n_candidates=14, n_screws=3)
    full = search(space_of(case), judge_of(case, "compliance"), 2, seed=False)
    assert full.proven
    for kwargs in ({"time_limit_s": 1e-9}, {"time_limit_s": 100.0, "decided_below": 1e9}):
        res = search(space_of(case), judge_of(case, "compliance"), 2, seed=False, **kwargs)
        if res.counts == full.counts:  # it did all the work: then it is the proof
            assert res.proven and res.bound == full.bound and tuple(res.config) == tuple(full.config)


def test_no_admissible_configuration_is_proven_under_decided_below() -> None:
    """Four modules 112 mm apart on a small part: none is admissible (found only after a few expansions),
    and the search says so as a proof, not as 'stopped, none found'."""
    case = random_scene(5800, n_candidates=14, n_screws=3)
    space = dataclasses.replace(space_of(case, spacing="distance"), footprint=112.0)
    full = search(space, judge_of(case, "compliance"), 4, seed=False)
    assert full.config is None and full.proven and full.counts["expanded"] > 0
    res = search(space, judge_of(case, "compliance"), 4, seed=False, time_limit_s=100.0, decided_below=10.0)
    assert res.config is None
    assert res.proven and res.bound == -math.inf


def test_a_search_whose_best_holds_takes_the_lent_time_and_one_that_does_not_stops(short_rounds: None) -> None:
    """Out of its own time after one round: with lent time and a best found that holds at decided_below
    it runs on to the proof; without lent time, or when its best does not hold there, it stops."""
    case = random_scene(5904, n_candidates=80, n_screws=3)
    space, judge = space_of(case), judge_of(case, "compliance")
    full = search(space, judge, 3)
    assert full.proven and full.worst > 0 and full.counts["expanded"] > 100
    lent = search(space, judge, 3, time_limit_s=1e-9, decided_below=0.5 * full.worst, lent_s=100.0)
    assert lent.proven and lent.counts == full.counts and tuple(lent.config) == tuple(full.config)
    for kwargs in ({"decided_below": 0.5 * full.worst}, {"decided_below": full.worst + 1.0, "lent_s": 100.0},
                   {"lent_s": 100.0}):  # no decided_below (the largest n): nothing to borrow from
        res = search(space, judge, 3, time_limit_s=1e-9, **kwargs)
        assert not res.proven and res.counts["expanded"] < full.counts["expanded"] // 10, kwargs


def test_the_time_lent_to_a_smaller_n_is_half_of_what_the_larger_ones_would_get() -> None:
    from vacfix.config import Config
    from vacfix.selection import LEND, TimeShare, search_each_n

    given: dict[int, TimeShare] = {}

    def one(n: int, share: TimeShare) -> float:
        given[n] = share
        return 0.0

    search_each_n(Config(time_limit_s=3.5, n_min=2, n_max=3), one, lambda w: w)
    assert given[2].seconds == pytest.approx(1.0, abs=0.05) and given[2].decided_below == 18.0
    assert given[2].lent_s == pytest.approx(LEND * 2.5, abs=0.05)
    assert given[3].decided_below is None and given[3].lent_s == 0.0
    search_each_n(Config(time_limit_s=0.0, n_min=2, n_max=3), one, lambda w: w)
    assert given[2] == TimeShare(0.0, None, 0.0)  # to proof: nothing to lend


def test_a_search_that_four_modules_will_not_follow_gets_their_time(monkeypatch: pytest.MonkeyPatch) -> None:
    """With --nmax 4, four modules run only where fewer do not hold: once two hold, the 3-module search is the
    last and gets all the time left (it used to be shared as if four would follow)."""
    from vacfix import selection
    from vacfix.config import Config
    from vacfix.selection import TimeShare, search_each_n

    now = [100.0]
    monkeypatch.setattr(selection, "work_clock", lambda: now[0])
    for two_holds in (True, False):
        given: dict[int, TimeShare] = {}

        def one(n: int, share: TimeShare, two_holds: bool = two_holds, given: dict[int, TimeShare] = given) -> float:
            given[n] = share
            now[0] += share.seconds  # each search uses its whole share
            return 30.0 if (n == 2 and two_holds) else 5.0

        search_each_n(Config(time_limit_s=6.0, n_min=2, n_max=4), one, lambda w: w)
        assert given[2].seconds == pytest.approx(1.0) and given[2].decided_below == 18.0
        if two_holds:
            assert set(given) == {2, 3}
            assert given[3].seconds == pytest.approx(5.0) and given[3].decided_below is None
        else:
            assert set(given) == {2, 3, 4}
            assert given[3].seconds == pytest.approx(2.5) and given[3].decided_below == 18.0
            assert given[4].seconds == pytest.approx(2.5) and given[4].decided_below is None


@pytest.mark.parametrize("cores", [2, 1])
def test_heaps_run_in_turn_for_the_warm_up_child_count_as_side_by_side(monkeypatch: pytest.MonkeyPatch, cores: int) -> None:
    """While a first run's warm-up child holds the other core, the heaps run in turn on one thread; the time a
    second thread would have saved counts as compiling (the time limit's clock stands still for it), so a
    first run gets the rounds a later one gets. With one core (or VACFIX_WORKERS=1) nothing is credited."""
    from vacfix import _jit, _warmup

    states = driver.spawn(make_state(1, 16))
    for s in states:
        push(s, np.array([1, 0, 0, 0]), 1.0, 0.0, 1.0, -1)
    naps = iter([0.05, 0.12])

    def expand(problem: object, state: kernels.State, steps: int) -> int:
        time.sleep(next(naps))
        return kernels.STEPS

    monkeypatch.setattr(kernels, "expand", expand)
    monkeypatch.setattr(_warmup, "running", lambda: True)
    monkeypatch.setattr(driver, "cores_to_use", lambda: cores)
    before, t0 = _jit.compile_seconds(), time.perf_counter()
    driver._round(None, states, 10)  # type: ignore[arg-type]
    credited, took = _jit.compile_seconds() - before, time.perf_counter() - t0
    if cores == 1:
        assert credited == 0.0
    else:
        assert 0.05 <= credited <= took / 2  # the shorter state's time (a sleep is never shorter than asked)
