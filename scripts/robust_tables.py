"""Nominal against worst-case thresholds of every plan, with MuJoCo's Monte-Carlo hold fractions: docs/robustness-plans.md.

    python scripts/robust_tables.py                         # the example and every shared mesh
    python scripts/robust_tables.py --cases example,mouse --draws 20
    python scripts/robust_tables.py --from-json             # rewrite the Markdown from docs/robustness-plans.json
    python scripts/robust_tables.py --from-json --cost      # ... and measure what the CLI's robustness costs on the example

For each case: the nominal plan (``vacfix.pipeline.plan``, the default profile,
the SGB-10 with the compressed-balloon stiffness of docs/judge.md), the robust
search (``vacfix.robust.search_robust``) on the very search space the plan used,
the robust assessment of every configuration either found
(``vacfix.robust.assess_robust``: nominal and worst case per screw, the driver,
the COM polygon), and Monte-Carlo draws from the uncertainty set in MuJoCo
(``vacfix.sim.monte_carlo``) on the nominal plan's and the robust plan's
configurations. Results go to docs/robustness-plans.json (one entry per case,
written as each case ends) and docs/robustness-plans.md, figures to docs/img/robust_*.png.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
DOCS = REPO / "docs"
JSON_OUT = DOCS / "robustness-plans.json"
MD_OUT = DOCS / "robustness-plans.md"


def cases() -> list[dict[str, Any]]:
    import yaml

    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS

    out = [{"name": "example", "file": str(CASING_MESH), "units": "mm", "up": "+Z", "mass_kg": CASING_MASS_KG, "screws": str(CASING_SCREWS)}]
    path = MESHES / "cases.yaml"
    if path.exists():
        for c in yaml.safe_load(path.read_text())["cases"]:
            out.append({"name": c["name"], "file": str(MESHES / c["file"]), "units": c["units"], "up": c["up"], "mass_kg": c["mass_kg"],
                        "screws": str(MESHES / c["screws"])})
    return out


def _num(v: float) -> float | None:
    return None if not math.isfinite(v) else round(float(v), 4)


def run_case(case: dict[str, Any], draws: int, time_limit: float, robust_limit: float, seed: int) -> dict[str, Any]:
    import vacfix.pipeline as pipeline
    from vacfix.config import Config
    from vacfix.inputs.cups import CupModel
    from vacfix.robust import UncertaintySet, assess_robust, robust_params, search_robust, vertex_loads
    from vacfix.search.key import holds

    cup = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
    cfg = Config(time_limit_s=time_limit)
    uset = UncertaintySet()
    seen: dict[str, Any] = {}
    real_search = pipeline.search

    def spy(space: Any, judge: Any, n: int, *args: Any, **kwargs: Any) -> Any:
        seen.setdefault("space", space)
        seen.setdefault("judge", judge)
        return real_search(space, judge, n, *args, **kwargs)

    pipeline.search = spy  # type: ignore[assignment]  # the robust search runs on the plan's own search space
    t0 = time.perf_counter()
    try:
        plan = pipeline.plan(case["file"], case["screws"], config=cfg, cup=cup, units=case["units"], up=case["up"], mass_kg=case["mass_kg"])
    finally:
        pipeline.search = real_search  # type: ignore[assignment]
    t_plan = time.perf_counter() - t0
    part, screws = plan.part, plan.screws
    out: dict[str, Any] = {"name": case["name"], "mass_kg": part.mass_kg, "com_mm": np.round(part.com, 3).tolist(),
                           "candidates": int(plan.record.candidate_index.size), "plan_s": round(t_plan, 2), "uncertainty": uset.to_dict(),
                           "uncertainty_text": uset.describe(), "press_n": cfg.press_n, "nominal": {}, "robust": {}}
    if "space" not in seen:
        out["error"] = "no search ran (no admissible candidates)"
        return out
    space, judge = seen["space"], seen["judge"]
    kind = judge.kind
    prm = robust_params(judge.compliance, uset)
    vl = vertex_loads(part.mass_kg, part.com, screws, uset, (prm.move_tol_mm, prm.tilt_tol_deg))
    inertia = _inertia(part)

    def assess(points: Any, normals: Any) -> Any:
        return assess_robust(np.asarray(points), np.asarray(normals), part.com, part.mass_kg, screws, cup, cfg, uset, seed=seed)

    for n, c in plan.by_n.items():
        res = plan.searches[n]
        row: dict[str, Any] = {"search_s": round(res.time_s, 2), "proven": res.proven, "gap_n": _num(res.gap)}
        if c is not None:
            a = assess(c.points, c.normals)
            row.update(_config_row(c.points, c.normals, a))
        out["nominal"][str(n)] = row
    out["nominal_chosen"] = plan.chosen_n
    def robust_row(n: int) -> dict[str, Any]:
        rs = search_robust(space, kind, vl, prm, cup.f_max_n, n, robust_limit)
        o = rs.outcome
        row = {"search_s": round(o.time_s, 2), "proven": o.proven, "gap_n": _num(o.gap), **rs.to_dict()}
        if o.config is not None:
            pts, nrm = space.points[o.config], space.normals[o.config]
            row.update(_config_row(pts, nrm, assess(pts, nrm)))
            row["key_n"] = _num(o.worst)
        return row

    for n in plan.searches:
        out["robust"][str(n)] = robust_row(n)
    found = {int(n): r for n, r in out["robust"].items() if "screws" in r}
    if cfg.n_max < 4 and not any(r["holds_worst"] for r in found.values()):
        row = robust_row(4)  # more modules, only where fewer are not robust
        if "screws" in row:
            found[4] = row
        out["robust"]["4"] = row
    holding = [n for n in sorted(found) if found[n]["holds_worst"]]
    out["robust_chosen"] = holding[0] if holding else (max(found, key=lambda n: (_inf(found[n]["worst_n"]), -n)) if found else None)
    # Monte-Carlo on the nominal plan's and the robust plan's configurations
    from vacfix.sim import monte_carlo

    done: dict[tuple[tuple[float, ...], ...], dict[str, Any]] = {}
    for label, n in (("nominal", out["nominal_chosen"]), ("robust", out["robust_chosen"])):
        if n is None or draws <= 0:
            continue
        row = out[label][str(n)]
        if "points" not in row:
            continue
        key = tuple(tuple(p) for p in row["points"])
        if key not in done:
            mc = monte_carlo(np.array(row["points"]), np.array(row["normals"]), part.mass_kg, part.com, inertia, screws, cup, uset,
                             cfg.press_n, draws, seed=seed)
            done[key] = mc.to_dict()
            print(f"  {case['name']} {label} {n}P: Monte-Carlo {draws} draws in {mc.time_s:.0f} s: {mc.fraction.round(3).tolist()}", flush=True)
        row["monte_carlo"] = done[key]
    out["robust_holds_press"] = {n: bool(holds(_inf(found[n]["worst_n"]), cfg.press_n)) for n in found}
    return out


def _inf(v: float | None) -> float:
    """A JSON press: None is 'never'."""
    return math.inf if v is None else float(v)


def _inertia(part: Any) -> Any:
    from vacfix.sim.scene import inertia_from_mesh

    return inertia_from_mesh(np.asarray(part.mesh.vertices), np.asarray(part.mesh.faces), part.mass_kg, np.asarray(part.com))


def _config_row(points: Any, normals: Any, a: Any) -> dict[str, Any]:
    d = a.to_dict()
    return {
        "points": np.round(np.asarray(points), 4).tolist(), "normals": np.round(np.asarray(normals), 6).tolist(),
        "holds_nominal": a.holds_nominal, "holds_worst": a.holds_worst, "worst_n": _num(a.worst_n),
        "nominal_worst_n": _num(min(s.nominal_n for s in a.screws)),
        "screws": d["screws"], "polygon": d["polygon"], "polygon_nominal": d["polygon_nominal"], "samples": d["samples"],
        "message": a.message(len(points)), "assess_s": round(a.time_s, 2),
    }


# --- Markdown ----------------------------------------------------------------------------------


def _f(v: Any) -> str:
    return "never" if v is None else f"{float(v):.1f}"


def _mc_cell(row: dict[str, Any], k: int) -> str:
    mc = row.get("monte_carlo")
    if not mc:
        return ""
    s = mc["screws"][k]
    return f"{100 * s['fraction']:.0f}% ({s['holds']}/{mc['draws']})"


def markdown(results: list[dict[str, Any]], args: dict[str, Any]) -> str:
    from vacfix.robust import UncertaintySet

    u = UncertaintySet()
    lines = [
        "# Plans that survive what is not known exactly",
        "",
        "Nominal against worst-case first-limit press of every plan, on the bundled example and the shared meshes",
        "(`../shared/meshes/cases.yaml`), by the compliance judge (default profile), with MuJoCo's Monte-Carlo hold fraction.",
        f"Regenerate with `python scripts/robust_tables.py` (here: {args.get('draws')} draws per configuration, seed {args.get('seed')},",
        f"nominal plan time limit {args.get('time_limit')} s, robust search {args.get('robust_limit')} s per n).",
        "**The MuJoCo numbers are simulations, not hardware measurements.**",
        "",
        f"**The uncertainty set** (vacfix's defaults, `vacfix.robust.UncertaintySet`): {u.describe()}.",
        "",
        "**How the worst case is computed.** Mass, COM and press point enter the load wrench affinely, and every limit of the",
        "judge is convex in the wrench at a fixed press, so the worst over the set is the worst over the vertices of the set's",
        "polytope: mass x the COM box's x-y corners x the press point's corners x a polygon of "
        f"{u.cone_sides} sides circumscribing the {u.press_cone_deg:g} deg cone",
        f"({1 + 2 * 4 * 4 * u.cone_sides} load cases per screw with the nominal one, twice the cone's for a screw with a tool torque; "
        "the COM's z half-width moves no load). "
        "mu and the common stiffness scale are at",
        "their worst (the smallest: friction limits only loosen with mu; scaling both stiffnesses leaves the springs' share of",
        "every cup force unchanged and only slows the motion, and gravity's geometric stiffness weighs more against softer",
        "springs, which shifts the shares by up to 0.16 % of a threshold in the favourable direction, measured; the mass enters",
        "that softening too, a second-order share the vertices do not bound exactly). The stiffness ratio (3 values) and the",
        "module placement (the plan's and 64",
        "corner combinations of +-1 mm per module) are a stated grid, not a bound. 'moves' is checked at the nominal COM",
        "with the 1 mm tolerance lowered by 1 deg x 15 mm (the farthest COM of the box). The worst case is therefore a lower",
        f"bound over the loads (exact for the box and the press point; the cone's polygon overstates its half-angle by "
        f"{100 * (1 / math.cos(math.pi / u.cone_sides) - 1):.0f} % at its corners);",
        "*worst found* is the worst among actual members of the set (the cone's rim, the true COM's motion): the exact",
        "worst case over the grid lies between the two. The *driver* is the quantity that, varied alone, lowers the screw's",
        "press the most. *COM margin*: how far the COM may move in its worst direction with the other quantities at their",
        "worst (0: it fails even at the nominal COM), and the factor on the COM box that still holds.",
        "",
        "**Monte-Carlo**: each draw takes every quantity uniformly from its range (the press direction uniformly over the",
        "cone's cap), builds the MuJoCo scene of the drawn part, balloons and placement, and presses every screw to 18 N",
        "(settle, 0.6 s smooth ramp, 0.3 s hold; holds = moved < 1 mm and turned < 1 deg), as `vacfix simulate` does.",
        "",
    ]
    lines += _summary(results)
    for r in results:
        lines += _case(r)
    return "\n".join(lines) + "\n"


def _summary(results: list[dict[str, Any]]) -> list[str]:
    out = ["## Summary", "",
           "| case | candidates | nominal plan | its worst case | robust plan | its worst case | robust search vs nominal (s) |",
           "|---|---:|---|---|---|---|---|"]
    pool: list[tuple[str, str, str, float, int, int]] = []
    for r in results:
        if "error" in r:
            out.append(f"| {r['name']} | {r['candidates']} | {r['error']} | | | | |")
            continue
        nn, rn = r.get("nominal_chosen"), r.get("robust_chosen")
        nrow = r["nominal"].get(str(nn), {}) if nn else {}
        rrow = r["robust"].get(str(rn), {}) if rn else {}

        def verdict(row: dict[str, Any], key: str, value: str) -> str:
            if "screws" not in row:
                return "none"
            return f"{'holds' if row[key] else 'FAILS'} ({_f(row[value])} N)"

        times = ", ".join(f"{n}P {r['robust'][n]['search_s']:.0f} vs {r['nominal'][n]['search_s']:.0f}" if n in r["nominal"]
                          else f"{n}P {r['robust'][n]['search_s']:.0f} (robust only)" for n in r["robust"])
        out.append(f"| {r['name']} | {r['candidates']:,} | {nn}P: {verdict(nrow, 'holds_nominal', 'nominal_worst_n')} | "
                   f"{verdict(nrow, 'holds_worst', 'worst_n')} | {rn}P | {verdict(rrow, 'holds_worst', 'worst_n')} | {times} |")
        for label, row in (("nominal", nrow), ("robust", rrow)):
            mc = row.get("monte_carlo")
            if not mc:
                continue
            for k, s in enumerate(row["screws"]):
                if s["worst_holds"]:
                    m = mc["screws"][k]
                    pool.append((r["name"], label, s["id"], m["fraction"], m["holds"], mc["draws"]))
    out.append("")
    if pool:
        worst = min(pool, key=lambda p: p[3])
        held = sum(p[4] for p in pool)
        total = sum(p[5] for p in pool)
        bad = [p for p in pool if p[3] < 0.99]
        out += [f"**Screws the worst case calls 'holds', in MuJoCo**: {len(pool)} screw rows, {held:,} of {total:,} draws hold "
                f"({100 * held / total:.2f} %); the lowest hold fraction is {100 * worst[3]:.1f} % ({worst[0]}, {worst[1]} plan, screw "
                f"{worst[2]}, {worst[4]}/{worst[5]}); {len(bad)} row(s) below 99 %"
                + (": " + ", ".join(f"{p[0]} {p[1]} screw {p[2]} {100 * p[3]:.0f} %" for p in bad) if bad else "") + ".", ""]
    return out


def _case(r: dict[str, Any]) -> list[str]:
    out = [f"## {r['name']}", ""]
    if "error" in r:
        return out + [r["error"], ""]
    out.append(f"{r['candidates']:,} candidates; mass {r['mass_kg']:.3g} kg; COM {r['com_mm']} mm; plan {r['plan_s']:.0f} s.")
    out.append("")
    for label, title in (("nominal", "Nominal plan (the default search)"), ("robust", "Robust search (`--robust`: the worst-case key)")):
        chosen = r.get(f"{label}_chosen")
        out.append(f"### {title}: {chosen}P chosen" if chosen else f"### {title}")
        out.append("")
        for n, row in sorted(r[label].items()):
            state = "proven" if row["proven"] else f"stopped, gap {_f(row['gap_n'])} N"
            extra = (f", {row['rounds']} round(s) + {row['warm_rounds']} on a lattice, {row['cases_used']}/{row['cases_total']} load cases"
                     if label == "robust" else "")
            if "screws" not in row:
                out += [f"**{n}P**: no admissible configuration ({state}, {row['search_s']:.1f} s{extra}).", ""]
                continue
            poly = row["polygon"]
            margin = ("fails at the nominal COM with the others at worst" if poly["min_radius_mm"] == 0 else
                      f"{_f(poly['min_radius_mm'])} mm, COM box x{poly['com_scale'] if poly['com_scale'] is not None else 'inf'}")
            pn = row["polygon_nominal"]
            out.append(f"**{n}P** contacts {[[round(v, 1) for v in p] for p in row['points']]}: search {row['search_s']:.1f} s ({state}{extra}); "
                       f"nominal {'holds' if row['holds_nominal'] else 'FAILS'}, worst case {'holds' if row['holds_worst'] else 'FAILS'}; "
                       f"COM margin {margin} (others nominal: {_f(pn['min_radius_mm'])} mm).")
            out.append("")
            out.append("| screw | nominal N | limit | worst case N | limit | worst found N | driver | MuJoCo holds |")
            out.append("|---|---:|---|---:|---|---:|---|---:|")
            for k, s in enumerate(row["screws"]):
                out.append(f"| {s['id']} | {_f(s['nominal_threshold_n'])} | {s['nominal_limit']} | {_f(s['worst_threshold_n'])} | "
                           f"{s['worst_limit']} | {_f(s['worst_found_n'])} | {s['driver'] or '-'} | {_mc_cell(row, k)} |")
            out.append("")
    return out


def figures(results: list[dict[str, Any]]) -> list[str]:
    """docs/img/robust_<case>.png: top view and bars of the robust plan."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vacfix.robust import UncertaintySet, uncertainty_from_dict
    from vacfix.robust.figures import draw_com_region, draw_worst_bars
    from vacfix.robust.polygon import ComPolygon
    from vacfix.robust.worst import RobustAssessment, RobustScrew

    written = []
    for r in results:
        n = r.get("robust_chosen")
        row = r["robust"].get(str(n)) if n else None
        if not row or "screws" not in row:
            continue
        uset = uncertainty_from_dict(r.get("uncertainty", UncertaintySet().to_dict()))

        def poly(d: dict[str, Any]) -> ComPolygon:
            return ComPolygon(np.array(d["com_xy_mm"]), np.array(d["directions"]),
                              np.array([math.inf if v is None else v for v in d["radius_mm"]]),
                              math.inf if d["com_scale"] is None else d["com_scale"], d["others"], d["tol_mm"])

        screws = tuple(RobustScrew(s["id"], _inf(s["nominal_threshold_n"]), s["nominal_limit"], _inf(s["worst_threshold_n"]),
                                   s["worst_limit"], _inf(s["worst_found_n"]), s["driver"], {}, s["worst_case"], r["press_n"])
                       for s in row["screws"])
        a = RobustAssessment("compliance", r["press_n"], uset, screws, row["samples"], poly(row["polygon"]), poly(row["polygon_nominal"]))
        fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=150)
        draw_com_region(axes[0], a, np.array(row["points"]), 8.7, title=f"{r['name']}: robust {n}P, top view")
        mc = row.get("monte_carlo")
        draw_worst_bars(axes[1], a, title="nominal vs worst case (MuJoCo hold % above)",
                        mc_fraction=[s["fraction"] for s in mc["screws"]] if mc else None)
        fig.tight_layout()
        path = DOCS / "img" / f"robust_{r['name']}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path.name)
    return written


