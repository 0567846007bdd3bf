"""The one-screen texts: the stage table, the plan summary and the MuJoCo tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def format_table(rows: list[list[str]], header: list[str], align: str | None = None) -> str:
    """A plain-text table; ``align`` has one of 'l'/'r' per column."""
    align = align or "l" * len(header)
    cells = [header] + rows
    widths = [max(len(r[c]) for r in cells) for c in range(len(header))]

    def line(r: list[str]) -> str:
        return "  ".join(v.ljust(w) if a == "l" else v.rjust(w) for v, w, a in zip(r, widths, align)).rstrip()

    return "\n".join([line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows])


def stage_table(record: Any) -> str:
    """The stage-count table (P0 .. P4 and what each stage removed)."""
    rows = [[r["set"], f"{r['count']:,}", f"{r['removed']:,}" if r["removed"] else "", r["by"]] for r in record.count_table()]
    return format_table(rows, ["set", "points", "removed", "stage"], "lrrl")


def _thr(v: float) -> str:
    return "never" if not np.isfinite(v) else f"{v:.2f}"


def _search_line(n: int, s: Any) -> str:
    if s.n_hull is None:  # the exact branch and bound does not count what it prunes
        return f"{n}P {s.n_configurations:,} searched exactly by branch and bound ({s.n_evaluated or 0:,} evaluated)"
    return f"{n}P {s.n_configurations:,} searched, {s.n_hull:,} pass the hull test, {s.n_hold_all:,} hold every screw"


def summary(plan: Any, out: str | Path, no_report: bool = False) -> str:
    """The one-screen summary of a plan."""
    part, cfg = plan.part, plan.config
    lines = [
        f"{part.source}: {len(part.mesh.faces):,} faces; mass {part.mass_kg:.3f} kg ({part.mass_source}); "
        f"COM ({', '.join(f'{v:.1f}' for v in part.com)}) mm ({part.com_source})",
        "candidates: " + "  ".join(f"{k} {v:,}" for k, v in plan.record.counts().items()),
        "configurations: " + "  ".join(_search_line(n, s) for n, s in plan.searches.items()),
    ]
    c = plan.chosen
    if c is None:
        lines.append("no configuration found")
        return "\n".join(lines)
    holds = c.holds_all_by(cfg.model)
    verdict = "holds every screw" if holds else "does NOT hold every screw"
    model_name = "area model (ring contacts, friction, vacuum preload)" if cfg.model == "area" else "point model (paper)"
    lines += [
        "",
        f"PLAN: {c.n} balloon hands ({plan.cup.name}), chosen by the {model_name}: {verdict} at {cfg.press_n:g} N; "
        f"COM margin {c.margin:.1f} mm; table at z = {plan.table_z_mm:.1f} mm",
    ]
    rows = [
        [str(m.id), f"{m.x:.1f}", f"{m.y:.1f}", f"{m.contact_z:.1f}", f"{np.degrees(np.arccos(min(1.0, m.normal[2]))):.1f}",
         f"{m.extension_mm:.1f}" + ("" if m.in_stroke else " (!)")]
        for m in c.modules
    ]
    lines.append(format_table(rows, ["module", "x mm", "y mm", "contact z mm", "tilt deg", "extension mm"], "rrrrrr"))
    lines.append("")
    rows = []
    disagree = []
    for v, a in zip(c.verdicts, c.area):
        eq = "yes" if v.in_equilibrium else f"no ({v.residual_moment:.0f} N·mm)"
        cap = a.lp.capacity if a.lp.feasible_at_zero else 0.0
        flag = "" if v.holds == a.lp_holds else "  <- models disagree"
        if flag:
            disagree.append(v.screw.id)
        rows.append([v.screw.id, "holds" if v.holds else "FAILS", f"{v.worst_force:.2f}", _thr(v.threshold), eq,
                     "holds" if a.lp_holds else "FAILS", _thr(cap),
                     ("ok" if a.compliance_holds else "NO") + f" ({_thr(a.compliance.threshold)} N{', ' + a.compliance.first_limit if a.compliance.first_limit else ''})" + flag])
    lines.append(format_table(
        rows,
        ["screw", "point", "worst force N", "threshold N", "equilibrium", "area LP", "capacity N", "compliance (first limit)"],
        "llrrllrl",
    ))
    if disagree:
        lines.append(f"the point and area models disagree on screw(s) {', '.join(disagree)}: the point model's least squares "
                     "is not an equilibrium there (see the 'equilibrium' column)")
    others = [n for n, k in plan.by_n.items() if k is not None and n != c.n]
    for n in others:
        k = plan.by_n[n]
        failing = [v.screw.id for v in k.verdicts if not v.holds]
        afail = [v.screw.id for v, a in zip(k.verdicts, k.area) if not a.lp_holds]
        lines.append(
            f"best {n}P: point model "
            + (f"fails screws {', '.join(failing)}" if failing else "holds every screw")
            + f" (worst threshold {_thr(k.worst_threshold)} N); area model "
            + (f"fails screws {', '.join(afail)}" if afail else "holds every screw")
            + f" (worst capacity {_thr(k.area_worst_capacity)} N); margin {k.margin:.1f} mm"
        )
    lines.append(f"wrote {Path(out) / 'plan.json'}, table1.csv/.md/.tex, stages.ply" + ("" if no_report else ", figures, cell_sheet.pdf, report.html"))
    return "\n".join(lines)


def sim_markdown(result: dict[str, Any], exp: dict[str, Any] | None) -> str:
    """The MuJoCo verdicts (and experiments) as Markdown tables."""
    lines: list[str] = []
    if any(result.get("configurations", {}).values()):
        lines = ["MuJoCo check (simulation, not hardware): per configuration and screw", "",
                 "| n | screw | MuJoCo | moved mm | tilt deg | MuJoCo threshold N | point | point threshold N | area LP | LP capacity N |",
                 "|---|---|---|---:|---:|---:|---|---:|---|---:|"]

    def thr(v: Any) -> str:
        return "never" if v is None else f"{float(v):.1f}"

    for n, rows in result["configurations"].items():
        for r in rows:
            lines.append(f"| {n} | {r['id']} | {'holds' if r['mujoco_holds'] else 'fails'} | {r['max_displacement_mm']:.3g} | {r['max_tilt_deg']:.3g} | "
                         f"{thr(r['mujoco_threshold_n'])} | {'holds' if r['point_holds'] else 'fails'} | {thr(r['point_threshold_n'])} | "
                         f"{'holds' if r['area_holds'] else 'fails'} | {thr(r['area_capacity_n'])} |")
    a = result.get("agreement", {"pairs": 0})
    if a["pairs"]:
        lines += ["", f"Agreement with MuJoCo: point model {a['point']}/{a['pairs']} ({100 * a['point'] / a['pairs']:.0f}%), "
                      f"area model {a['area']}/{a['pairs']} ({100 * a['area'] / a['pairs']:.0f}%). Run time {result.get('run_time_s', 0)} s."]
    if exp:
        presses = exp["presses_n"]
        head = " | ".join(f"balloons {p:g} N | clamp {p:g} N" for p in presses)
        lines += ["", f"Simulated repeatability ({exp['cycles']} press-and-turn cycles, torque {exp['torque_nmm']:g} N·mm, tool jitter "
                      f"sigma {exp['sigma_mm']:g} mm, clamp {exp['clamp_force_n']:g} N; {exp['note']}; run time {exp.get('run_time_s', 0)} s)", "",
                  f"| screw | {head} |", "|---|" + "---:|" * (2 * len(presses))]
        for r in exp["rows"]:
            vals = " | ".join(f"{100 * r[f'balloons_{p:g}N']:.0f}% | {100 * r[f'clamp_{p:g}N']:.0f}%" for p in presses)
            lines.append(f"| {r['id']} | {vals} |")
    return "\n".join(lines) + "\n"
