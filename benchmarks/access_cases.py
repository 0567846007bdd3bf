"""The cost of the access checks: the example's plan with and without them, and the checks at scale.

    python benchmarks/access_cases.py              # every row; prints a Markdown table
    python benchmarks/access_cases.py --quick      # the example only, one repeat
    python benchmarks/access_cases.py --json out.json

Rows:

- **plan**: the bundled example planned by ``vacfix.pipeline.plan`` collision-blind
  (``access=AccessSettings(constrain=False)``, ``--no-access``: the checks are run
  and reported, not avoided) and with the access constraints (the default), a 10 s
  search limit, wall time from the posed mesh to the chosen plan, median of the
  repeats. Both run the checks, so the issue's target (<= 1.5x) is measured on the
  constrained plan as its wall time over the same plan less its access stages
  (``plan.timings["access"]``, the per-candidate filters, and
  ``plan.timings["access_checks"]``, the best configurations' checks): the
  checks' own cost. The search is stopped by its time limit, so that ratio is the
  checks' cost over a plan of fixed search time; a second row runs 2 modules
  only, whose search is cut at 2 s.
- **checks**: the per-candidate filters (cup, column, base, table, every screw's
  tool against the part and against each candidate's module) and the check of one
  configuration, on each mesh: the example, the example subdivided to ~740k faces,
  and the shared meshes; candidates are the mesh's P4 (Steps 1-3 at 2 mm).

Numba compiles once per machine (cached on disk); the first call is made before
timing.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"


def _plan_row(repeats: int, n_max: int, time_limit_s: float) -> dict[str, Any]:
    from vacfix.access import AccessSettings
    from vacfix.config import Config
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.inputs.mesh import load_mesh
    from vacfix.pipeline import plan

    part = load_mesh(CASING_MESH, mass_kg=CASING_MASS_KG)
    cfg = Config(n_min=2, n_max=n_max, time_limit_s=time_limit_s)
    blind_settings = AccessSettings(constrain=False)
    plan(part, CASING_SCREWS, config=cfg.replace(time_limit_s=0.5))  # compile and warm caches
    plan(part, CASING_SCREWS, config=cfg.replace(time_limit_s=0.5), access=blind_settings)
    times: dict[str, list[float]] = {"blind": [], "checked": []}
    stages: dict[str, dict[str, float]] = {}
    for _ in range(repeats):
        t0 = time.perf_counter()
        blind = plan(part, CASING_SCREWS, config=cfg, access=blind_settings)
        times["blind"].append(time.perf_counter() - t0)
        stages["blind"] = dict(blind.timings)
        t0 = time.perf_counter()
        checked = plan(part, CASING_SCREWS, config=cfg)
        times["checked"].append(time.perf_counter() - t0)
        stages["checked"] = dict(checked.timings)
        times.setdefault("access", []).append(checked.timings.get("access", 0.0) + checked.timings.get("access_checks", 0.0))
    b, c = statistics.median(times["blind"]), statistics.median(times["checked"])
    a = statistics.median(times["access"])
    return {"row": "plan", "n_max": n_max, "time_limit_s": time_limit_s, "blind_s": b, "checked_s": c, "access_s": a,
            "ratio": c / max(c - a, 1e-9), "blind_ratio": c / b,
            "repeats": repeats, "stages_blind": stages["blind"], "stages_checked": stages["checked"], "all": times}


def _subdivided(mesh: Any, n_faces: int) -> Any:
    import trimesh

    v, f = mesh.vertices, mesh.faces
    while len(f) < n_faces:
        v, f = trimesh.remesh.subdivide(v, f)
    return trimesh.Trimesh(v, f, process=False)


def _checks_row(name: str, part: Any, screws: list[Any]) -> dict[str, Any]:
    from vacfix.access import SGB10_MODULE, TriangleSoup, candidate_filters, check_configuration
    from vacfix.candidates import find_candidates

    record = find_candidates(part)
    pts = record.points[record.candidate_index]
    t0 = time.perf_counter()
    soup = TriangleSoup.of(part)
    acc = candidate_filters(pts, soup, screws, SGB10_MODULE)
    t1 = time.perf_counter()
    kept = pts[acc.keep]
    config = kept[np.linspace(0, len(kept) - 1, min(3, len(kept))).astype(int)] if len(kept) else pts[:3]
    table_z = float(config[:, 2].min()) - SGB10_MODULE.zero_height_mm - 0.5 * SGB10_MODULE.stroke_mm
    check_configuration(config, table_z, soup, screws, SGB10_MODULE)
    t2 = time.perf_counter()
    return {"row": "checks", "mesh": name, "faces": int(len(part.mesh.faces)), "candidates": int(len(pts)), "screws": len(screws),
            "filters_s": t1 - t0, "configuration_s": t2 - t1, "kept": int(acc.keep.sum())}


def rows(quick: bool) -> list[dict[str, Any]]:
    import trimesh

    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.inputs.mesh import load_mesh
    from vacfix.inputs.screws import load_screws

    out = [_plan_row(1 if quick else 3, 3, 10.0), _plan_row(1 if quick else 3, 2, 2.0)]
    casing = load_mesh(CASING_MESH, mass_kg=CASING_MASS_KG)
    screws = list(load_screws(CASING_SCREWS).screws)
    _checks_row("example (warm-up)", casing, screws)
    out.append(_checks_row("example", casing, screws))
    if quick:
        return out
    big = load_mesh(_subdivided(trimesh.load(CASING_MESH, process=False), 700_000), mass_kg=CASING_MASS_KG)
    out.append(_checks_row("example x16", big, screws))
    if (MESHES / "cases.yaml").exists():
        for c in yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"]:
            part = load_mesh(MESHES / c["file"], units=c["units"], up=c["up"], mass_kg=c["mass_kg"])
            out.append(_checks_row(c["name"], part, list(load_screws(MESHES / c["screws"]).screws)))
    return out


def table(results: list[dict[str, Any]]) -> str:
    lines = []
    plans = [r for r in results if r["row"] == "plan"]
    lines += ["| example plan | collision-blind [s] | with the constraints [s] | with / without its checks | target | filters [s] | "
              "configuration checks [s] | searches blind / constrained [s] |",
              "|---|---:|---:|---:|---|---:|---:|---:|"]
    for r in plans:
        sb, sc = r["stages_blind"], r["stages_checked"]
        lines.append(
            f"| 2-{r['n_max']} modules, {r['time_limit_s']:g} s search limit, median of {r['repeats']} | {r['blind_s']:.2f} | {r['checked_s']:.2f} | "
            f"{r['ratio']:.2f}x | <= 1.5x: {'met' if r['ratio'] <= 1.5 else '**missed**'} | {sc.get('access', 0.0):.3f} | "
            f"{sc.get('access_checks', 0.0):.3f} | {sum(v for k, v in sb.items() if k.startswith('search')):.2f} / "
            f"{sum(v for k, v in sc.items() if k.startswith('search')):.2f} |")
    lines += ["", "| mesh | faces | candidates | screws | filters [s] | one configuration [s] | kept |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        if r["row"] == "plan":
            continue
        lines.append(f"| {r['mesh']} | {r['faces']:,} | {r['candidates']:,} | {r['screws']} | {r['filters_s']:.3f} | "
                     f"{r['configuration_s']:.3f} | {r['kept']:,} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    res = rows(args.quick)
    print(f"machine: {platform.machine()}, {platform.python_version()}, 2 cores shared\n")
    print(table(res))
    if args.json:
        args.json.write_text(json.dumps(res, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