def measure_cost(seed: int = 0) -> dict[str, Any]:
    """What the product's robustness costs on the example with the default settings (3 s search time limit, the default
    set): ``vacfix plan`` (the nominal plan and its robustness report) and ``vacfix plan --robust``, as the CLI runs them."""
    import vacfix.pipeline as pipeline
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.robust.plan import assess_plan, plan_robust

    out: dict[str, Any] = {"config": "a 3 s search time limit shared by the n, the default uncertainty set"}
    pipeline.plan(CASING_MESH, CASING_SCREWS, mass_kg=CASING_MASS_KG)  # compiles the kernels: the runs below are warm
    t0 = time.perf_counter()
    nominal = pipeline.plan(CASING_MESH, CASING_SCREWS, mass_kg=CASING_MASS_KG)
    t_nom = time.perf_counter() - t0
    rob = assess_plan(nominal, seed=seed)
    out["report"] = {"nominal_plan_s": round(t_nom, 2), "robust_s": round(rob.time_s, 2), "chosen_n": nominal.chosen_n,
                     "verdict": rob.verdict(), "robust_n": rob.robust_n}
    t0 = time.perf_counter()
    plan, rr = plan_robust(CASING_MESH, CASING_SCREWS, mass_kg=CASING_MASS_KG, seed=seed)
    total = time.perf_counter() - t0
    out["robust"] = {"total_s": round(total, 2), "nominal_part_s": round(total - rr.time_s, 2), "robust_s": round(rr.time_s, 2),
                     "chosen_n": plan.chosen_n, "verdict": rr.verdict(), "robust_n": rr.robust_n,
                     "searches": {str(n): {k: s[k] for k in ("key_n", "bound_n", "proven", "time_s", "rounds", "warm_rounds", "cases_used",
                                                              "cases_total")} for n, s in rr.searches.items()}}
    for n in sorted(rr.searches):
        print(f"  --robust {n}P: key {rr.searches[n]['key_n']} N, {rr.searches[n]['time_s']} s", flush=True)
    return out


