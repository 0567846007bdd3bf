"""vacfix benchmark: one command, one report of tables, baselines measured in the same run.

    python benchmarks/run.py                 # everything; writes docs/benchmarks.md and benchmarks/results.json
    python benchmarks/run.py --quick         # fewer and smaller rows
    python benchmarks/run.py --only plan,search    # only these sections, put in place in the last full run's document

Sections (each row runs in its own subprocess, so its time and peak memory are its own):

* ``plan``: mesh loaded -> plan on the bundled example and every shared mesh, both profiles, with
  the default time limit and run to proof; where the time goes; whether the proof completed.
* ``end-to-end``: ``vacfix plan ... --time-limit 0`` on the example and every shared mesh, the whole
  command (start-up, the searches to proof, the robustness check, every file of the plan folder).
* ``first-run``: ``vacfix demo`` end to end with a fresh numba cache (the first run after
  ``pip install``, compilation included) and warm; the compilation alone.
* ``search``: the 3-module search on flat plates of growing size (500 -> 5,000 candidates), to
  proof or to a stated gap, against an exhaustive scan with the same judge (no pruning).
* ``candidates``, ``report``, ``robust``, ``access``, ``batch``: the sections written beside this file
  (``*_cases.py``), run as they are.

A calibration workload (a fixed numpy SVD loop) is timed at the start and the end: this shared
machine's speed varies, so compare rows within one run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
PROOF_CAP_S = 120.0
"""The 'to proof' rows stop here (the row then says 'no' under proven and gives the gap)."""
SECTIONS = ("plan", "end-to-end", "first-run", "search", "candidates", "report", "robust", "access", "batch")


# --- child side ------------------------------------------------------------------------


def _peak_mb() -> float:
    """Peak resident memory of this process (VmHWM: not inherited from the parent)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child_plan(mesh: str, screws: str, units: str, up: str, mass: float, profile: str, time_limit: float) -> dict[str, Any]:
    """Load the mesh, then plan it; the plan's own stage timings."""
    import vacfix
    from vacfix.inputs.mesh import load_mesh
    from vacfix.pipeline import plan

    t0 = time.perf_counter()
    part = load_mesh(mesh, units=units, up=up, mass_kg=mass)
    t1 = time.perf_counter()
    p = plan(part, screws, config=vacfix.Config(profile=profile, time_limit_s=time_limit))
    t2 = time.perf_counter()
    by_n = {}
    for n, c in p.by_n.items():
        s = p.searches[n]
        by_n[str(n)] = {"worst_n": None if c is None or not math.isfinite(c.worst_threshold) else round(c.worst_threshold, 3),
                        "holds": bool(c is not None and c.holds_all), "proven": s.proven, "gap_n": None if not math.isfinite(s.gap) else round(s.gap, 3),
                        "time_s": round(s.time_s, 2), "scored": s.counts.get("scored", 0), "bounded": s.counts.get("bounded", 0),
                        "record_index": None if c is None else c.record_index.tolist()}
    return {"load_s": t1 - t0, "plan_s": t2 - t1, "timings": p.timings, "chosen_n": p.chosen_n, "holds": p.holds_all,
            "candidates": int(p.record.candidate_index.size), "by_n": by_n, "peak_mb": _peak_mb()}


def _plate(width: float, height: float) -> Any:
    import numpy as np
    import trimesh

    from vacfix.inputs.screws import Screw

    box = trimesh.creation.box(extents=[width, height, 5.0])
    screws = [Screw(id=f"s{i}{j}", position=np.array([x, y, 2.5]), axis=np.array([0, 0, -1.0]))
              for i, x in enumerate(np.linspace(-width / 4, width / 4, 3)) for j, y in enumerate(np.linspace(-height / 4, height / 4, 3))]
    return box, screws


