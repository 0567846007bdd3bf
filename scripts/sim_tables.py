"""Write docs/simulation.md and docs/simulation.json: MuJoCo against the three quasi-static models.

    python scripts/sim_tables.py                       # every case (needs the [sim] extra)
    python scripts/sim_tables.py --quick               # the bundled example only
    python scripts/sim_tables.py --max-screws 5        # the first 5 screws of each part
    python scripts/sim_tables.py --experiments         # also the repeatability study (and docs/img/fig_sr.png)

Each case (the bundled example and every shared mesh of ../shared/meshes/cases.yaml,
the cases tests/conftest.py ``load_cases()`` reads) is planned by
``vacfix.pipeline.plan`` with the default profile and access checks and a node
budget instead of a time limit (the same plans on any machine), written with
``vacfix.io.plan_file.write_plan_files`` and read back with ``read_plan`` as every
consumer reads it. The chosen configuration and the best 2-module one are then
simulated screw by screw (``vacfix.sim.simulate_plan``) beside each model's verdict.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from vacfix.config import Config
from vacfix.errors import VacfixError
from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
from vacfix.inputs.mesh import load_mesh
from vacfix.inputs.screws import load_screws
from vacfix.io.plan_file import read_plan, write_plan_files
from vacfix.pipeline import plan
from vacfix.report import load_plan_mesh
from vacfix.report.summary import sim_markdown
from vacfix.sim import MODELS, experiments, simulate_plan

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
BUDGET = 200_000
"""Node budget per n-module search (time_limit_s=0): reproducible plans."""
MODEL_TITLES = {"compliance": "compliance (the judge)", "lp": "LP (area model)", "point": "point model (the paper's)"}


def fmt_n(v: float | None) -> str:
    return "never" if v is None else f"{v:.1f}"


def load_cases() -> list[dict[str, Any]]:
    """The shared meshes, as tests/conftest.py ``load_cases()`` reads them."""
    path = MESHES / "cases.yaml"
    return yaml.safe_load(path.read_text())["cases"] if path.exists() else []


def case_inputs(max_screws: int | None, quick: bool) -> list[tuple[str, Any, list[Any]]]:
    out = [("bundled example (casing)", load_mesh(CASING_MESH, mass_kg=CASING_MASS_KG), list(load_screws(CASING_SCREWS).screws))]
    if not quick:
        for c in load_cases():
            part = load_mesh(MESHES / c["file"], units=c["units"], up=c["up"], mass_kg=c["mass_kg"])
            out.append((c["name"], part, list(load_screws(MESHES / c["screws"]).screws)))
    return [(name, part, screws[:max_screws] if max_screws else screws) for name, part, screws in out]


def draw_fig_sr(exp: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    ids = [r["id"] for r in exp["rows"]]
    x = np.arange(len(ids))
    fig, ax = plt.subplots(figsize=(7.0, 2.6), constrained_layout=True)
    for k, (key, label, colour) in enumerate([("balloons_18N", "balloons 18 N", "#1a9850"), ("balloons_25N", "balloons 25 N", "#d73027"),
                                              ("clamp_18N", "clamp 18 N", "#91bfdb"), ("clamp_25N", "clamp 25 N", "#4575b4")]):
        ax.bar(x + (k - 1.5) * 0.2, [100 * r[key] for r in exp["rows"]], 0.2, label=label, color=colour)
    ax.set_xticks(x, ids)
    ax.set_xlabel("screw")
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(0, 105)
    ax.set_title("Simulated repeatability (MuJoCo, not hardware): balloons vs rigid clamp", fontsize=8)
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    fig.savefig(path, dpi=200)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the bundled example only")
    ap.add_argument("--max-screws", type=int, default=None, help="simulate only the first N screws of each part (planned with them only)")
    ap.add_argument("--budget", type=int, default=BUDGET, help=f"node budget per n-module search [{BUDGET:,}]")
    ap.add_argument("--experiments", action="store_true", help="also the repeatability study on the example, and redraw docs/img/fig_sr.png")
    args = ap.parse_args(argv)
    cfg = Config(time_limit_s=0, search_budget=args.budget)
    t_all = time.perf_counter()
    sections: list[str] = []
    summary: list[dict[str, Any]] = []
    total = {m: {"pairs": 0, "agree": 0} for m in MODELS}
    judge_holds_mj_fails: list[dict[str, Any]] = []
    any_holds_mj_fails: list[dict[str, Any]] = []
    results: dict[str, Any] = {}
    exp = None
    with tempfile.TemporaryDirectory() as tmpdir:
        for k, (name, part, screws) in enumerate(case_inputs(args.max_screws, args.quick)):
            folder = Path(tmpdir) / f"case{k}"
            folder.mkdir()
            t0 = time.perf_counter()
            try:
                p = plan(part, screws, config=cfg)
            except VacfixError as exc:  # a shared mesh the planner refuses: say so in the doc
                print(f"{name}: {exc}", flush=True)
                sections += [f"## {name}", "", f"Not planned: {exc}", ""]
                continue
            t_plan = time.perf_counter() - t0
            write_plan_files(folder, p)
            pf = read_plan(folder / "plan.json")
            mesh = load_plan_mesh(pf)
            ns = sorted({n for n in (pf.chosen_n, 2) if n is not None and pf.configurations.get(n) is not None})
            t0 = time.perf_counter()
            res = simulate_plan(pf, mesh=mesh, n_values=ns)
            res["run_time_s"] = round(time.perf_counter() - t0, 1)
            print(f"{name}: plan {t_plan:.1f} s, simulation {res['run_time_s']} s ({res['agreement']['pairs']} rows)", flush=True)
            for m in MODELS:
                total[m]["pairs"] += res["agreement"]["models"][m]["pairs"]
                total[m]["agree"] += res["agreement"]["models"][m]["agree"]
            for w in res["model_holds_mujoco_fails"]:
                row = {"case": name, "chosen": w["n"] == pf.chosen_n, **w}
                any_holds_mj_fails.append(row)
                if w["model"] == "compliance":
                    judge_holds_mj_fails.append(row)
            summary.append({"case": name, "chosen_n": pf.chosen_n, "simulated_n": ns, "rows": res["agreement"]["pairs"],
                            "screws": len(pf.screws), "proven": pf.proven})
            results[name] = res
            chosen = "no configuration holds every screw" if pf.chosen_n is None else f"chosen {pf.chosen_n}P"
            sections += [f"## {name}", "",
                         f"{len(pf.screws)} screws; {chosen}{'' if pf.holds_all else ' (the fewest modules that hold is not found: best effort)'}; "
                         f"simulated: {', '.join(f'{n}P' for n in ns)}.", "", sim_markdown(res, None)]
            if k == 0 and args.experiments:
                t0 = time.perf_counter()
                exp = experiments(pf, mesh)
                exp["run_time_s"] = round(time.perf_counter() - t0, 1)
    run_min = (time.perf_counter() - t_all) / 60
    pairs = max(total["compliance"]["pairs"], 1)
    lines = ["# Dynamic check in MuJoCo", "",
             "Each configuration's balloons are simulated in MuJoCo (compliant pads, adhesion = f_max per cup, friction",
             "mu = 0.5; see `vacfix.sim`): settle, ramp the press at each screw to 18 N, hold; the part holds when it moves",
             "less than 1 mm and 1 deg. The MuJoCo threshold is where a longer ramp (40 N/s up to 80 N) first exceeds that.",
             "**These are simulations, not the paper's hardware results.**", "",
             "Written by `python scripts/sim_tables.py"
             + (f" --max-screws {args.max_screws}" if args.max_screws else "") + (" --quick" if args.quick else "")
             + f"` (this run: {run_min:.0f} min on the project's shared 2-core machine). Each case is planned by",
             "`vacfix.pipeline.plan` (default profile: the compliance judge, the access checks as constraints) with a node",
             f"budget of {args.budget:,} per n-module search and no time limit, so the plans are the same on any machine; the plan is",
             "written to plan.json and read back with `vacfix.io.plan_file.read_plan`, and its **chosen** configuration and its",
             "**best 2-module** one are simulated, every screw. Cases: the bundled example and the shared meshes of",
             "`../shared/meshes/cases.yaml` (the ones `tests/conftest.py` `load_cases()` reads); their screws are synthetic.",
             ""]
    if args.max_screws:
        lines += [f"**Reduced run:** only the first {args.max_screws} screws of each part were planned and simulated, to keep the run",
                  "short on the shared machine.", ""]
    lines += ["## Summary", "",
              f"Over **{total['compliance']['pairs']} (configuration, screw) rows** in {len(summary)} parts:", "",
              f"- **Rows where the judge (compliance) says \"holds\" and MuJoCo says \"fails\": {len(judge_holds_mj_fails)}** (the goal is zero)"
              + ("." if not judge_holds_mj_fails else ": " + "; ".join(
                  f"{w['case']} {w['n']}P screw {w['id']} (judge threshold {fmt_n(w['model_threshold_n'])} N, MuJoCo "
                  f"{fmt_n(w['mujoco_threshold_n'])} N; {'the chosen' if w['chosen'] else 'not the chosen'} configuration)"
                  for w in judge_holds_mj_fails) + f". In the chosen configurations alone: {sum(w['chosen'] for w in judge_holds_mj_fails)}."),
              "- Agreement with MuJoCo (same holds/fails verdict at 18 N), per model:", ""]
    lines += ["| model | rows | agree | agreement | says holds, MuJoCo fails |", "|---|---:|---:|---:|---:|"]
    for m in ("compliance", "lp", "point"):
        t = total[m]
        wrong = sum(1 for w in any_holds_mj_fails if w["model"] == m)
        lines.append(f"| {MODEL_TITLES[m]} | {t['pairs']} | {t['agree']} | {100 * t['agree'] / max(t['pairs'], 1):.0f}% | {wrong} |")
    lines += ["", "| part | screws | chosen | simulated | rows |", "|---|---:|---|---|---:|"]
    for s in summary:
        lines.append(f"| {s['case']} | {s['screws']} | {'—' if s['chosen_n'] is None else str(s['chosen_n']) + 'P'} | "
                     f"{', '.join(f'{n}P' for n in s['simulated_n'])} | {s['rows']} |")
    lines += [""] + sections
    if exp is not None:
        lines += ["## The paper's experiments, simulated (bundled example, its plan)", "",
                  "Repeatability as in the paper's Fig. \"sr\": per screw, 10 press-and-turn cycles (loosen, then tighten; 300 N·mm)",
                  "at 18 N and at 25 N without re-alignment, the tool's contact point jittered (sigma 1 mm, seeded); a cycle",
                  "succeeds when the part stays within 1 mm / 1 deg. The same loads on the part held by a rigid two-jaw parallel",
                  "clamp instead (jaws on the two long side faces at the COM, 50 N, friction 0.3), as in the paper's Fig. \"vs\".", "",
                  sim_markdown({"configurations": {}, "agreement": {"pairs": 0}}, exp), "",
                  "![simulated success rates](img/fig_sr.png)", ""]
        draw_fig_sr(exp, REPO / "docs" / "img" / "fig_sr.png")
    (REPO / "docs" / "simulation.md").write_text("\n".join(lines).rstrip() + "\n", encoding="utf-8")
    data = {"budget": args.budget, "max_screws": args.max_screws, "run_time_min": round(run_min, 1),
            "agreement": {m: {**t, "percent": round(100 * t["agree"] / max(t["pairs"], 1), 1)} for m, t in total.items()},
            "rows": total["compliance"]["pairs"], "judge_holds_mujoco_fails": judge_holds_mj_fails,
            "model_holds_mujoco_fails": any_holds_mj_fails, "cases": summary, "results": results, "experiments": exp}
    (REPO / "docs" / "simulation.json").write_text(json.dumps(data, indent=1, default=float) + "\n", encoding="utf-8")
    print(f"wrote docs/simulation.md: {len(judge_holds_mj_fails)} judge-holds/MuJoCo-fails of {pairs} rows; "
          + ", ".join(f"{m} {total[m]['agree']}/{total[m]['pairs']}" for m in MODELS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
