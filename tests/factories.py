"""Synthetic planning scenes for the model and search tests (one generator, seeded)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from numpy.typing import NDArray

from vacfix.models.compliance import ComplianceParams
from vacfix.models.loads import LoadCases
from vacfix.search import reference as ref
from vacfix.search.constraints import cell_of
from vacfix.search.exact import Judge, SearchOutcome, SearchSpace

CUP = ComplianceParams(radius=8.7, f_max=5.7, mu=0.5, k_normal=30.0, k_tangential=15.0)
"""The SGB-10 cup with the default compliance."""


@dataclass(frozen=True)
class SceneCase:
    """A random scene and everything the search and the oracle need."""

    scene: ref.Scene
    loads: LoadCases
    cells: np.ndarray
    stroke: float


def random_scene(seed: int, n_candidates: int = 14, n_screws: int = 3, tilt: float = 0.15, z_spread: float = 8.0,
                 stroke: float = 50.0, mass_kg: float = 0.5) -> SceneCase:
    """Candidates on a 160 x 160 mm patch with tilted normals, screws above, a COM near the middle."""
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-80, 80, (n_candidates, 2)), rng.uniform(0, z_spread, n_candidates)])
    nrm = rng.normal(size=(n_candidates, 3)) * tilt + [0, 0, 1]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    com = np.array([*rng.uniform(-20, 20, 2), 30.0])
    scr = np.column_stack([rng.uniform(-60, 60, (n_screws, 2)), np.full(n_screws, 60.0)])
    ax = rng.normal(size=(n_screws, 3)) * 0.2 + [0, 0, -1]
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    tq = rng.uniform(-100, 100, n_screws)
    scene = ref.Scene(pts, nrm, com, mass_kg, scr, ax, tq)
    lc = ref.loads(scene)
    loads = LoadCases(np.array([x[0] for x in lc]), np.array([x[1] for x in lc]), np.arange(n_screws), n_screws,
                      np.linalg.norm(scr - com, axis=1))
    c = cell_of(pts[:, :2], pts[:, :2].min(axis=0), 60 / np.sqrt(2))
    return SceneCase(scene, loads, c[:, 0] * 1000 + c[:, 1], stroke)



def cluster_points(rng: np.random.Generator, centres: NDArray[np.float64], per: int, spread: float, tilt: float,
                   height: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """per candidates around each XY centre within spread (mm), z in [0, height], their unit normals tilted
    (by about tilt rad) about a normal of the cluster's own, itself about tilt from +Z."""
    pts, nrm = [], []
    for c in centres:
        base = rng.normal(size=3) * tilt + [0, 0, 1]
        for _ in range(per):
            pts.append([*(c + rng.uniform(-spread, spread, 2)), rng.uniform(0, height)])
            nrm.append(base + rng.normal(size=3) * tilt * 0.3)
    nrm_a = np.array(nrm)
    return np.array(pts), nrm_a / np.linalg.norm(nrm_a, axis=1, keepdims=True)


def clustered_scene(seed: int, clusters: int = 3, per_cluster: int = 5, spread: float = 3.0, tilt: float = 0.15,
                    z_spread: float = 4.0, n_screws: int = 3) -> SceneCase:
    """Candidates in a few tight clusters (spread mm): the search's groups then hold several cups each,
    which is where its group bounds are tested (random_scene's candidates are mostly alone in theirs)."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(0, 2 * np.pi) + np.arange(clusters) * 2 * np.pi / clusters + rng.uniform(-0.3, 0.3, clusters)
    centres = np.column_stack([np.cos(angles), np.sin(angles)]) * rng.uniform(30, 70, (clusters, 1))
    pts_a, nrm_a = cluster_points(rng, centres, per_cluster, spread, tilt, z_spread)
    com = np.array([*rng.uniform(-10, 10, 2), rng.uniform(20, 50)])
    scr = np.column_stack([rng.uniform(-60, 60, (n_screws, 2)), np.full(n_screws, 60.0)])
    ax = rng.normal(size=(n_screws, 3)) * 0.2 + [0, 0, -1]
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    scene = ref.Scene(pts_a, nrm_a, com, rng.uniform(0.3, 1.2), scr, ax, rng.uniform(-100, 100, n_screws))
    lc = ref.loads(scene)
    loads = LoadCases(np.array([x[0] for x in lc]), np.array([x[1] for x in lc]), np.arange(n_screws), n_screws,
                      np.linalg.norm(scr - com, axis=1))
    return SceneCase(scene, loads, np.arange(pts_a.shape[0]), 50.0)


def space_of(case: SceneCase, spacing: str = "cells", hull: str = "disks", base_side: float = 0.0) -> SearchSpace:
    s = case.scene
    return SearchSpace(s.points, s.normals, case.cells, s.com, CUP.radius, hull, spacing, 60.0, case.stroke, base_side)


def judge_of(case: SceneCase, kind: str) -> Judge:
    return Judge(kind, case.loads, CUP, CUP.f_max)


def oracle(case: SceneCase, kind: str, n: int, spacing: str = "cells", base_side: float = 0.0) -> tuple[tuple[int, ...] | None, float, float]:
    """The brute-force optimum on the reference code path."""
    s = case.scene

    def score(combo):
        if kind == "compliance":
            return min(ref.compliance_thresholds(s, combo, CUP.radius, CUP.f_max, CUP.mu, CUP.k_normal, CUP.k_tangential, 1.0, 1.0))
        return min(ref.point_thresholds(s, combo, CUP.f_max))

    def admissible(combo):
        idx = list(combo)
        if np.ptp(s.points[idx, 2]) > case.stroke:
            return False
        xy = s.points[idx, :2]
        for a in range(len(idx)):
            for b in range(a + 1, len(idx)):
                if np.all(np.abs(xy[a] - xy[b]) < base_side):
                    return False  # overlapping magnetic bases
        if spacing == "cells":
            return len({int(case.cells[i]) for i in idx}) == len(idx)
        if spacing == "none":
            return True
        return all(np.hypot(*(xy[a] - xy[b])) >= 60.0 - 1e-9 for a in range(len(idx)) for b in range(a + 1, len(idx)))

    return ref.brute_force(s, n, score, CUP.radius, admissible)


def assert_is_the_optimum(res: SearchOutcome, best: tuple[int, ...] | None, thr: float, margin: float) -> None:
    """A finished search's outcome is the brute-force optimum (configuration, worst press, margin)."""
    assert res.proven
    if best is None:
        assert res.config is None
        return
    assert res.config is not None and tuple(res.config) == best
    assert res.worst == pytest.approx(thr, rel=1e-7, abs=1e-6) or (math.isinf(thr) and math.isinf(res.worst))
    assert res.margin == pytest.approx(margin, abs=1e-5)
