"""The exact search's group bounds: never below the exact judge of any configuration the group stands for.

The search equals brute force only if every bound it prunes with is a true upper bound. These tests
check that directly, node tuple by node tuple, on clustered candidates (cups a few millimetres apart
with tilted normals: the groups the search bounds near its leaves), against the exact judge of each
member configuration.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from factories import CUP, cluster_points
from vacfix._jit import jit
from vacfix.models.compliance import SCRATCH, ComplianceParams, judge_cases
from vacfix.models.linalg import inverse_spd
from vacfix.models.loads import LoadCases
from vacfix.search import exact, kernels, score
from vacfix.search import reference as ref
from vacfix.search.exact import Judge, SearchSpace
from vacfix.search.two_module import energy_bound, tilt_bound


def _scene(pts: np.ndarray, nrm: np.ndarray, com: np.ndarray, mass: float, scr: np.ndarray, ax: np.ndarray, torques: np.ndarray,
           cup: ComplianceParams = CUP) -> tuple[SearchSpace, Judge]:
    """The search space and compliance judge of candidates and screws (one load case per screw)."""
    lc = ref.loads(ref.Scene(pts, nrm, com, mass, scr, ax, torques))
    s = scr.shape[0]
    loads = LoadCases(np.array([x[0] for x in lc]), np.array([x[1] for x in lc]), np.arange(s), s, np.linalg.norm(scr - com, axis=1))
    space = SearchSpace(pts, nrm, np.zeros(pts.shape[0], dtype=np.int64), com, cup.radius, "disks", "none", 60.0, math.inf)
    return space, Judge("compliance", loads, cup, cup.f_max)


def _clustered(seed: int, spread: float, tilt: float) -> tuple[SearchSpace, Judge]:
    """Three clusters of four candidates around a COM, screws above; spread (mm) and tilt (rad) per cluster."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(0, 2 * np.pi) + np.array([0.0, 2.1, 4.2]) + rng.uniform(-0.3, 0.3, 3)
    centres = np.column_stack([np.cos(angles), np.sin(angles)]) * rng.uniform(25, 60, (3, 1))
    pts, nrm = cluster_points(rng, centres, 4, spread, tilt, 2.0)
    com = np.array([*rng.uniform(-5, 5, 2), rng.uniform(15, 60)])
    scr = np.column_stack([rng.uniform(-50, 50, (3, 2)), np.full(3, 70.0)])
    ax = rng.normal(size=(3, 3)) * 0.2 + [0, 0, -1]
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return _scene(pts, nrm, com, rng.uniform(0.3, 1.5), scr, ax, rng.uniform(-80, 80, 3))


def _members(p: kernels.Problem, nodes: tuple[int, ...]) -> list[np.ndarray]:
    """Every configuration of the tuple, as tree positions (distinct, increasing where a node repeats)."""
    ranges = [range(int(p.lo[a]), int(p.hi[a])) for a in nodes]
    out = []
    for pos in itertools.product(*ranges):
        if len(set(pos)) == len(pos) and all(pos[i] < pos[i + 1] for i in range(len(pos) - 1) if nodes[i] == nodes[i + 1]):
            out.append(np.array(pos, dtype=np.int64))
    return out


def _group_judge(p: kernels.Problem, nodes: tuple[int, ...]) -> float:
    """The judge alone over the group (the representative's matrices, the nodes' sizes): no tipping bound."""
    sel = np.array(nodes, dtype=np.int64)
    ksum, kinv, work = p.node_mat[sel].sum(axis=0), np.zeros((6, 6)), np.zeros((6, 6))
    assert inverse_spd(ksum, kinv, work) > 0.0
    out = np.zeros((p.w0.shape[0], 3))
    return float(judge_cases(kinv, p.node_wmap, sel, p.node_geo, p.w0, p.w1, np.arange(p.w0.shape[0]), p.prm, bar=-math.inf,
                             out=out, record=False, u_out=p.dummy3, w_out=p.dummy4, scratch=np.zeros(SCRATCH)))