def child_plate(width: float, height: float, time_limit: float) -> dict[str, Any]:
    """The 3-module search on a flat plate (vertical normals, 3 x 3 screws over its middle)."""
    import vacfix
    from vacfix.pipeline import plan

    box, screws = _plate(width, height)
    t0 = time.perf_counter()
    p = plan(box, screws, mass_kg=0.3, config=vacfix.Config(n_min=3, n_max=3, time_limit_s=time_limit))
    s = p.searches[3]
    return {"candidates": int(p.record.candidate_index.size), "search_s": s.time_s, "plan_s": time.perf_counter() - t0,
            "proven": s.proven, "worst_n": s.worst, "gap_n": s.gap if math.isfinite(s.gap) else None, "scored": s.counts.get("scored", 0),
            "peak_mb": _peak_mb()}


def child_exhaustive(width: float, height: float, limit_s: float) -> dict[str, Any]:
    """Baseline: every admissible 3-module configuration of the plate scored by the same compiled judge, no pruning."""
    import itertools

    import numpy as np

    import vacfix
    from vacfix.assess import compliance_params
    from vacfix.candidates import find_candidates
    from vacfix.candidates.seat import fit_seats
    from vacfix.inputs.cups import SGB10
    from vacfix.inputs.mesh import load_mesh
    from vacfix.models.loads import screw_loads
    from vacfix.search import kernels
    from vacfix.search.constraints import cell_of
    from vacfix.search.exact import Judge, SearchSpace, _problem

    box, screws = _plate(width, height)
    part = load_mesh(box, mass_kg=0.3)
    cfg = vacfix.Config()
    rec = find_candidates(part, cfg, SGB10)
    idx = rec.candidate_index
    pts = rec.points[idx]
    seats = fit_seats(pts, rec.points[rec.hit_order == 0], SGB10.radius_mm, cfg.continuity_delta_mm, rec.normals[idx])
    cells = cell_of(pts[:, :2], part.bounds[0][:2], cfg.cell_side_mm)
    space = SearchSpace(pts, seats.normals, cells[:, 0] * 100000 + cells[:, 1], part.com, SGB10.radius_mm, "disks", "cells", 60.0, SGB10.stroke_mm)
    judge = Judge("compliance", screw_loads(part.mass_kg, part.com, screws), compliance_params(SGB10, cfg), SGB10.f_max_n)
    problem, order = _problem(space, judge, 3, np.arange(idx.size))
    state = kernels.make_state(len(screws), 16)
    pos_of = np.empty(idx.size, dtype=np.int64)
    pos_of[order] = np.arange(idx.size)
    t0 = time.perf_counter()
    done = 0
    batch = []
    total = idx.size * (idx.size - 1) * (idx.size - 2) // 6
    for combo in itertools.combinations(range(idx.size), 3):
        batch.append(combo)
        if len(batch) == 20000:
            kernels_score(problem, state, pos_of[np.array(batch)])
            done += len(batch)
            batch = []
            if time.perf_counter() - t0 > limit_s:
                break
    rate = done / max(time.perf_counter() - t0, 1e-9)
    return {"candidates": int(idx.size), "configurations": total, "scored": done, "rate_per_s": rate, "extrapolated_s": total / rate}


def kernels_score(problem: Any, state: Any, rows: Any) -> None:
    from vacfix.search import kernels

    for row in rows:
        kernels.consider(problem, state, row)


def child_compile() -> dict[str, Any]:
    """Time to the first search result with an empty numba cache (the caller sets NUMBA_CACHE_DIR)."""
    t0 = time.perf_counter()
    import numpy as np

    from vacfix.search.exact import Judge, SearchSpace, search

    sys.path.insert(0, str(REPO / "tests"))
    from factories import CUP, random_scene  # type: ignore[import-not-found]

    t1 = time.perf_counter()
    case = random_scene(0, n_candidates=40)
    s = case.scene
    space = SearchSpace(s.points, s.normals, case.cells, s.com, CUP.radius, "disks", "cells", 60.0, 50.0)
    for kind in ("compliance", "point"):
        search(space, Judge(kind, case.loads, CUP, CUP.f_max), 3)
    del np
    return {"import_s": t1 - t0, "compile_and_search_s": time.perf_counter() - t1}


