"""vacfix benchmark: one command, a table, baselines measured in the same run.

    python benchmarks/run.py            # full run, writes docs/benchmarks.md and benchmarks/results.json
    python benchmarks/run.py --quick    # fewer repeats and a shorter scaling series

Each case runs in a fresh subprocess (so its peak RSS is its own) and is
repeated; the table shows medians. Baselines: trimesh's RayMeshIntersector
(Embree through ``embreex`` when installed, else trimesh's numpy intersector)
on the same vertical rays; per-point ``numpy.linalg.svd`` in a loop for the
normals; itertools brute force for the search.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"


# --- cases (run in a child process) -------------------------------------------------


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def case_pipeline(mesh: str, units: str, up: str, mass: float, screws: str, grid: float, model: str, budget: int) -> dict[str, Any]:
    """Every stage of a plan, timed."""
    import numpy as np

    from vacfix.candidates import find_candidates
    from vacfix.candidates.raycast import GridSpec, VerticalRayCaster
    from vacfix.config import Config
    from vacfix.inputs.mesh import load_mesh
    from vacfix.plan import plan

    t0 = time.perf_counter()
    part = load_mesh(mesh, units=units, up=up, mass_kg=mass)
    t_load = time.perf_counter() - t0
    cfg = Config(grid_mm=grid, model=model)
    marks: list[tuple[str, float]] = []
    t1 = time.perf_counter()
    result = plan(part, screws, config=cfg, search_budget=budget, progress=lambda m: marks.append((m, time.perf_counter())))
    t_plan = time.perf_counter() - t1
    # Stage durations from the progress marks.
    stages: dict[str, float] = {}
    ends = [m[1] for m in marks[1:]] + [t1 + t_plan]
    for (msg, start), end in zip(marks, ends):
        key = msg.split(":")[0] if msg.startswith(("step 1", "step 2", "step 3")) else msg.split(" over ")[0].split(":")[0]
        if msg.startswith("step 1: normals"):
            key = "step 1 normals"
        elif msg.startswith("step 1: casting"):
            key = "step 1 ray grid"
        stages[key] = stages.get(key, 0.0) + (end - start)
    # Ray grid alone, repeated, for rays per second.
    caster = VerticalRayCaster(part.mesh.vertices, part.mesh.faces)
    grid_spec = GridSpec.over_bounds(part.bounds[0], part.bounds[1], grid)
    t2 = time.perf_counter()
    hits = caster.cast_grid(grid_spec)
    t_rays = time.perf_counter() - t2
    counts = result.record.counts()
    searches = {n: s.n_configurations for n, s in result.searches.items()}
    spike = _neighbour_thresholds(result, part, screws) if model == "point" else None
    del np, find_candidates
    return {
        "faces": int(len(part.mesh.faces)),
        "load_s": t_load,
        "plan_s": t_plan,
        "stages": stages,
        "rays": grid_spec.n_rays,
        "hits": len(hits),
        "ray_grid_s": t_rays,
        "counts": counts,
        "configurations": searches,
        "thinned": {n: s.thinned_to for n, s in result.searches.items()},
        "method": {n: s.method for n, s in result.searches.items()},
        "evaluated": {n: s.n_evaluated for n, s in result.searches.items()},
        "best": {n: [s.worst_threshold, s.margin] for n, s in result.searches.items()},
        "chosen_n": result.chosen_n,
        "neighbour_thresholds_3": spike,
        "peak_mb": _peak_mb(),
    }


def _neighbour_thresholds(result: Any, part: Any, screws: str, k: int = 8) -> list[float] | None:
    """Worst-screw thresholds of the triples one grid step from the 3-module optimum: each
    contact swapped for each of its k nearest candidates in XY (how isolated the optimum is)."""
    import numpy as np
    from scipy.spatial import cKDTree

    from vacfix.config import Config
    from vacfix.inputs.cups import load_cup
    from vacfix.inputs.screws import load_screws
    from vacfix.models.point import build_loads
    from vacfix.search.constraints import cell_of
    from vacfix.search.legacy import Candidates, _score_block

    s3 = result.searches.get(3)
    if s3 is None or s3.config is None:
        return None
    idx = result.record.candidate_index
    pts, nrm = result.record.points[idx], result.record.normals[idx]
    cfg, cup = Config(), load_cup("sgb10")  # the paper's settings, as the pipeline case runs
    cand = Candidates(pts, nrm, cell_of(pts[:, :2], part.bounds[0][:2], cfg.cell_side_mm), idx)
    loads = build_loads(part.mass_kg, part.com, tuple(load_screws(screws).screws))
    near = cKDTree(pts[:, :2])
    rows = []
    for pos, contact in enumerate(s3.config):
        for q in near.query(pts[contact, :2], k + 1)[1][1:]:
            row = s3.config.copy()
            row[pos] = q
            rows.append(row)
    keep, _, worst, _ = _score_block(np.array(rows), cand, part.com, loads, cup.radius_mm, cup.f_max_n, cfg.press_n, cfg.hull)
    return [float(w) for w in worst]


def case_rays_baseline(mesh: str, units: str, up: str, grid: float) -> dict[str, Any]:
    """The same vertical rays through trimesh (Embree if installed), and the hit sets compared."""
    import numpy as np
    import trimesh

    from vacfix.candidates.raycast import GridSpec, VerticalRayCaster
    from vacfix.inputs.mesh import load_mesh

    part = load_mesh(mesh, units=units, up=up, mass_kg=1.0)
    m = part.mesh
    grid_spec = GridSpec.over_bounds(part.bounds[0], part.bounds[1], grid)
    xy = grid_spec.ray_xy(np.arange(grid_spec.n_rays))
    t = time.perf_counter()
    caster = VerticalRayCaster(m.vertices, m.faces)
    ours = caster.cast_grid(grid_spec)
    t_ours = time.perf_counter() - t
    if trimesh.ray.has_embree:
        from trimesh.ray.ray_pyembree import RayMeshIntersector

        name = "trimesh + Embree (embreex)"
    else:
        from trimesh.ray.ray_triangle import RayMeshIntersector  # type: ignore[assignment]

        name = "trimesh numpy intersector"
    origins = np.column_stack([xy, np.full(len(xy), part.bounds[0, 2] - 10.0)])
    dirs = np.tile([0.0, 0.0, 1.0], (len(xy), 1))
    t = time.perf_counter()
    ref = RayMeshIntersector(m)
    loc, ray_idx, _ = ref.intersects_location(origins, dirs, multiple_hits=True)
    t_ref = time.perf_counter() - t
    c_ours = np.bincount(ours.ray, minlength=len(xy))
    c_ref = np.bincount(ray_idx, minlength=len(xy))
    same_rays = float(np.mean(c_ours == c_ref))
    return {
        "baseline": name,
        "rays": len(xy),
        "ours_s": t_ours,
        "baseline_s": t_ref,
        "ours_hits": len(ours),
        "baseline_hits": int(len(loc)),
        "rays_with_equal_hit_count": same_rays,
        "peak_mb": _peak_mb(),
    }


def case_normals_baseline(n_sample: int = 1500) -> dict[str, Any]:
    """Batched normals vs a per-point numpy.linalg.svd loop (on a subsample, extrapolated)."""
    import numpy as np
    from scipy.spatial import cKDTree

    from vacfix.candidates import find_candidates
    from vacfix.candidates.normals import estimate_normals
    from vacfix.examples import CASING_MESH
    from vacfix.inputs.mesh import load_mesh

    part = load_mesh(CASING_MESH, mass_kg=1.19)
    pts = find_candidates(part).points
    t = time.perf_counter()
    fast = estimate_normals(pts, 50)
    t_fast = time.perf_counter() - t
    sub = np.random.default_rng(0).choice(len(pts), n_sample, replace=False)
    tree = cKDTree(pts)
    t = time.perf_counter()
    slow = []
    for i in sub:
        _, nb = tree.query(pts[i], k=50)
        x = pts[nb] - pts[nb].mean(axis=0)
        v = np.linalg.svd(x)[2][-1]
        slow.append(v if v[2] >= 0 else -v)
    t_slow = (time.perf_counter() - t) * len(pts) / n_sample
    agree = np.degrees(np.arccos(np.clip(np.abs(np.sum(np.array(slow) * fast[sub], axis=1)), 0, 1)))
    return {"points": len(pts), "ours_s": t_fast, "baseline_s_extrapolated": t_slow, "median_angle_deg": float(np.median(agree)),
            "peak_mb": _peak_mb()}


def _synthetic_candidates(c: int, seed: int = 0):
    import numpy as np

    from vacfix.inputs.screws import Screw
    from vacfix.models.point import build_loads
    from vacfix.search.constraints import cell_of
    from vacfix.search.legacy import Candidates

    rng = np.random.default_rng(seed)
    xy = rng.uniform([-100, -60], [100, 60], (c, 2))
    pts = np.column_stack([xy, 8 * (xy[:, 0] / 100) ** 2 + 5 * (xy[:, 1] / 60) ** 2])
    nrm = np.column_stack([-16 * xy[:, 0] / 1e4, -10 * xy[:, 1] / 3600, np.ones(c)])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    com = np.array([7.7, -3.2, 26.9])
    screws = [Screw(id=str(k), position=np.array([x, y, 64.0]), axis=np.array([0, 0, -1.0]))
              for k, (x, y) in enumerate([(-85, 50), (-45, 20), (-45, -20), (0, 45), (85, -50), (0, 0), (45, 20), (45, -20), (0, -45)])]
    cand = Candidates(pts, nrm, cell_of(xy, np.array([-100.0, -60.0]), 60 / np.sqrt(2)), np.arange(c))
    return cand, com, build_loads(1.19, com, screws)


def case_search(c: int, baseline: str) -> dict[str, Any]:
    """The exact n = 3 search on c synthetic candidates, and optionally a baseline on the same set:
    "numpy" (vacfix's exhaustive numpy scan, every configuration scored) or "itertools" (one at a time)."""
    from vacfix.search.legacy import brute_force_best, search_best

    cand, com, loads = _synthetic_candidates(c)
    t = time.perf_counter()
    res = search_best(cand, 3, com, loads, 8.7, 5.7, 18.0, budget=10**12)
    t_fast = time.perf_counter() - t
    out: dict[str, Any] = {"candidates": c, "configurations": res.n_configurations, "search_s": t_fast, "method": res.method,
                           "evaluated": res.n_evaluated, "peak_mb": _peak_mb(), "config": res.config.tolist() if res.config is not None else None}
    if baseline:
        t = time.perf_counter()
        if baseline == "itertools":
            best, _ = brute_force_best(cand, 3, com, loads, 8.7, 5.7, 18.0)
        else:
            best = search_best(cand, 3, com, loads, 8.7, 5.7, 18.0, budget=10**12, compiled=False).config
        out["baseline"] = baseline
        out["baseline_s"] = time.perf_counter() - t
        out["equal"] = bool(best is not None and res.config is not None and list(best) == list(res.config))
    return out


def case_compile() -> dict[str, Any]:
    """First use after installing: numba compiles the kernels (an empty cache directory)."""
    import tempfile

    code = ("import sys, time; sys.path.insert(0, 'benchmarks'); from run import _synthetic_candidates;"
            "from vacfix.search.legacy import search_best; cand, com, loads = _synthetic_candidates(400);"
            "t = time.perf_counter(); [search_best(cand, n, com, loads, 8.7, 5.7, 18.0, shortlist=2) for n in (2, 3)];"
            "print(time.perf_counter() - t)")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp}
        first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, env=env)
        again = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, env=env)
    return {"first_s": float(first.stdout.strip().splitlines()[-1]), "cached_s": float(again.stdout.strip().splitlines()[-1])}


