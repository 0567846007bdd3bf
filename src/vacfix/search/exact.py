"""The exact search: the optimum of SPEC's key over every admissible configuration.

One search serves both judges (the compliance model of the default profile
and the paper's point model). It

1. seeds an incumbent from a coarse lattice of the candidates (an exact
   search over a subsample, which is itself a set of real configurations)
   and improves it by moving one module at a time to neighbouring
   candidates;
2. runs the best-first branch and bound of :mod:`vacfix.search.kernels` over
   node tuples of a k-d tree, on two heaps side by side in short compiled
   rounds (:mod:`vacfix.search.driver`), so that both cores work, progress is
   reported, the time limit holds and Ctrl-C is answered within a fraction
   of a second;
3. returns the best configuration and a proven upper bound on the worst
   press of any configuration: equal to it when the search ran to the end
   (proof complete), above it by the printed gap when the time limit
   stopped it. Candidates are never thinned.
"""

from __future__ import annotations

import math
from contextlib import suppress
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from vacfix import _warmup
from vacfix.models.compliance import GEO, ComplianceParams, candidate_matrices, exact_geo, scale_loads
from vacfix.models.loads import LoadCases
from vacfix.models.point import candidate_columns
from vacfix.search import driver, kernels, two_module
from vacfix.search.constraints import DISKS, OFFSETS
from vacfix.search.driver import Deadline, Progress
from vacfix.search.groups import centres, compliance_groups, lattice, medoids, node_min, pairs
from vacfix.search.heap import transfer
from vacfix.search.tree import build_tree

COUNTS = (("bounded", kernels.BOUNDED), ("pruned", kernels.PRUNED), ("leaf_groups", kernels.LEAVES), ("considered", kernels.CONFIGS),
          ("scored", kernels.EVALUATED), ("expanded", kernels.POPPED))
"""The search's counters as the outcome names them, summed over the driver's states."""

HEAP_START = 1 << 18
"""Initial heap capacity (node tuples); it doubles when full."""
SEED_EXPANSIONS = 20_000
"""Work of the coarse-lattice seed search (node tuples expanded), the same on every machine."""


@dataclass(frozen=True)
class SearchSpace:
    """The candidates and the rules a configuration must satisfy."""

    points: NDArray[np.float64]
    """(C, 3) contact candidates (mm)."""
    normals: NDArray[np.float64]
    """(C, 3) the judge's contact normals (into the part)."""
    cells: NDArray[np.int64]
    """(C,) cell label of each candidate (used with spacing 'cells')."""
    com: NDArray[np.float64]
    """(3,) centre of mass (mm)."""
    radius: float
    """Cup radius (mm): the support region's disks."""
    hull_rule: str = "disks"
    """'disks' or 'offsets' (the paper's ±r·n points)."""
    spacing: str = "cells"
    """'cells' (one module per cell), 'distance' (XY distance >= footprint) or 'none'."""
    footprint: float = 60.0
    """Smallest XY distance between modules for spacing 'distance' (mm)."""
    stroke: float = math.inf
    """Largest z-spread of the contacts that one table height can serve (mm)."""
    base_side: float = 0.0
    """Side of the square magnetic bases centred under the cups (mm): no two may overlap (0: not checked)."""


@dataclass(frozen=True)
class Judge:
    """Which model ranks configurations, with its parameters."""

    kind: str
    """'compliance' (the default profile's judge) or 'point' (the paper's)."""
    loads: LoadCases
    """The load cases; a configuration's key uses the worst of them."""
    compliance: ComplianceParams | None = None
    """Parameters of the compliance judge."""
    f_max: float = 5.7
    """The point judge's suction limit (N)."""