CHILDREN = {"plan": child_plan, "plate": child_plate, "exhaustive": child_exhaustive, "compile": child_compile}


# --- parent side -----------------------------------------------------------------------


def run_child(name: str, kwargs: dict[str, Any], env: dict[str, str] | None = None, timeout: float = 3600) -> dict[str, Any]:
    code = f"import json, sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); import run; " \
           f"print('RESULT ' + json.dumps(run.CHILDREN[{name!r}](**json.loads({json.dumps(json.dumps(kwargs))}))))"
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=timeout)
    wall = time.perf_counter() - t0
    for line in done.stdout.splitlines()[::-1]:
        if line.startswith("RESULT "):
            out: dict[str, Any] = json.loads(line[7:])
            out["wall_s"] = wall
            return out
    return {"error": (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"], "wall_s": wall}


def calibration() -> float:
    import numpy as np

    rng = np.random.default_rng(0)
    a = rng.normal(size=(400, 60, 60))
    t0 = time.perf_counter()
    for _ in range(3):
        np.linalg.svd(a)
    return time.perf_counter() - t0


def cases(quick: bool) -> list[dict[str, Any]]:
    import yaml

    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS

    out = [{"name": "example", "mesh": str(CASING_MESH), "screws": str(CASING_SCREWS), "units": "mm", "up": "+Z", "mass": CASING_MASS_KG}]
    if (MESHES / "cases.yaml").exists():
        for c in yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"]:
            out.append({"name": c["name"], "mesh": str(MESHES / c["file"]), "screws": str(MESHES / c["screws"]), "units": c["units"],
                        "up": c["up"], "mass": c["mass_kg"]})
    return out[:3] if quick else out


def _f(v: Any, digits: int = 2) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def section_plan(quick: bool, results: dict[str, Any]) -> list[str]:
    lines = ["## Plans (mesh loaded -> plan)", "",
             "| part | profile | time limit s | candidates | plan s | search 2P s | search 3P s | 3P proven | 3P gap N | plan holds | plan n, proven | peak MB |",
             "|---|---|---:|---:|---:|---:|---:|---|---:|---|---|---:|"]
    rows = []
    first = cases(quick)[0]
    for profile in ("default", "paper"):  # compile every kernel first: these rows time planning, not compiling
        run_child("plan", {**{k: first[k] for k in ("mesh", "screws", "units", "up", "mass")}, "profile": profile, "time_limit": 0.5})
    for case in cases(quick):
        for profile, limit in (("default", 3.0), ("default", PROOF_CAP_S), ("paper", 3.0), ("paper", PROOF_CAP_S)):
            if quick and limit == PROOF_CAP_S and case["name"] != "example":
                continue
            kw = {k: case[k] for k in ("mesh", "screws", "units", "up", "mass")}
            r = run_child("plan", {**kw, "profile": profile, "time_limit": limit})
            r.update(case=case["name"], profile=profile, time_limit=limit)
            rows.append(r)
            if "error" in r:
                lines.append(f"| {case['name']} | {profile} | {limit:g} | error: {r['error']} |")
                continue
            b3 = r["by_n"].get("3", {})
            lines.append(f"| {case['name']} | {profile} | {f'proof (cap {limit:g})' if limit == PROOF_CAP_S else f'{limit:g}'} | {r['candidates']:,} | {r['plan_s']:.2f} | "
                         f"{_f(r['by_n'].get('2', {}).get('time_s'))} | {_f(b3.get('time_s'))} | {'yes' if b3.get('proven') else 'no'} | "
                         f"{_f(b3.get('gap_n'))} | {'yes' if r['holds'] else 'no'} | {_chosen(r)} | {r['peak_mb']:.0f} |")
    results["plan"] = rows
    return lines


def _chosen(r: dict[str, Any]) -> str:
    """A plan row's chosen number of modules and whether that search was proven."""
    n = r.get("chosen_n")
    if n is None:
        return "-"
    return f"{n}, {'yes' if r['by_n'].get(str(n), {}).get('proven') else 'no'}"


def _golden_2p(case: str, profile: str) -> list[int] | None:
    """The 2-module optimum recorded in the tests' golden file (the paper profile's is vacfix 0.1's exhaustive search)."""
    try:
        cases = json.loads((REPO / "tests" / "data" / "golden_cases.json").read_text(encoding="utf-8"))["cases"]
        return cases[case][f"best2_{profile}"]["record_index"]
    except (OSError, KeyError, TypeError, ValueError):
        return None


def section_first_run(quick: bool, results: dict[str, Any]) -> list[str]:
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="vacfix-bench-") as tmp:
        cache = Path(tmp) / "numba-cache"
        out["compile"] = run_child("compile", {}, env={"NUMBA_CACHE_DIR": str(cache)})
        out["compile_warm"] = run_child("compile", {}, env={"NUMBA_CACHE_DIR": str(cache)})
        # The baseline, in the same run: a first run compiling on one core (no warm-up child).
        for label, warmup in (("first_one_core", "0"), ("first", "1"), ("warm", "1")):
            demo_cache = Path(tmp) / ("numba-demo-baseline" if label == "first_one_core" else "numba-demo")
            folder = Path(tmp) / f"demo-{label}"
            t0 = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "vacfix", "demo", "--out", str(folder), "--quiet"], capture_output=True, text=True,
                                  env={**os.environ, "NUMBA_CACHE_DIR": str(demo_cache), "VACFIX_WARMUP": warmup}, cwd=tmp)
            out[f"demo_{label}"] = {"wall_s": time.perf_counter() - t0, "exit": done.returncode, "plan": _plan_headline(folder)}
    results["first_run"] = out
    same = out["demo_first"]["plan"] == out["demo_warm"]["plan"] == out["demo_first_one_core"]["plan"]
    ratio = out["demo_first"]["wall_s"] / out["demo_first_one_core"]["wall_s"]
    plans = ", ".join(f"{key[5:]}: {run['plan']}" for key, run in out.items() if key.startswith("demo_"))
    return ["## First run and compilation", "",
            "| what | wall s |", "|---|---:|",
            f"| compile every kernel (empty numba cache) and run a small search | {out['compile'].get('compile_and_search_s', float('nan')):.1f} |",
            f"| the same with the cache filled | {out['compile_warm'].get('compile_and_search_s', float('nan')):.1f} |",
            f"| `vacfix demo`, first run, compiling on one core (`VACFIX_WARMUP=0`, the baseline; exit {out['demo_first_one_core']['exit']}) | "
            f"{out['demo_first_one_core']['wall_s']:.1f} |",
            f"| `vacfix demo`, first run (empty cache, warm-up child on the second core; exit {out['demo_first']['exit']}) | "
            f"{out['demo_first']['wall_s']:.1f} ({ratio:.2f} x the baseline) |",
            f"| `vacfix demo`, warm (exit {out['demo_warm']['exit']}) | {out['demo_warm']['wall_s']:.1f} |",
            "",
            f"The three runs chose the same plan (modules, worst screw): {'yes' if same else 'no'} ({plans})."]