def case_big_mesh(subdivisions: int, grid: float, budget: int) -> dict[str, Any]:
    """The example subdivided (x4 faces per step), Steps 1-4 at the given grid."""
    import trimesh

    from vacfix.config import Config
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.inputs.mesh import load_mesh
    from vacfix.plan import plan

    mesh = trimesh.load(CASING_MESH)
    for _ in range(subdivisions):
        mesh = mesh.subdivide()
    t = time.perf_counter()
    part = load_mesh(mesh, mass_kg=CASING_MASS_KG)
    marks: list[tuple[str, float]] = []
    result = plan(part, CASING_SCREWS, config=Config(grid_mm=grid, model="point"), search_budget=budget,
                  progress=lambda m: marks.append((m, time.perf_counter())))
    dt = time.perf_counter() - t
    t_search = next((tm for m, tm in marks if m.startswith("step 4: searching")), t + dt)
    s3 = result.searches.get(3)
    return {"faces": int(len(mesh.faces)), "grid": grid, "total_s": dt, "steps_s": t_search - t, "search_s": t + dt - t_search,
            "P0": result.record.counts()["P0"], "P4": result.record.counts()["P4"], "peak_mb": _peak_mb(),
            "searched_3": None if s3 is None else (s3.thinned_to or result.record.counts()["P4"])}