def cost_markdown(cost: dict[str, Any]) -> list[str]:
    """The section on what the CLI's robustness costs on the example."""
    r, b = cost["report"], cost["robust"]
    lines = ["## What robustness costs in `vacfix plan` (the example, default settings)", "",
             "Measured by `python scripts/robust_tables.py --from-json --cost` on a shared 2-core machine, with vacfix's defaults "
             f"({cost['config']}); the plan's `timings_s.robust` in plan.json records the same cost on every run.", "",
             "| run | nominal plan s | robust work s | total s | plan | over the set |", "|---|---:|---:|---:|---|---|",
             f"| `vacfix plan` (reports its worst case) | {r['nominal_plan_s']:.1f} | {r['robust_s']:.1f} | "
             f"{r['nominal_plan_s'] + r['robust_s']:.1f} | {r['chosen_n']}P | {r['verdict']} |",
             f"| `vacfix plan --robust` | {b['nominal_part_s']:.1f} | {b['robust_s']:.1f} | {b['total_s']:.1f} | {b['chosen_n']}P | "
             f"{b['verdict']} |", ""]
    ratio = b["total_s"] / max(b["nominal_part_s"], 1e-9)
    lines += [f"`--robust` takes {ratio:.1f} x the nominal plan it starts from (target: at most 3 x); the robustness report of a plain "
              f"`vacfix plan` adds {100 * r['robust_s'] / max(r['nominal_plan_s'], 1e-9):.0f} %. Its robust searches share the same time limit "
              "as the nominal ones, so under a time limit the worst-case key is a best-found value with a proven bound:", "",
              "| n | worst-case key N | bound N | proven | time s | rounds (+ lattice) | load cases used |", "|---|---:|---:|---|---:|---|---:|"]
    for n, s in sorted(b["searches"].items()):
        lines.append(f"| {n} | {_f(s['key_n'])} | {_f(s['bound_n'])} | {'yes' if s['proven'] else 'no'} | {s['time_s']:.1f} | "
                     f"{s['rounds']} (+ {s['warm_rounds']}) | {s['cases_used']:,} of {s['cases_total']:,} |")
    return lines + [""]