def _plan_headline(folder: Path) -> str:
    """A plan folder's chosen n and worst screw, to compare runs."""
    try:
        plan = json.loads((folder / "plan.json").read_text(encoding="utf-8"))["plan"]
        return f"{plan['n']} modules, {plan['worst_threshold_n']:.2f} N"
    except (OSError, KeyError, ValueError):
        return "no plan"


def section_end_to_end(quick: bool, results: dict[str, Any]) -> list[str]:
    """Every golden part through the whole command, to proof: ``vacfix plan ... --time-limit 0`` (warm numba cache)."""
    lines = ["## End to end, to proof (`vacfix plan ... --time-limit 0`)", "",
             "The whole command as a user runs it, numba's cache warm: start-up, mesh, candidates, the searches to proof,",
             "the robustness check, plan.json, the figures, the cell sheet and report.html.", "",
             "| part | wall s | exit | plan n | every search proven | 3P search s |", "|---|---:|---:|---:|---|---:|"]
    rows = []
    with tempfile.TemporaryDirectory(prefix="vacfix-e2e-") as tmp:
        # Untimed: fills numba's cache (these rows time planning, not compiling).
        subprocess.run([sys.executable, "-m", "vacfix", "demo", "--out", str(Path(tmp) / "warm-up"), "--quiet"], capture_output=True, cwd=tmp)
        for case in cases(quick):
            folder = Path(tmp) / case["name"]
            cmd = [sys.executable, "-m", "vacfix", "plan", case["mesh"], "--screws", case["screws"], "--units", case["units"], "--up", case["up"],
                   "--mass", str(case["mass"]), "--time-limit", "0", "--out", str(folder), "--quiet"]
            t0 = time.perf_counter()
            done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp)
            wall = time.perf_counter() - t0
            row: dict[str, Any] = {"case": case["name"], "wall_s": wall, "exit": done.returncode}
            try:
                plan = json.loads((folder / "plan.json").read_text(encoding="utf-8"))
                searches = {n: c["search"] for n, c in plan["configurations"].items() if c and c.get("search")}
                row.update(n=plan["plan"]["n"], proven=all(s["proven"] for s in searches.values()),
                           search3_s=searches.get("3", {}).get("time_s"))
            except (OSError, KeyError, TypeError, ValueError):
                row.update(n=None, proven=False, search3_s=None, error=(done.stderr.strip().splitlines() or ["no plan.json"])[-1])
            rows.append(row)
            lines.append(f"| {case['name']} | {wall:.2f} | {done.returncode} | {_f(row['n'])} | {'yes' if row['proven'] else 'no'} | "
                         f"{_f(row['search3_s'])} |")
    results["end_to_end"] = rows
    return lines