def case_cli(no_report: bool) -> dict[str, Any]:
    import tempfile

    out = Path(tempfile.mkdtemp()) / "demo"
    cmd = [sys.executable, "-m", "vacfix", "demo", "--out", str(out), "--quiet", "--model", "point"] + (["--no-report"] if no_report else [])
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    return {"wall_s": time.perf_counter() - t, "exit": proc.returncode}


def case_calibrate() -> dict[str, Any]:
    """A fixed workload (numpy SVDs of 30,000 random 50 x 3 blocks, one at a time, best of 3):
    timed at the start and the end of a run, it tells how fast the shared machine was."""
    import numpy as np

    blocks = np.random.default_rng(0).normal(size=(30000, 50, 3))
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        for b in blocks:
            np.linalg.svd(b - b.mean(axis=0), full_matrices=False)
        best = min(best, time.perf_counter() - t)
    return {"s": best}


CASES = {
    "calibrate": case_calibrate,
    "pipeline": case_pipeline,
    "rays": case_rays_baseline,
    "normals": case_normals_baseline,
    "search": case_search,
    "big": case_big_mesh,
    "cli": case_cli,
    "compile": case_compile,
}


def run_case(name: str, repeats: int, **kw: Any) -> list[dict[str, Any]]:
    out = []
    for _ in range(repeats):
        proc = subprocess.run(
            [sys.executable, __file__, "--case", name, "--kwargs", json.dumps(kw)], capture_output=True, text=True, cwd=REPO,
        )
        if proc.returncode != 0:
            raise RuntimeError(f"case {name} {kw} failed:\n{proc.stderr[-2000:]}")
        out.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    return out


