"""What ``--robust`` costs: the robust search (worst-case key over the uncertainty set) against the nominal one.

    python benchmarks/robust_cases.py            # every row; prints a Markdown table
    python benchmarks/robust_cases.py --quick    # the small rows only
    python benchmarks/robust_cases.py --json out.json

Rows, each run to proof (time limit 0), one after the other in this process:

- synthetic scenes (candidates on a 160 x 160 mm patch, tilted normals, 5 screws, as
  ``tests/factories.random_scene`` builds them, with more candidates): the nominal
  search, ``vacfix.robust.search_robust`` (constraint generation, warm-started on a
  lattice) and, on the small rows, the plain search on every load case at once
  (``robust_judge``);
- the bundled example's whole plan (SGB-10 at 30/15 N/mm, 2 and 3 modules): the
  nominal plan's wall time, and the robust plan's = the same plan with its searches
  replaced by the robust ones, plus the robust assessment of the chosen configuration.

Wall times depend on the machine's load (it is shared); the node tuples bounded
(``bounded``, summed over every round) do not, and are printed beside them.
Target: the robust plan at most 3 x the nominal one.

For ``benchmarks/run.py``: ``rows(quick)`` lists the rows, ``run_row(row)`` measures
one, ``table(results)`` formats them with the target line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TARGET = 3.0
"""Robust plan / nominal plan, wall time."""


@dataclass(frozen=True)
class Row:
    name: str
    kind: str  # "scene" or "example"
    candidates: int = 0
    n: int = 3
    seed: int = 0
    full: bool = False  # also the plain search on every case at once


def rows(quick: bool = False) -> list[Row]:
    out = [Row("scene 120 candidates, 3 modules", "scene", 120, 3, 1, True), Row("scene 120 candidates, 2 modules", "scene", 120, 2, 2, True)]
    if quick:
        return out
    out += [Row("scene 300 candidates, 3 modules", "scene", 300, 3, 3), Row("scene 300 candidates, 3 modules", "scene", 300, 3, 4),
            Row("scene 600 candidates, 2 modules", "scene", 600, 2, 5), Row("scene 600 candidates, 3 modules", "scene", 600, 3, 6),
            Row("bundled example, whole plan", "example")]
    return out


def _scene(c: int, seed: int, n_screws: int = 5) -> tuple[Any, Any, Any, float]:
    """Space, screws, nominal loads and mass of a synthetic scene (the recipe of tests/factories.random_scene)."""
    from vacfix.inputs.screws import Screw
    from vacfix.models.loads import screw_loads
    from vacfix.search.constraints import cell_of
    from vacfix.search.exact import SearchSpace

    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(-80, 80, (c, 2)), rng.uniform(0, 8.0, c)])
    nrm = rng.normal(size=(c, 3)) * 0.15 + [0, 0, 1]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    com = np.array([*rng.uniform(-20, 20, 2), 30.0])
    scr = np.column_stack([rng.uniform(-60, 60, (n_screws, 2)), np.full(n_screws, 60.0)])
    ax = rng.normal(size=(n_screws, 3)) * 0.2 + [0, 0, -1]
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    tq = rng.uniform(-100, 100, n_screws)
    screws = [Screw(str(k), scr[k], ax[k], float(tq[k])) for k in range(n_screws)]
    cells = cell_of(pts[:, :2], pts[:, :2].min(axis=0), 60 / np.sqrt(2))
    space = SearchSpace(pts, nrm, (cells[:, 0] * 1000 + cells[:, 1]).astype(np.int64), com, 8.7, "disks", "cells", 60.0, 50.0)
    return space, screws, screw_loads(0.5, com, screws), 0.5


def _params() -> Any:
    from vacfix.models.compliance import ComplianceParams

    return ComplianceParams(radius=8.7, f_max=5.7, mu=0.5, k_normal=30.0, k_tangential=15.0)


def run_scene(row: Row) -> dict[str, Any]:
    from vacfix.robust import UncertaintySet, robust_judge, robust_params, search_robust, vertex_loads
    from vacfix.search.exact import Judge, search

    space, screws, loads, mass = _scene(row.candidates, row.seed)
    p = _params()
    uset = UncertaintySet()
    prm = robust_params(p, uset)
    t = time.perf_counter()
    vl = vertex_loads(mass, space.com, screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))
    t_cases = time.perf_counter() - t
    t = time.perf_counter()
    nom = search(space, Judge("compliance", loads, p, p.f_max), row.n)
    t_nom = time.perf_counter() - t
    t = time.perf_counter()
    rob = search_robust(space, "compliance", vl, prm, p.f_max, row.n)
    t_rob = time.perf_counter() - t + t_cases
    out: dict[str, Any] = {
        "row": asdict(row), "nominal_s": t_nom, "robust_s": t_rob, "ratio": t_rob / t_nom,
        "nominal_bounded": nom.counts.get("bounded", 0), "robust_bounded": rob.counts.get("bounded", 0),
        "nominal_key": nom.worst, "robust_key": rob.outcome.worst, "proven": nom.proven and rob.outcome.proven,
        "rounds": rob.rounds, "warm_rounds": rob.warm_rounds, "cases_used": rob.cases_used, "cases_total": rob.cases_total,
    }
    if row.full:
        t = time.perf_counter()
        full = search(space, robust_judge("compliance", vl, prm, p.f_max), row.n)
        out["full_s"] = time.perf_counter() - t
        out["full_agrees"] = bool(full.config is not None and rob.outcome.config is not None
                                  and tuple(full.config) == tuple(rob.outcome.config))
    return out


def run_example(row: Row) -> dict[str, Any]:
    import vacfix.pipeline as pipeline
    from vacfix.config import Config
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.inputs.cups import CupModel
    from vacfix.robust import UncertaintySet, assess_robust, choose_robust, robust_params, search_robust, vertex_loads

    cup = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
    cfg = Config(time_limit_s=0.0)
    seen: dict[str, Any] = {}
    real = pipeline.search

    def spy(space: Any, judge: Any, n: int, *a: Any, **k: Any) -> Any:
        seen.setdefault("space", space)
        seen.setdefault("judge", judge)
        return real(space, judge, n, *a, **k)

    pipeline.search = spy  # type: ignore[assignment]
    t = time.perf_counter()
    try:
        plan = pipeline.plan(CASING_MESH, CASING_SCREWS, config=cfg, cup=cup, mass_kg=CASING_MASS_KG)
    finally:
        pipeline.search = real  # type: ignore[assignment]
    t_plan = time.perf_counter() - t
    t_nom_search = sum(s.time_s for s in plan.searches.values())
    uset = UncertaintySet()
    prm = robust_params(seen["judge"].compliance, uset)
    t = time.perf_counter()
    vl = vertex_loads(plan.part.mass_kg, plan.part.com, plan.screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))
    space = seen["space"]
    found = {}
    bounded = 0
    proven = True
    for n in plan.searches:
        r = search_robust(space, "compliance", vl, prm, cup.f_max_n, n)
        bounded += r.counts.get("bounded", 0)
        proven &= r.outcome.proven
        if r.outcome.config is not None:
            c = r.outcome.config
            found[n] = assess_robust(space.points[c], space.normals[c], plan.part.com, plan.part.mass_kg, plan.screws, cup, cfg, uset)
    choice = choose_robust(found)
    t_rob_extra = time.perf_counter() - t
    t_rob = t_plan - t_nom_search + t_rob_extra
    nominal_bounded = sum(s.counts.get("bounded", 0) for s in plan.searches.values())
    return {"row": asdict(row), "nominal_s": t_plan, "robust_s": t_rob, "ratio": t_rob / t_plan, "nominal_search_s": t_nom_search,
            "robust_search_s": t_rob_extra, "nominal_bounded": nominal_bounded, "robust_bounded": bounded,
            "nominal_key": max((s.worst for s in plan.searches.values()), default=float("nan")),
            "robust_key": max((a.worst_n for a in found.values()), default=float("nan")), "robust_n": choice.n,
            "proven": proven and plan.proven, "rounds": None, "cases_used": None, "cases_total": vl.n_cases}


def run_row(row: Row) -> dict[str, Any]:
    return run_example(row) if row.kind == "example" else run_scene(row)


def _s(v: Any) -> str:
    return "" if v is None else f"{v:.1f}" if v >= 10 else f"{v:.2f}"


def table(results: list[dict[str, Any]]) -> list[str]:
    lines = ["| row | nominal s | robust s | robust / nominal | node tuples (nominal → robust) | rounds (+ lattice) | load cases used | "
             "every case at once s | keys N (nominal → robust) | proven |",
             "|---|---:|---:|---:|---|---|---|---:|---|---|"]
    for r in results:
        row = r["row"]
        rounds = "" if r.get("rounds") is None else f"{r['rounds']} (+{r.get('warm_rounds', 0)})"
        used = "" if r.get("cases_used") is None else f"{r['cases_used']}/{r['cases_total']}"
        lines.append(f"| {row['name']} (seed {row['seed']}) | {_s(r['nominal_s'])} | {_s(r['robust_s'])} | {r['ratio']:.1f}x | "
                     f"{r['nominal_bounded']:,} → {r['robust_bounded']:,} | {rounds} | {used} | {_s(r.get('full_s'))} | "
                     f"{r['nominal_key']:.2f} → {r['robust_key']:.2f} | {'yes' if r['proven'] else 'no'} |")
    ratios = [r["ratio"] for r in results]
    if ratios:
        worst = max(ratios)
        lines += ["", f"Target: the robust plan at most {TARGET:g}x the nominal one. Median {statistics.median(ratios):.1f}x, "
                      f"largest {worst:.1f}x: {'met' if worst <= TARGET else 'MISSED'}."]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    run_scene(Row("warm-up", "scene", 40, 3, 99))  # load the compiled kernels before timing
    results = []
    for row in rows(args.quick):
        r = run_row(row)
        results.append(r)
        print(f"{row.name} (seed {row.seed}): nominal {r['nominal_s']:.2f} s, robust {r['robust_s']:.2f} s ({r['ratio']:.1f}x)", flush=True)
    print("\n".join(table(results)))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