USAGE = [
    "## Using it",
    "",
    "* `vacfix plan PART --screws S` (and `vacfix demo`) assesses the plan over the uncertainty set and says whether it is",
    "  robust: per screw the nominal and the worst-case first-limit press, what gives and which quantity drives it, the COM",
    "  margin; in the summary, in plan.json (`robustness`, read back by `vacfix.io.plan_file.read_plan`) and in report.html",
    "  (the COM tolerance region and the robustness polygons on the top view, nominal vs worst-case bars). When fewer",
    "  modules hold only at the nominal point, the warning says so and names the number that holds over the set.",
    "* `vacfix plan ... --robust` chooses the plan by its worst case instead: the robust search on the same candidates, the",
    "  fewest modules whose worst case holds every screw (exit code 0 only when it does).",
    "* The set: `--uncertainty FILE` (YAML or JSON with the fields of `vacfix.robust.UncertaintySet`, at the top level or",
    "  under `uncertainty:`) and the flags over it: `--com-tol X,Y,Z`, `--com-shape box|ellipsoid`, `--mass-tol F`,",
    "  `--mu-range LO,HI`, `--stiffness-scale LO,HI`, `--stiffness-ratio LO,HI`, `--press-tol MM`, `--press-cone DEG`,",
    "  `--placement-tol MM`, `--cone-sides N`, `--placement-samples N`. A bad file or value stops the run before anything is",
    "  written (exit 2), naming the file or flag and the fix.",
    "* `vacfix simulate DIR --samples N` draws N members of the plan's set (or `--uncertainty`'s), presses every screw in",
    "  MuJoCo and writes per screw the hold fraction and its one-sided 95 % Wilson lower bound beside the worst-case verdict",
    "  into sim.json (`monte_carlo`) and sim.md.",
    "",
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--draws", type=int, default=100, help="MuJoCo draws per configuration")
    ap.add_argument("--time-limit", type=float, default=60.0, help="the nominal plan's search time limit (s, all n)")
    ap.add_argument("--robust-limit", type=float, default=120.0, help="the robust search's time limit per n (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--from-json", action="store_true", help="only rewrite the Markdown and figures from the JSON")
    ap.add_argument("--bench", type=Path, help="results of benchmarks/robust_cases.py --json, for the cost section")
    ap.add_argument("--cost", action="store_true", help="(re)measure what the CLI's robustness costs on the example")
    args = ap.parse_args(argv)
    if args.from_json:
        data = json.loads(JSON_OUT.read_text())
        if args.cost:
            data["cli_cost"] = measure_cost(args.seed)
            JSON_OUT.write_text(json.dumps(data, indent=1) + "\n")
    else:
        wanted = [c for c in args.cases.split(",") if c]
        data = {"args": vars(args), "cases": []}
        if JSON_OUT.exists() and wanted:
            old = json.loads(JSON_OUT.read_text())
            data["cases"] = [c for c in old.get("cases", []) if c["name"] not in wanted]
        for case in cases():
            if wanted and case["name"] not in wanted:
                continue
            print(f"{case['name']}: planning", flush=True)
            t = time.perf_counter()
            data["cases"].append(run_case(case, args.draws, args.time_limit, args.robust_limit, args.seed))
            print(f"{case['name']}: done in {time.perf_counter() - t:.0f} s", flush=True)
            order = [c["name"] for c in cases()]
            data["cases"].sort(key=lambda c: order.index(c["name"]) if c["name"] in order else 99)
            JSON_OUT.write_text(json.dumps(data, indent=1) + "\n")
    if args.cost and not args.from_json:
        data["cli_cost"] = measure_cost(args.seed)
        JSON_OUT.write_text(json.dumps(data, indent=1) + "\n")
    figs = figures(data["cases"])
    text = markdown(data["cases"], data.get("args", {}))
    text += "\n" + "\n".join(USAGE)
    if data.get("cli_cost"):
        text += "\n" + "\n".join(cost_markdown(data["cli_cost"]))
    if args.bench is not None:
        sys.path.insert(0, str(REPO / "benchmarks"))
        import robust_cases

        text += ("\n## What --robust costs\n\nEach row run to proof, nominal search then robust search in one process on a shared "
                 "2-core machine (`python benchmarks/robust_cases.py`; node tuples do not depend on the load):\n\n"
                 + "\n".join(robust_cases.table(json.loads(args.bench.read_text()))) + "\n")
    if figs:
        text += "\n## Figures\n\n" + "\n".join(f"![{f}](img/{f})" for f in figs) + "\n"
    MD_OUT.write_text(text)
    print(f"wrote {MD_OUT.relative_to(REPO)}, {len(figs)} figure(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