@pytest.mark.parametrize(("seed", "spread", "tilt"), [(s, sp, t) for s in range(4) for sp, t in ((0.5, 0.01), (2.0, 0.05), (6.0, 0.15))])
def test_a_group_bound_is_never_below_any_of_its_configurations(seed: int, spread: float, tilt: float) -> None:
    space, judge = _clustered(seed, spread, tilt)
    p, _ = exact._problem(space, judge, 3, np.arange(space.points.shape[0]))
    state = kernels.make_state(judge.loads.n_cases, 64)
    small = [a for a in range(p.lo.shape[0]) if p.hi[a] - p.lo[a] <= 4]
    checked = tight = 0
    for nodes in itertools.combinations_with_replacement(small, 3):
        configs = _members(p, nodes)
        if not configs or len(configs) > 64:
            continue
        best = max(score._judge_exact(p, state, pos, -math.inf) for pos in configs)
        padded = np.zeros(4, dtype=np.int64)
        padded[:3] = nodes
        ub = kernels.bound(p, state, padded, -math.inf)
        assert ub >= best * (1 - 1e-9) - 1e-9, (nodes, ub, best)
        alone = _group_judge(p, nodes)
        assert alone >= best * (1 - 1e-9) - 1e-9, (nodes, alone, best)
        checked += 1
        tight += bool(math.isfinite(alone) and alone < 2 * best + 1.0)
    assert checked >= 20
    assert tight >= 1  # some bounds are close enough to their groups' best to mean something