def _scaling_row(name: str, r: dict[str, Any]) -> str:
    return (f"| {name} | {r['faces']:,} | {r['grid']:g} | {r['P0']:,} | {r['P4']:,} | {r['searched_3']:,} | {r['steps_s']:.2f} | "
            f"{r['search_s']:.2f} | {r['total_s']:.2f} | {r['peak_mb']:.0f} |")


def med(rows: list[dict[str, Any]], key: str) -> float:
    return statistics.median(float(r[key]) for r in rows)


def header() -> list[str]:
    import numpy
    import scipy
    import trimesh

    import vacfix

    try:
        import embreex  # noqa: F401

        embree = "yes (embreex)"
    except ImportError:
        embree = "no"
    cpu = platform.processor() or platform.machine()
    return [
        f"- machine: {platform.system()} {platform.machine()} ({cpu}), {__import__('os').cpu_count()} cores, Python {platform.python_version()}",
        f"- vacfix {vacfix.__version__}, numpy {numpy.__version__}, scipy {scipy.__version__}, trimesh {trimesh.__version__}, Embree: {embree}",
        f"- run at {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; medians of the repeats; peak = max RSS of the case's own process",
    ]


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--case")
    parser.add_argument("--kwargs", default="{}")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    if args.case:
        print(json.dumps(CASES[args.case](**json.loads(args.kwargs))))
        return 0

    reps = 2 if args.quick else 3
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS

    example = dict(mesh=str(CASING_MESH), units="mm", up="+Z", mass=CASING_MASS_KG, screws=str(CASING_SCREWS))
    results: dict[str, Any] = {}
    lines = ["# Benchmarks", "", "Produced by `python benchmarks/run.py` (the numbers below are from one run on this project's", "2-core machine; ratios are against baselines measured in the same run).", ""]
    lines += header()
    cal_start = run_case("calibrate", 1)[0]["s"]
    lines += ["- machine speed: a fixed workload (30,000 small SVDs, best of 3) took CALIBRATION; shared machines vary "
              "by up to 2x between runs, so compare the ratio columns, not absolute times, across runs", ""]

    print("pipeline (example, paper settings) ...", flush=True)
    run_case("pipeline", 1, **example, grid=2.0, model="area", budget=4_000_000)  # warm numba's cache first
    point = run_case("pipeline", reps, **example, grid=2.0, model="point", budget=4_000_000)
    area = run_case("pipeline", reps, **example, grid=2.0, model="area", budget=4_000_000)
    results["pipeline_point"], results["pipeline_area"] = point, area
    lines += ["## Bundled example at the paper's settings (2 mm grid, n <= 3, 9 screws)", "",
              "| stage | point model [s] | area model [s] |", "|---|---:|---:|"]
    keys = list(point[0]["stages"])
    for k in keys + [k for k in area[0]["stages"] if k not in keys]:
        pv = statistics.median(r["stages"].get(k, 0.0) for r in point)
        av = statistics.median(r["stages"].get(k, 0.0) for r in area)
        lines.append(f"| {k} | {pv:.3f} | {av:.3f} |")
    lines.append(f"| **mesh loaded → plan selected** | **{med(point, 'plan_s'):.2f}** | **{med(area, 'plan_s'):.2f}** |")
    lines.append(f"| mesh load | {med(point, 'load_s'):.2f} | {med(area, 'load_s'):.2f} |")
    lines.append(f"| peak memory [MB] | {med(point, 'peak_mb'):.0f} | {med(area, 'peak_mb'):.0f} |")
    c = point[0]
    lines += ["", f"Points per stage: {', '.join(f'{k} {v:,}' for k, v in c['counts'].items())}. "
              f"Configurations: {', '.join(f'{n}P {v:,}' for n, v in c['configurations'].items())}. "
              f"Search method: {', '.join(f'{n}P {m}' for n, m in c['method'].items())}; 3P triples evaluated exactly: "
              f"{c['evaluated'].get('3') or 0:,}; best worst-screw threshold {', '.join(f'{n}P {v[0]:.1f} N' for n, v in c['best'].items())}. "
              f"Ray grid: {c['rays']:,} rays, {c['hits']:,} hits in {c['ray_grid_s'] * 1000:.1f} ms "
              f"({c['rays'] / c['ray_grid_s'] / 1e6:.2f} M rays/s). Area / point: {med(area, 'plan_s') / med(point, 'plan_s'):.1f}x.", ""]
    nb = c.get("neighbour_thresholds_3")
    if nb:
        t3 = statistics.median(r["stages"].get("3 modules", 0.0) for r in point)
        lines += [f"What bounds the plan time: the exact 3-module search, {t3:.1f} s of {med(point, 'plan_s'):.1f} s. Its optimum "
                  f"(worst-screw threshold {c['best']['3'][0]:.1f} N) is an isolated spike of the least-squares model: the "
                  f"{len(nb)} triples one grid step away (each contact swapped for one of its 8 nearest candidates) reach only "
                  f"{min(nb):.1f}-{max(nb):.1f} N (median {statistics.median(nb):.1f} N). No seed finds such a needle, so the "
                  "branch and bound walks about half of the pairs against a far lower bar before it meets it; "
                  "every pair costs a walk of a few hundred tree nodes.", ""]

    print("CLI ...", flush=True)
    cli = run_case("cli", reps, no_report=True)
    cli_r = run_case("cli", 1, no_report=False)
    results["cli"] = {"no_report": cli, "report": cli_r}
    lines += ["## Whole CLI run (`vacfix demo --model point`, Python start-up included)", "",
              f"- plan.json + Table I (`--no-report`): **{med(cli, 'wall_s'):.2f} s**",
              f"- with figures, cell sheet and report.html: {med(cli_r, 'wall_s'):.2f} s", ""]

    print("rays vs trimesh ...", flush=True)
    ray_rows = []
    cases = [("example", str(CASING_MESH), "mm", "+Z", 2.0), ("example 1 mm", str(CASING_MESH), "mm", "+Z", 1.0)]
    for name, file, units, up in (("trackball", "trackball_bottom_shell.stl", "mm", "+Z"), ("minipc", "minipc_bottom_cover.stl", "mm", "+Z"),
                                  ("power drill", "ycb_power_drill.obj", "m", "+Z")):
        if (MESHES / file).exists():
            cases.append((name, str(MESHES / file), units, up, 2.0))
    lines += ["## Vertical rays: vacfix vs trimesh on the same rays (all hits)", "",
              "| mesh | grid | rays | vacfix [s] | baseline [s] | baseline | speed-up | hits vacfix / baseline | rays with equal hit counts |",
              "|---|---:|---:|---:|---:|---|---:|---|---:|"]
    for name, file, units, up, grid in cases:
        r = run_case("rays", reps, mesh=file, units=units, up=up, grid=grid)
        ray_rows.append({"name": name, "runs": r})
        lines.append(f"| {name} | {grid:g} | {r[0]['rays']:,} | {med(r, 'ours_s'):.3f} | {med(r, 'baseline_s'):.3f} | {r[0]['baseline']} | "
                     f"{med(r, 'baseline_s') / med(r, 'ours_s'):.1f}x | {r[0]['ours_hits']:,} / {r[0]['baseline_hits']:,} | {r[0]['rays_with_equal_hit_count'] * 100:.2f}% |")
    results["rays"] = ray_rows
    lines += ["", "vacfix's times include building its index. Where hit counts differ, the baseline is the one that drops or",
              "duplicates hits (Embree's multiple-hit mode is known to; the tests check vacfix's counts against independent ones).", ""]

    print("normals ...", flush=True)
    nr = run_case("normals", 1)
    results["normals"] = nr
    lines += ["## Normals", "", f"- batched k-NN covariance eigenvectors: {nr[0]['ours_s']:.2f} s for {nr[0]['points']:,} points",
              f"- per-point `numpy.linalg.svd` loop (extrapolated from 1,500): {nr[0]['baseline_s_extrapolated']:.2f} s "
              f"({nr[0]['baseline_s_extrapolated'] / nr[0]['ours_s']:.0f}x slower); median angle between the two: {nr[0]['median_angle_deg']:.2e} deg", ""]

    print("search scaling ...", flush=True)
    sizes = [250, 500, 1000, 2000] if args.quick else [250, 500, 1000, 2000, 4000]
    lines += ["## n = 3 exact search: scaling with the number of candidates (synthetic bowl, 9 screws)", "",
              "Every row is exact (branch and bound, no thinning). The baseline scores every configuration: "
              "itertools one at a time for the smallest sets, vacfix's batched numpy scan up to 500 candidates.", "",
              "| candidates | configurations | evaluated exactly | search [s] | growth exponent | baseline | baseline [s] | speed-up | equal | peak [MB] |",
              "|---:|---:|---:|---:|---:|---|---:|---:|---|---:|"]
    srows = []
    prev = None
    for csize in [40, 80] + sizes:
        baseline = "itertools" if csize <= 80 else ("numpy" if csize <= 500 else "")
        r = run_case("search", 1, c=csize, baseline=baseline)[0]
        srows.append(r)
        growth = f"{math.log(r['search_s'] / prev[1]) / math.log(csize / prev[0]):.2f}" if prev and csize >= 500 else ""
        prev = (csize, r["search_s"])
        base = (f"{r['baseline']} | {r['baseline_s']:.2f} | {r['baseline_s'] / r['search_s']:.0f}x | {r['equal']}"
                if baseline else " | | | ")
        lines.append(f"| {csize:,} | {r['configurations']:,} | {r['evaluated']:,} | {r['search_s']:.2f} | {growth} | {base} | {r['peak_mb']:.0f} |")
    results["search"] = srows
    comp = run_case("compile", 1)[0]
    results["compile"] = comp
    lines += ["", "Growth exponent: log(time ratio) / log(size ratio) against the row above (3 would be cubic).",
              f"First use after installing compiles the kernels: {comp['first_s']:.1f} s for a small 2- and 3-module search "
              f"({comp['cached_s']:.2f} s once numba's cache holds them).", ""]

    print("grid and mesh scaling ...", flush=True)
    lines += ["## Scaling: grid and mesh size", "",
              "Search budget 4,000,000 candidate pairs (the default): above about 2,800 candidates the 3-module search runs "
              "exactly over a sub-grid, and the plan says so.", "",
              "| case | faces | grid [mm] | P0 | P4 | 3P searched over | steps 1-3 [s] | search [s] | total [s] | peak [MB] |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    grows = []
    for grid in ([2.0, 1.0] if args.quick else [2.0, 1.0, 0.5]):
        r = run_case("big", 1, subdivisions=0, grid=grid, budget=4_000_000)[0]
        grows.append(r)
        lines.append(_scaling_row("example", r))
    for sub in ([1] if args.quick else [1, 2, 3]):
        r = run_case("big", 1, subdivisions=sub, grid=1.0, budget=4_000_000)[0]
        grows.append(r)
        lines.append(_scaling_row(f"example subdivided x{4 ** sub}", r))
    results["scaling"] = grows
    lines.append("")
    big = next((r for r in grows if r["faces"] > 500_000 and r["grid"] == 1.0), None)
    s2000 = next((r for r in srows if r["candidates"] == 2000), None)
    lines += ["## Targets", "", "| target | measured | met |", "|---|---|---|",
              f"| example plan, mesh loaded → plan selected, point model < 1 s | {med(point, 'plan_s'):.2f} s | {'yes' if med(point, 'plan_s') < 1 else 'no'} |",
              f"| whole CLI run without figures < 3 s | {med(cli, 'wall_s'):.2f} s | {'yes' if med(cli, 'wall_s') < 3 else 'no'} |",
              f"| vertical rays at least as fast as trimesh + Embree | {min(med(r['runs'], 'baseline_s') / med(r['runs'], 'ours_s') for r in ray_rows):.1f}x or better | "
              f"{'yes' if all(med(r['runs'], 'baseline_s') >= med(r['runs'], 'ours_s') for r in ray_rows) else 'no'} |"]
    if s2000:
        lines.append(f"| exact n = 3 search over 2,000 candidates < 5 s | {s2000['search_s']:.2f} s | {'yes' if s2000['search_s'] < 5 else 'no'} |")
    if big:
        lines.append(f"| {big['faces']:,} faces at 1 mm < 10 s, < 2 GB | {big['total_s']:.1f} s, {big['peak_mb']:.0f} MB | "
                     f"{'yes' if big['total_s'] < 10 and big['peak_mb'] < 2048 else 'no'} |")
    lines += [f"| area model within 5x of the point model | {med(area, 'plan_s') / med(point, 'plan_s'):.1f}x | "
              f"{'yes' if med(area, 'plan_s') < 5 * med(point, 'plan_s') else 'no'} |", ""]
    cal_end = run_case("calibrate", 1)[0]["s"]
    results["calibration_s"] = {"start": cal_start, "end": cal_end}
    lines = [ln.replace("CALIBRATION", f"{cal_start:.2f} s at the start of this run and {cal_end:.2f} s at its end") for ln in lines]
    (REPO / "docs" / "benchmarks.md").write_text("\n".join(lines))
    (REPO / "benchmarks" / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