def section_search(quick: bool, results: dict[str, Any]) -> list[str]:
    sizes = [(60, 50), (100, 70)] if quick else [(60, 50), (80, 60), (100, 70), (130, 95), (180, 130)]
    rows = []
    lines = ["## The 3-module search on flat plates", "",
             "| plate mm | candidates | search s | proven | gap N | configurations scored | peak MB |", "|---|---:|---:|---|---:|---:|---:|"]
    for w, h in sizes:
        r = run_child("plate", {"width": w, "height": h, "time_limit": 60.0 if not quick else 20.0})
        r.update(plate=[w, h])
        rows.append(r)
        if "error" in r:
            lines.append(f"| {w} x {h} | error: {r['error']} |")
            continue
        lines.append(f"| {w} x {h} | {r['candidates']:,} | {r['search_s']:.1f} | {'yes' if r['proven'] else 'no'} | {_f(r['gap_n'])} | "
                     f"{r['scored']:,} | {r['peak_mb']:.0f} |")
    base = run_child("exhaustive", {"width": 60, "height": 50, "limit_s": 20.0})
    threads = _threads_rows(quick, sizes[-1])
    results["search"] = {"rows": rows, "exhaustive": base, "threads": threads}
    ok = [r for r in rows if "error" not in r and r["proven"]]
    if len(ok) >= 2:
        a, b = ok[0], ok[-1]
        k = math.log(max(b["search_s"], 1e-3) / max(a["search_s"], 1e-3)) / math.log(b["candidates"] / a["candidates"])
        lines += ["", f"Growth between the smallest and the largest proven plate: time ~ candidates^{k:.2f} (exhaustive search: ^3)."]
    if "error" not in base:
        small = rows[0] if rows and "error" not in rows[0] else None
        lines += ["", f"Baseline, same run: scoring every 3-module configuration of the {base['candidates']:,}-candidate plate with the "
                      f"same compiled judge runs {base['rate_per_s']:,.0f} configurations/s, so the {base['configurations']:,} take about "
                      f"{base['extrapolated_s']:.0f} s" + (f" against the search's {small['search_s']:.1f} s "
                                                            f"({base['extrapolated_s'] / max(small['search_s'], 1e-3):.0f}x)." if small else ".")]
    lines += ["", "Two heaps side by side (`search/driver.py`) against the same search run on one thread (`VACFIX_WORKERS=1`, "
              "the baseline: the same tuples, the same counts), same run:", "",
              "| search | one thread s | two threads s | ratio | same configuration and counts |", "|---|---:|---:|---:|---|"]
    for row in threads:
        one, two = row["one"], row["two"]
        if "error" in one or "error" in two:
            lines.append(f"| {row['what']} | error: {one.get('error') or two.get('error')} |")
            continue
        lines.append(f"| {row['what']} | {one['search_s']:.2f} | {two['search_s']:.2f} | {two['search_s'] / max(one['search_s'], 1e-9):.2f} | "
                     f"{'yes' if one['same'] == two['same'] else 'no'} |")
    return lines