@dataclass(frozen=True)
class SearchOutcome:
    """The best configuration of n modules, and how sure the search is."""

    n: int
    config: NDArray[np.int64] | None
    """(n,) candidate indices, sorted; None when no configuration is admissible."""
    worst: float
    """Its worst screw's first-limit press (N); -inf when none."""
    margin: float
    """Its COM margin (mm)."""
    bound: float
    """Proven upper bound on the worst press of any admissible configuration (N)."""
    proven: bool
    """The search ran to the end: config is the exact optimum of the key."""
    time_s: float
    """Wall time of the search (s)."""
    counts: dict[str, int] = field(default_factory=dict)
    """Node tuples bounded and pruned, leaf tuples, configurations considered and scored."""

    @property
    def gap(self) -> float:
        """bound - worst (N): 0 when proven."""
        if self.config is None:
            return 0.0 if self.proven else math.inf
        return 0.0 if self.proven else max(0.0, self.bound - self.worst)


def _problem(space: SearchSpace, judge: Judge, n: int, subset: NDArray[np.int64]) -> tuple[kernels.Problem, NDArray[np.int64]]:
    """The kernels' static data for the candidates in subset; also the tree order (into subset)."""
    pts = space.points[subset]
    nrm = space.normals[subset]
    cells = space.cells[subset] if space.spacing == "cells" else None
    tree = build_tree(pts, cells)
    c = pts.shape[0]
    loads = judge.loads
    if judge.kind == "compliance":
        assert judge.compliance is not None
        kp = judge.compliance
        prm = kp.vector()
        k, h = candidate_matrices(pts, nrm, space.com, kp)
        mat, wmap = k[tree.order], h[tree.order]
        rep_pts, rep_nrm = centres(tree, nrm)
        node_mat, node_wmap = candidate_matrices(rep_pts, rep_nrm, space.com, kp)
        node_geo = compliance_groups(tree, pts, nrm, rep_pts, rep_nrm, kp, space.com)
        geo0 = exact_geo(pts[tree.order], space.com)
        w0, w1 = scale_loads(loads.w0, kp.ell), scale_loads(loads.w1, kp.ell)
        k_trans = max(kp.k_normal, kp.k_tangential)
        k_rot = max(kp.k_bending, kp.k_torsion)
        cols_t = np.zeros((c, 6))
        node_cols = np.zeros((tree.n_nodes, 6))
    else:
        rep = medoids(tree, pts)  # the point judge's representatives are members
        prm = np.zeros(11)
        prm[0] = judge.f_max
        cols = candidate_columns(pts, nrm, space.com)
        mat = np.zeros((c, 1, 1))
        wmap = cols[tree.order][:, :, None]
        node_mat = np.zeros((tree.n_nodes, 1, 1))
        node_wmap = cols[rep][:, :, None]
        node_geo = np.zeros((tree.n_nodes, 3))
        geo0 = np.zeros((c, GEO))
        node_of, member = pairs(tree)
        np.maximum.at(node_geo[:, 0], node_of, np.linalg.norm(cols[member] - cols[rep[node_of]], axis=1))
        w0, w1 = -loads.w0, -loads.w1
        k_trans = k_rot = 0.0
        cols_t = np.ascontiguousarray(cols[tree.order])
        node_cols = np.ascontiguousarray(cols[rep])
    angles = 2 * np.pi * np.arange(16) / 16
    problem = kernels.Problem(
        n=n,
        judge=kernels.COMPLIANCE if judge.kind == "compliance" else kernels.POINT,
        lo=tree.lo, hi=tree.hi, left=tree.left, right=tree.right, cell=tree.cell, box=tree.box, diam=tree.diam,
        pts=pts[tree.order], cand_cell=(space.cells[subset][tree.order] if cells is not None else np.zeros(c, dtype=np.int64)),
        orig=subset[tree.order],
        mat=mat, wmap=wmap, geo0=geo0, node_mat=node_mat, node_wmap=node_wmap, node_geo=node_geo,
        node_nz_min=node_min(tree, nrm[:, 2]),
        w0=np.ascontiguousarray(w0), w1=np.ascontiguousarray(w1), w0_raw=np.ascontiguousarray(loads.w0),
        w1_raw=np.ascontiguousarray(loads.w1),
        arm=np.asarray(loads.arm, dtype=np.float64),
        prm=prm, k_trans=float(k_trans), k_rot=float(k_rot),
        com=np.asarray(space.com, dtype=np.float64), radius=float(space.radius),
        hull_rule=DISKS if space.hull_rule == "disks" else OFFSETS,
        spacing={"cells": kernels.CELLS, "distance": kernels.DISTANCE}.get(space.spacing, kernels.NO_SPACING),
        footprint=float(space.footprint), stroke=float(space.stroke), base_side=float(space.base_side),
        dirs=np.column_stack([np.cos(angles), np.sin(angles)]),
        cand_nz=np.ascontiguousarray(nrm[tree.order, 2]),
        cols=cols_t, node_cols=node_cols, node_eta=np.ascontiguousarray(node_geo[:, 0]), zero1=np.zeros(c),
        dummy3=np.zeros((1, 1, 1)),
        dummy4=np.zeros((1, 1, 1, 1)),
    )
    return problem, tree.order