def _twists(p: kernels.Problem, mats: np.ndarray, wmap: np.ndarray, geo: np.ndarray, sel: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kinv, twists, cup wrenches) of the compliance judge over the rows sel (a configuration, or a group's
    representative), every load case recorded."""
    kinv, work = np.zeros((6, 6)), np.zeros((6, 6))
    assert inverse_spd(mats[sel].sum(axis=0), kinv, work) > 0.0
    cases = p.w0.shape[0]
    u_out, w_out = np.zeros((cases, 2, 6)), np.zeros((cases, sel.size, 2, 6))
    judge_cases(kinv, wmap, sel, geo, p.w0, p.w1, np.arange(cases), p.prm, bar=-math.inf, out=np.zeros((cases, 3)), record=True,
                u_out=u_out, w_out=w_out, scratch=np.zeros(SCRATCH))
    return kinv, u_out, w_out


def _first_order_twist_bound(p: kernels.Problem, sel: np.ndarray, case: int, kinv: np.ndarray, u_out: np.ndarray,
                             w_out: np.ndarray) -> tuple[float, float] | None:
    """offsets.first_order's bound on the change of the twist per newton (mm, rad) over the group, set up as
    judge_cases sets it up; None where the group is too wide for its bounds (eta >= 0.5)."""
    from vacfix.models.compliance_core import cups_eta
    from vacfix.models.offsets import first_order
    from vacfix.models.softening import case_eta, lever_range, softening

    ell = p.prm[4]
    lev_c, lev_d = lever_range(sel, p.node_geo)
    weight = -p.w0[case, 2]
    sig_c, sig_d = weight * lev_c / ell**2, abs(weight) * lev_d / ell**2
    minv, bnd = np.zeros(3), np.zeros(6)
    assert softening(kinv, sig_c, minv)
    bnd[:3] = case_eta(kinv, cups_eta(kinv, sel, p.node_geo, p.prm), sig_c, sig_d, minv, p.prm)
    bnd[3], bnd[4], bnd[5] = sig_c, 1.0 + bnd[0] + max(sig_c + sig_d, 0.0) * bnd[1] * ell * ell, sig_d
    if bnd[0] >= 0.5:
        return None
    cw = np.zeros(48)
    for j in range(sel.size):
        cw[12 * j : 12 * j + 6], cw[12 * j + 6 : 12 * j + 12] = w_out[case, j, 0], w_out[case, j, 1]
    return first_order(kinv, sig_c, minv, p.node_wmap, sel, p.node_geo, u_out[case, 1].copy(), cw, 6, p.prm, bnd, weight,
                       np.zeros(72), np.zeros(36), np.zeros(24))


@pytest.mark.parametrize(("spread", "tilt"), [(2.0, 0.05), (6.0, 0.15), (12.0, 0.1)])
def test_the_first_order_twist_bound_holds_for_every_member(spread: float, tilt: float) -> None:
    """The part's twist per newton of every member configuration is within offsets.first_order's bounds
    (translation, rotation) of the representative's: its first-order change plus the remainder. Without the
    remainder, members of two of these scenes reach 1.25 times the bound; with it, at most 0.78 of it (and
    195 of 7,320 member cases over four seeds and these spreads fail without it)."""
    slack = []
    for seed in range(2):
        space, judge = _clustered(seed, spread, tilt)
        p, _ = exact._problem(space, judge, 3, np.arange(space.points.shape[0]))
        small = [a for a in range(p.lo.shape[0]) if p.hi[a] - p.lo[a] <= 4]
        for nodes in itertools.combinations(small, 3):
            configs = _members(p, nodes)
            if len(configs) < 2:
                continue
            sel = np.array(nodes, dtype=np.int64)
            kinv, u_rep, w_rep = _twists(p, p.node_mat, p.node_wmap, p.node_geo, sel)
            members = [_twists(p, p.mat, p.wmap, p.geo0, pos)[1] for pos in configs]
            for case in range(p.w0.shape[0]):
                bound = _first_order_twist_bound(p, sel, case, kinv, u_rep, w_rep)
                if bound is None:
                    continue
                for u_m in members:
                    d = u_m[case, 1] - u_rep[case, 1]
                    slack.append(max(np.linalg.norm(d[:3]) / bound[0], np.linalg.norm(d[3:]) / p.prm[4] / bound[1]))
    assert len(slack) >= 300
    assert max(slack) <= 1.0 + 1e-9, max(slack)
    assert float(np.median(slack)) > 0.05  # the bound is not vacuous: members reach a fair share of it


def _translated(seed: int, spread: float) -> tuple[SearchSpace, Judge]:
    """Three clusters of four cups that differ only by where they sit (same normals, same height), spread (mm) apart."""
    space, judge = _clustered(seed, 0.0, 0.0)
    rng = np.random.default_rng(100 + seed)
    pts = space.points.copy()
    nrm = space.normals.copy()
    for c in range(3):
        rows = slice(4 * c, 4 * c + 4)
        pts[rows, 2] = pts[4 * c, 2]
        nrm[rows] = nrm[4 * c]
        pts[rows, :2] = pts[4 * c, :2] + rng.uniform(-spread, spread, (4, 2))
    return SearchSpace(pts, nrm, space.cells, space.com, space.radius, "disks", "none", 60.0, math.inf), judge


def test_group_bounds_over_small_offsets_are_close_to_the_best_member() -> None:
    """Cups a millimetre apart change the forces by a few per cent, and so may the bound: the offsets are
    treated to first order, exactly (an energy norm of the whole change gave a median 11 % here, 4 % now)."""
    slack = []
    for seed in range(16):
        space, judge = _translated(seed, 1.0)
        p, _ = exact._problem(space, judge, 3, np.arange(space.points.shape[0]))
        state = kernels.make_state(judge.loads.n_cases, 64)
        leaves = [a for a in range(p.lo.shape[0]) if p.left[a] < 0 and p.hi[a] - p.lo[a] > 1]
        for nodes in itertools.combinations(leaves, 3):
            best = max(score._judge_exact(p, state, pos, -math.inf) for pos in _members(p, nodes))
            alone = _group_judge(p, nodes)
            assert alone >= best * (1 - 1e-9) - 1e-9
            if math.isfinite(best) and best > 1.0:
                slack.append(alone / best - 1.0)
    assert len(slack) >= 10
    assert float(np.median(slack)) < 0.06, sorted(slack)


def test_node_representatives_are_box_centres_with_a_unit_normal_even_where_normals_cancel() -> None:
    from vacfix.search.groups import centres
    from vacfix.search.tree import build_tree

    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [50.0, 0.0, 0.0], [51.0, 1.0, 0.0]])
    nrm = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.1, 1.0]])  # two walls facing each other
    tree = build_tree(pts, None)
    centre, normal = centres(tree, nrm)
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0)
    for node in range(tree.n_nodes):
        members = pts[tree.order[tree.lo[node] : tree.hi[node]]]
        assert np.linalg.norm(members - centre[node], axis=1).max() <= 0.5 * tree.diam[node] + 1e-12


def _two_clusters(seed: int, spread: float, tilt: float, lift: float, cup: ComplianceParams = CUP) -> tuple[SearchSpace, Judge]:
    """Two clusters of five candidates a few centimetres either side of the COM, tilted normals, screws
    off the clusters' line (the tilt about it is what two modules cannot hold); lift raises the COM."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, np.pi)
    centres = np.array([[np.cos(angle), np.sin(angle)], [-np.cos(angle), -np.sin(angle)]]) * rng.uniform(30, 70, (2, 1))
    pts, nrm = cluster_points(rng, centres, 5, spread, tilt, 3.0)
    com = np.array([*rng.uniform(-3, 3, 2), lift])
    scr = np.column_stack([rng.uniform(-60, 60, (4, 2)), np.full(4, lift + 20.0)])
    ax = rng.normal(size=(4, 3)) * 0.3 + [0, 0, -1]
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return _scene(pts, nrm, com, rng.uniform(0.3, 2.0), scr, ax, rng.uniform(-150, 150, 4), cup)