def _threads_rows(quick: bool, plate: tuple[int, int]) -> list[dict[str, Any]]:
    """The example's proof (2 and 3 modules) and the largest plate's, on one thread and on two."""
    first = cases(quick)[0]
    kw = {k: first[k] for k in ("mesh", "screws", "units", "up", "mass")}
    rows = []
    for what, name, args in (("example, proof, 2 + 3 modules", "plan", {**kw, "profile": "default", "time_limit": 0.0}),
                             (f"plate {plate[0]} x {plate[1]}, proof, 3 modules", "plate",
                              {"width": plate[0], "height": plate[1], "time_limit": 0.0})):
        row: dict[str, Any] = {"what": what}
        for label, env in (("one", {"VACFIX_WORKERS": "1"}), ("two", {"VACFIX_WORKERS": "2"})):
            r = run_child(name, args, env=env)
            if "error" not in r:
                if name == "plan":
                    r["search_s"] = sum(b["time_s"] for b in r["by_n"].values())
                    r["same"] = json.dumps({n: [b["worst_n"], b["bounded"], b["scored"]] for n, b in r["by_n"].items()})
                else:
                    r["same"] = json.dumps([r["worst_n"], r["scored"]])
            row[label] = r
        rows.append(row)
    return rows


def section_script(name: str, quick: bool, results: dict[str, Any]) -> list[str]:
    script = REPO / "benchmarks" / f"{name}_cases.py"
    if not script.exists():
        return []
    args = [sys.executable, str(script)] + (["--quick"] if quick else [])
    t0 = time.perf_counter()
    done = subprocess.run(args, capture_output=True, text=True, cwd=REPO)
    results[name] = {"exit": done.returncode, "wall_s": time.perf_counter() - t0}
    body = done.stdout.strip() if done.returncode == 0 else f"(failed: {(done.stderr or done.stdout).strip().splitlines()[-1:]})"
    return [f"## {name.capitalize()} (benchmarks/{script.name})", "", body]


def _row(results: dict[str, Any], case: str, profile: str, proof: bool) -> dict[str, Any] | None:
    for r in results.get("plan", []):
        if r.get("case") == case and r.get("profile") == profile and (r.get("time_limit") == PROOF_CAP_S) == proof and "error" not in r:
            return r
    return None