def _ready_to_start(problem: kernels.Problem, state: kernels.State) -> None:
    """On a first run, compile what the warm-up child does not while it compiles the scoring of a
    configuration (see :mod:`vacfix._warmup`; a kernel both compile at once is compiled twice), then
    wait for it.

    Called here from Python (on the root tuple), with the same types as from the search's kernels: the
    main loop (which calls the group bound and the scoring through pointers, so needs neither compiled),
    the heaps' balancing and the two-module bounds, then the group bound once the child has cached the
    parts it shares."""
    if _warmup.running():
        kernels.compile_expand(problem, state)
        spare = kernels.make_state(state.out.shape[0], 4)  # the driver's balancing, on heaps of its own
        transfer(spare, kernels.make_state(state.out.shape[0], 4), 1)
        if problem.judge == kernels.COMPLIANCE:
            two_module.compile_two_module(problem)
        _warmup.wait("parts")
        with np.errstate(all="ignore"), suppress(ArithmeticError):
            kernels.offer(problem, kernels.make_state(state.out.shape[0], 4), np.zeros(4, dtype=np.int64))
    _warmup.wait("judge")


def search(
    space: SearchSpace,
    judge: Judge,
    n: int,
    time_limit_s: float = 0.0,
    progress: Progress | None = None,
    *,
    seed: bool = True,
    max_expansions: int | None = None,
    decided_below: float | None = None,
    lent_s: float = 0.0,
) -> SearchOutcome:
    """The best n-module configuration by SPEC's key (see :mod:`vacfix.search.key`).

    Args:
        space: the candidates and the admissibility rules.
        judge: the model and its load cases.
        n: number of modules (1-4).
        time_limit_s: stop after this long with the best found and a proven
            bound (0: run to proof).
        progress: called with a line about every second.
        seed: start from a coarse-lattice search and local moves (off: the
            plain branch and bound, for tests).
        decided_below: stop as soon as the bound falls below this press (N): no configuration
            can hold there, which is all the selection needs to know of this n (the plan then
            states the best found and the bound, not a proven optimum).
        lent_s: with ``decided_below``, more time the search takes when its own is up and its
            best found holds at that press: this n is then the plan's, and the larger n's the
            time is lent from no longer decide it.
        max_expansions: stop after about this many node tuples expanded (for
            tests of the early-stop bound; None: no such limit).
    """
    deadline = Deadline(time_limit_s, lent_s)  # the driver borrows only under decided_below
    c = space.points.shape[0]
    label = f"{n}-module search"
    if c < n:
        return SearchOutcome(n, None, -math.inf, -math.inf, -math.inf, True, deadline.elapsed(), {})
    everything = np.arange(c, dtype=np.int64)
    problem, order = _problem(space, judge, n, everything)
    state = kernels.make_state(judge.loads.n_cases, HEAP_START)
    _ready_to_start(problem, state)
    if seed and c > 60:
        _seed(space, judge, n, problem, state, order, deadline)
    kernels.start(problem, state)
    states, proven = driver.run(problem, driver.spawn(state), deadline, progress, label, max_expansions, decided_below)
    state = states[0]  # every state holds the best incumbent
    found = bool(state.ist[kernels.FOUND])
    counts = {name: driver.total(states, field) for name, field in COUNTS}
    if not found:
        return SearchOutcome(n, None, -math.inf, -math.inf, -math.inf if proven else math.inf, proven, deadline.elapsed(), counts)
    config = np.sort(state.inc_ids[:n].copy())
    worst, margin = float(state.inc_key[0]), float(state.inc_key[1])
    bound = worst if proven else driver.bound(states)
    return SearchOutcome(n, config, worst, margin, bound, proven, deadline.elapsed(), counts)