@jit
def _two_module_bounds(p: kernels.Problem, nodes: np.ndarray) -> tuple[float, float]:
    """(tilt bound, energy bound) of a tuple: kernels that only other kernels call (vacfix._jit.jit_internal)."""
    return tilt_bound(p, nodes), energy_bound(p, nodes)


@pytest.mark.parametrize(("seed", "spread", "tilt", "lift", "k_t"),
                         [(s, sp, t, h, k) for s in range(3) for sp, t, h in ((0.5, 0.0, 20.0), (3.0, 0.08, 40.0), (8.0, 0.2, 120.0))
                          for k in (15.0, 4.0, 45.0)])
def test_the_two_module_tilt_bound_is_never_below_any_of_its_configurations(seed: int, spread: float, tilt: float,
                                                                           lift: float, k_t: float) -> None:
    """Each member's tilt per newton is at least its press's moment about its own cups' line over the cups'
    bending and torsion (and gravity's softening): checked against the exact judge of every member, with
    cups whose torsion is as stiff as their bending (k_t = k_n / 2), softer and stiffer."""
    cup = ComplianceParams(radius=8.7, f_max=5.7, mu=0.5, k_normal=30.0, k_tangential=k_t)
    space, judge = _two_clusters(seed, spread, tilt, lift, cup)
    p, _ = exact._problem(space, judge, 2, np.arange(space.points.shape[0]))
    state = kernels.make_state(judge.loads.n_cases, 64)
    padded = np.zeros(4, dtype=np.int64)
    checked = tighter = 0
    for nodes in itertools.combinations_with_replacement(range(p.lo.shape[0]), 2):
        configs = _members(p, nodes)
        if not configs:
            continue
        best = max(score._judge_exact(p, state, pos, -math.inf) for pos in configs)
        padded[:2] = nodes
        ub, energy = _two_module_bounds(p, padded)
        assert ub >= best * (1 - 1e-9) - 1e-9, (nodes, ub, best)
        checked += 1
        tighter += bool(math.isfinite(ub) and ub < energy)
    assert checked >= 20
    assert tighter >= 1


def test_the_tilt_bound_over_a_flat_plate_is_close_to_the_best_pair() -> None:
    """Two modules on a flat plate fail by tilting about their line: over pairs of leaves (cups 3 mm apart)
    the bound is a median third above the best pair's press; the energy bound alone is about three times it."""
    xs, ys = np.meshgrid(np.arange(-60.0, 61.0, 3.0), np.arange(-30.0, 31.0, 3.0))
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    nrm = np.tile([0.0, 0.0, 1.0], (pts.shape[0], 1))
    com = np.array([0.0, 0.0, 25.0])
    scr = np.array([[-40.0, -20.0, 50.0], [30.0, 25.0, 50.0]])
    ax = np.tile([0.0, 0.0, -1.0], (2, 1))
    space, judge = _scene(pts, nrm, com, 0.8, scr, ax, np.zeros(2))
    p, _ = exact._problem(space, judge, 2, np.arange(pts.shape[0]))
    state = kernels.make_state(judge.loads.n_cases, 64)
    leaves = [a for a in range(p.lo.shape[0]) if p.left[a] < 0 and p.hi[a] - p.lo[a] > 1]
    rng = np.random.default_rng(3)
    padded = np.zeros(4, dtype=np.int64)
    tilt, energy = [], []
    for _ in range(400):
        a, b = sorted(rng.choice(leaves, 2, replace=False))
        best = max(score._judge_exact(p, state, pos, -math.inf) for pos in _members(p, (a, b)))
        padded[:2] = (a, b)
        if math.isfinite(best) and best > 0.05:
            ub, energy_ub = _two_module_bounds(p, padded)
            tilt.append(ub / best)
            energy.append(energy_ub / best)
    assert len(tilt) >= 100
    assert min(tilt) >= 1 - 1e-9
    assert float(np.median(tilt)) < 1.5, np.quantile(tilt, [0.1, 0.5, 0.9])
    assert float(np.median(energy)) > 2 * float(np.median(tilt)), (np.median(energy), np.median(tilt))