def _merge(doc: list[str], new: list[str], note: str) -> list[str]:
    """The document with each section of ``new`` (from its '## ' title to the next) put in place of the old one."""
    blocks: list[list[str]] = []
    for line in new:
        if line.startswith("## "):
            blocks.append([line])
        elif blocks:
            blocks[-1].append(line)
    for block in blocks:
        body = [*block[:1], note, *block[1:]]
        start = next((i for i, line in enumerate(doc) if line == block[0]), None)
        if start is None:
            doc += [""] + body
            continue
        end = next((i for i in range(start + 1, len(doc)) if doc[i].startswith("## ") or doc[i].startswith("Calibration workload")),
                   len(doc))
        doc[start:end] = body
    return doc


def section_targets(results: dict[str, Any]) -> list[str]:
    """The issues' targets beside what this run measured (met or not, with the number)."""
    rows: list[tuple[str, str, str, bool | None]] = []

    def add(what: str, target: str, value: float | None, ok: bool | None, unit: str = "s") -> None:
        rows.append((what, target, "-" if value is None else f"{value:.1f} {unit}", ok))

    ex = _row(results, "example", "default", False)
    add("example, default profile, mesh loaded -> plan (3 s time limit)", "<= 2 s", ex and ex["plan_s"], ex and ex["plan_s"] <= 2.0)
    fr = results.get("first_run", {})
    for key, target, limit in (("demo_warm", "<= 10 s", 10.0), ("demo_first", "<= 30 s", 30.0)):
        v = fr.get(key, {}).get("wall_s")
        add(f"`vacfix demo` end to end, {'warm' if key == 'demo_warm' else 'first run (empty numba cache)'}", target, v,
            None if v is None else v <= limit)
    for r in results.get("end_to_end", []):
        add(f"{r['case']}: `vacfix plan --time-limit 0` end to end (to proof, robustness, report)", "<= 10 s, gap 0", r["wall_s"],
            bool(r["proven"]) and r["exit"] in (0, 1) and r["wall_s"] <= 10.0)
    if not results.get("end_to_end"):
        proofs = [r for r in results.get("plan", []) if r.get("profile") == "default" and r.get("time_limit") == PROOF_CAP_S and "error" not in r]
        for r in proofs:
            b3 = r["by_n"].get("3", {})
            add(f"{r['case']}: default profile, mesh loaded -> plan, to proof", "<= 10 s, gap 0", r["plan_s"],
                bool(b3.get("proven", True)) and r["plan_s"] <= 10.0)
    pp = _row(results, "example", "paper", False)
    ppp = _row(results, "example", "paper", True)
    add("example, paper profile (3 s limit)", "<= 5 s", pp and pp["plan_s"], pp and pp["plan_s"] <= 5.0)
    if pp:
        n = pp.get("chosen_n")
        got = pp["by_n"].get(str(n), {})
        same = n == 2 and got.get("record_index") == _golden_2p("example", "paper")
        add(f"example, paper profile (3 s limit): the plan's {n}-module search proven, same optimum as vacfix 0.1's exhaustive search",
            "proven, same", pp["plan_s"], bool(got.get("proven")) and same)
    if ppp:
        proven = ppp["by_n"].get("3", {}).get("proven")
        add("example, paper profile, 3 modules too (for the report's comparison) to proof", "proven", ppp["plan_s"], bool(proven))
    for r in results.get("search", {}).get("rows", []):
        if r.get("plate") == [180, 130] and "error" not in r:
            add(f"flat 180 x 130 plate, {r['candidates']:,} candidates, 3-module search", "proven in <= 10 s", r["search_s"],
                bool(r["proven"]) and r["search_s"] <= 10.0)
    lines = ["## Targets (issues 14 and 16) in this run", "",
             "| what | target | measured | met |", "|---|---|---:|---|"]
    lines += [f"| {w} | {t} | {v} | {'-' if ok is None else ('yes' if ok else '**no**')} |" for w, t, v, ok in rows]
    lines += ["", "The report (write_report_files <= 3 s, report.html < 3 MB), the access checks (<= 1.5x) and the robust search",
              "(<= 3x) have their targets in their own sections below. Times are wall times on a shared 2-core machine; compare",
              "rows within one run (the calibration workload at the start and the end says how loaded it was)."]
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", default=",".join(SECTIONS), help=f"comma-separated sections [{','.join(SECTIONS)}]")
    ap.add_argument("--no-write", action="store_true", help="print only; do not update docs/benchmarks.md")
    ap.add_argument("--refresh-targets", action="store_true",
                    help="only rewrite the targets table of docs/benchmarks.md from benchmarks/results.json")
    args = ap.parse_args()
    if args.refresh_targets:
        doc = (REPO / "docs" / "benchmarks.md").read_text(encoding="utf-8").split("\n")
        table = section_targets(json.loads((REPO / "benchmarks" / "results.json").read_text()))
        start = next((i for i, line in enumerate(doc) if line.startswith("## Targets")), None)
        if start is None:
            at = next(i for i, line in enumerate(doc) if line.startswith("## "))
            doc[at:at] = table + [""]
        else:
            end = next((i for i in range(start + 1, len(doc)) if doc[i].startswith("## ")), len(doc))
            doc[start:end] = table + [""]
        (REPO / "docs" / "benchmarks.md").write_text("\n".join(doc), encoding="utf-8")
        print("\n".join(table))
        return 0
    only = [s for s in args.only.split(",") if s]
    results: dict[str, Any] = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()},
                               "date": time.strftime("%Y-%m-%d"), "quick": args.quick}
    cal0 = calibration()
    lines = ["# vacfix benchmarks", "", f"Run of {results['date']} on {os.cpu_count()} cores ({platform.platform()}); "
             f"calibration workload {cal0:.2f} s at the start", ""]
    for name in only:
        t0 = time.perf_counter()
        print(f"== {name}", file=sys.stderr, flush=True)
        if name == "plan":
            part = section_plan(args.quick, results)
        elif name == "first-run":
            part = section_first_run(args.quick, results)
        elif name == "end-to-end":
            part = section_end_to_end(args.quick, results)
        elif name == "search":
            part = section_search(args.quick, results)
        else:
            part = section_script(name, args.quick, results)
        lines += part + ["", f"_({name}: {time.perf_counter() - t0:.0f} s)_", ""]
        print("\n".join(part), flush=True)
    cal1 = calibration()
    results["calibration_s"] = [cal0, cal1]
    footer = f"Calibration workload at the end: {cal1:.2f} s (start {cal0:.2f} s); load average {os.getloadavg()[0]:.1f}."
    doc_path, json_path = REPO / "docs" / "benchmarks.md", REPO / "benchmarks" / "results.json"
    if set(only) != set(SECTIONS) and doc_path.exists() and json_path.exists():
        # Some sections only: replace them in the last full run's document and results.
        old = json.loads(json_path.read_text())
        results = {**old, **{k: v for k, v in results.items() if k not in ("date", "machine", "calibration_s")},
                   f"rerun_{results['date']}": {"sections": only, "calibration_s": [cal0, cal1]}}
        lines = _merge(doc_path.read_text(encoding="utf-8").split("\n"), lines,
                       f"_(rerun of {', '.join(only)} on {time.strftime('%Y-%m-%d %H:%M')}: calibration {cal0:.2f} s / {cal1:.2f} s)_")
    else:
        lines.append(footer)
    start = next((i for i, line in enumerate(lines) if line.startswith("## Targets")), None)
    if start is not None:
        end = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("## "))
        del lines[start:end]
    at = next(i for i, line in enumerate(lines) if line.startswith("## "))
    lines[at:at] = section_targets(results) + [""]
    if not args.no_write:
        (REPO / "docs" / "benchmarks.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
        (REPO / "benchmarks" / "results.json").write_text(json.dumps(results, indent=1, default=str) + "\n", encoding="utf-8")
    print(lines[-1])
    return 0


if __name__ == "__main__":
    sys.exit(main())