SEED_ENUMERATED = {1: 200, 2: 60, 3: 30, 4: 16}
"""Lattice sizes whose every n-subset is scored when the seed's sub-search found no configuration."""


def _positions(order: NDArray[np.int64]) -> NDArray[np.int64]:
    """Tree position of each candidate (the inverse of the tree order)."""
    pos_of = np.empty(order.size, dtype=np.int64)
    pos_of[order] = np.arange(order.size)
    return pos_of


def _enumerate_lattice(space: SearchSpace, n: int, problem: kernels.Problem, state: kernels.State, order: NDArray[np.int64]) -> None:
    """Every n-subset of a small lattice, scored: an incumbent where best-first found none in its budget.

    Where every configuration's bound is 'never fails' (a flat part under light screws), best-first
    order expands the largest node tuples first and can reach no leaf for a long time; a few thousand
    spread-out configurations give it a bar to prune against."""
    small = lattice(space.points, SEED_ENUMERATED[n])
    pos = _positions(order)[small]
    for combo in combinations(range(small.size), n):
        kernels.consider(problem, state, pos[list(combo)])


def _seed(space: SearchSpace, judge: Judge, n: int, problem: kernels.Problem, state: kernels.State, order: NDArray[np.int64],
          deadline: Deadline) -> None:
    """A first incumbent: the exact optimum over a coarse lattice, then local moves."""
    c = space.points.shape[0]
    sub = lattice(space.points, 120 if n <= 3 else 40)
    if sub.size >= n and sub.size < c:
        sub_problem, _ = _problem(space, judge, n, sub)
        sub_state = kernels.make_state(judge.loads.n_cases, 1 << 16)
        kernels.start(sub_problem, sub_state)
        # A fixed amount of work, so that the first incumbent does not depend on the machine's speed.
        sub_states, _ = driver.run(sub_problem, driver.spawn(sub_state), Deadline(0.0), None, "seed", max_expansions=SEED_EXPANSIONS)
        sub_state = sub_states[0]
        if sub_state.ist[kernels.FOUND]:
            kernels.consider(problem, state, _positions(order)[sub_state.inc_ids[:n]])
    if not state.ist[kernels.FOUND]:
        _enumerate_lattice(space, n, problem, state, order)
    if not state.ist[kernels.FOUND]:
        return
    # Neighbours within a few lattice steps, as tree positions.
    pts = problem.pts
    tree = cKDTree(pts[:, :2])
    side = float(np.sqrt(np.prod(np.maximum(np.ptp(pts[:, :2], axis=0), 1e-9)) / max(sub.size, 1)))
    lists = tree.query_ball_point(pts[:, :2], r=1.5 * side)
    ptr = np.zeros(c + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(x) for x in lists])
    nbr = np.fromiter((j for x in lists for j in sorted(x)), dtype=np.int64, count=int(ptr[-1]))
    kernels.refine(problem, state, ptr, nbr, 20)
