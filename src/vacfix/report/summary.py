"""The one-screen texts: the stage table, the plan's summary, and the MuJoCo check as Markdown.

The headline speaks for the judge only; the LP bound and the paper's point
model are columns beside it, so a reader never sees "holds" above a
failing column.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vacfix.candidates.record import StageRecord
from vacfix.results import Configuration, Plan, fmt_press

JUDGE_NAMES = {"compliance": "compliance judge (what the balloons do)", "point": "point model (the paper's)"}


def format_table(rows: Sequence[Sequence[str]], header: Sequence[str], align: str | None = None) -> str:
    """A plain-text table; ``align`` has one of 'l'/'r' per column."""
    align = align or "l" * len(header)
    cells = [list(header)] + [list(r) for r in rows]
    widths = [max(len(r[c]) for r in cells) for c in range(len(header))]

    def line(r: list[str]) -> str:
        return "  ".join(v.ljust(w) if a == "l" else v.rjust(w) for v, w, a in zip(r, widths, align)).rstrip()

    return "\n".join([line(cells[0]), "  ".join("-" * w for w in widths)] + [line(r) for r in cells[1:]])


def stage_table(record: StageRecord) -> str:
    """The stage-count table (P0 .. P4 and what each stage removed)."""
    rows = [[r["set"], f"{r['count']:,}", f"{r['removed']:,}" if r["removed"] else "", r["by"]] for r in record.count_table()]
    return format_table(rows, ["set", "points", "removed", "stage"], "lrrl")


def _held(holds: bool) -> str:
    return "holds" if holds else "FAILS"


def search_line(c: Configuration | None, n: int) -> str:
    """How the n-module search ended, in a few words."""
    if c is None:
        return f"{n}P none admissible"
    s = c.search
    state = "proven optimum" if s.proven else f"stopped, bound {fmt_press(s.bound)} N (gap {fmt_press(s.gap)} N)"
    return f"{n}P {state}, {s.time_s:.1f} s, {s.counts.get('scored', 0):,} configurations scored"


def verdict_rows(c: Configuration) -> list[list[str]]:
    """Per screw: the judge's verdict and first limit, the LP bound, the point model."""
    rows = []
    for v in c.verdicts:
        eq = "" if v.in_equilibrium else f" (not an equilibrium: {v.residual_moment:.0f} N·mm)"
        rows.append([
            v.screw.id,
            _held(v.holds),
            fmt_press(v.threshold),
            v.verdict.limit or "-",
            f"{min(v.cup_forces):.2f}",
            f"at most {fmt_press(v.lp.threshold)}",
            f"{_held(v.point.holds)} ({fmt_press(v.point.threshold)} N){eq}",
        ])
    return rows


def plan_summary(plan: Plan, out: str | Path | None = None, written: Sequence[str] = (), robustness: Any = None) -> str:
    """The one-screen summary of a plan (with ``robustness``, a :class:`vacfix.robust.plan.Robustness`: its worst case)."""
    part, cfg = plan.part, plan.config
    judge = plan.judge
    lines = [
        f"{part.source}: {len(part.mesh.faces):,} faces; mass {part.mass_kg:.3f} kg ({part.mass_source}); "
        f"COM ({', '.join(f'{v:.1f}' for v in part.com)}) mm ({part.com_source})",
        "candidates: " + "  ".join(f"{k} {v:,}" for k, v in plan.record.counts().items()),
        "search: " + "; ".join(search_line(plan.by_n.get(n), n) for n in plan.searches),
    ]
    c = plan.chosen
    if c is None:
        lines.append("no admissible configuration: " + "; ".join(w for w in plan.warnings if w.startswith("no ")))
        return "\n".join(lines)
    verdict = "holds every screw" if c.holds_all else "does NOT hold every screw"
    lines += [
        "",
        f"PLAN ({cfg.profile} profile): {c.n} balloon hands ({plan.cup.name}); the {JUDGE_NAMES[judge]} says it {verdict} "
        f"at {cfg.press_n:g} N (worst screw {fmt_press(c.worst_threshold)} N{'' if c.search.proven else ', best found'}); "
        f"COM margin {c.margin:.1f} mm; table at z = {c.table_z_mm:.1f} mm",
    ]
    rows = [[str(m.id), f"{m.x:.1f}", f"{m.y:.1f}", f"{m.contact_z:.1f}", f"{m.tilt_deg:.1f}", f"{m.seat_flatness_mm:.2f}",
             f"{m.extension_mm:.1f}"] for m in c.modules]
    lines.append(format_table(rows, ["module", "x mm", "y mm", "contact z mm", "tilt deg", "seat flat mm", "extension mm"], "rrrrrrr"))
    lines.append("")
    judge_head = "judge" if judge == "compliance" else "judge (point)"
    lines.append(format_table(verdict_rows(c), ["screw", judge_head, "first limit N", "what gives", "min cup force N",
                                                 "LP bound N", "point model (paper)"], "llrlrll"))
    for n, k in plan.by_n.items():
        if n == c.n:
            continue
        if k is None:
            continue
        failing = [v.screw.id for v in k.failing]
        lines.append(f"best {n}P: " + (f"fails screw(s) {', '.join(failing)}" if failing else "holds every screw")
                     + f" (worst {fmt_press(k.worst_threshold)} N); LP bound {fmt_press(k.worst_by('lp'))} N; "
                     + f"point model {'holds' if k.holds_all_by('point') else 'fails'}; margin {k.margin:.1f} mm")
    if robustness is not None:
        lines += [""] + robustness_lines(robustness, plan.timings, skip=plan.warnings)
    if out is not None and written:
        lines.append(f"wrote {Path(out)}: {', '.join(written)}")
    return "\n".join(lines)


def robustness_rows(a: Any) -> list[list[str]]:
    """Per screw of a robust assessment: nominal and worst-case first-limit press, what gives, the driver, the worst-case verdict."""
    from vacfix.robust.worst import GROUP_NAMES

    return [[s.id, fmt_press(s.nominal_n), fmt_press(s.worst_n), s.worst_limit or "-", GROUP_NAMES.get(s.driver, s.driver) or "-",
             _held(s.holds_worst)] for s in a.screws]


def margin_line(a: Any) -> str:
    """The COM margin of an assessment with polygons, in a sentence (empty without)."""
    poly, nom = a.polygon, a.polygon_nominal
    if poly is None:
        return ""
    if not poly.holds_at_nominal:
        text = "COM margin: none; a screw fails even with the COM at its nominal position and the other quantities at their worst"
    else:
        u = poly.worst_direction
        text = (f"COM margin: the COM may move {fmt_press(poly.min_radius_mm)} mm towards ({u[0]:+.2f}, {u[1]:+.2f}) before a screw "
                f"fails (others at their worst); the COM region holds up to {poly.com_scale:.2f} x its size" if math.isfinite(poly.com_scale)
                else f"COM margin: the COM may move {fmt_press(poly.min_radius_mm)} mm in its worst direction (others at their worst)")
    if nom is not None:
        text += (f"; {fmt_press(nom.min_radius_mm)} mm with everything else nominal" if nom.holds_at_nominal
                 else "; none with everything else nominal either")
    return text


def robustness_lines(rob: Any, timings: dict[str, float] | None = None, skip: Sequence[str] = ()) -> list[str]:
    """The robustness part of the summary: the verdict, per screw nominal vs worst case, the COM margin, the messages
    (but those in ``skip``, the plan's warnings, printed already)."""
    head = "ROBUST PLAN (--robust: chosen by its worst case)" if rob.mode == "robust" else "ROBUSTNESS"
    lines = [f"{head} over the uncertainty set ({rob.uncertainty.describe()}): {rob.verdict()}"]
    a = rob.chosen
    if a is not None:
        lines.append(format_table(robustness_rows(a), ["screw", "nominal N", "worst case N", "what gives (worst)", "driver", "worst case"],
                                  "lrrlll"))
        margin = margin_line(a)
        if margin:
            lines.append(margin)
    for n, other in sorted(rob.assessments.items()):
        if n != rob.chosen_n and other is not None:
            lines.append(f"{n}P over the set: {'holds' if other.holds_worst else 'fails'} (worst screw {fmt_press(other.worst_n)} N, "
                         f"nominal {'holds' if other.holds_nominal else 'fails'})")
    lines += [f"- {m}" for m in rob.messages if m not in skip]
    if timings:
        nominal = sum(v for k, v in timings.items() if k != "robust")
        lines.append(f"robust cost: {rob.time_s:.1f} s over the nominal plan's {nominal:.1f} s")
    return lines


def monte_carlo_markdown(mc: dict[str, Any]) -> list[str]:
    """``simulate --samples``: per screw the MuJoCo hold fraction over the draws, its 95 % lower bound, the worst case."""

    def thr(v: Any) -> str:
        return "never" if v is None else f"{float(v):.2f}"

    lines = ["", f"Monte-Carlo check (MuJoCo, not hardware): the {mc.get('n')}-module plan, {mc['draws']} uniform draws of the "
                 f"uncertainty set ({mc.get('uncertainty_text', '')}), seed {mc.get('seed')}, every screw pressed to {mc['press_n']:g} N; "
                 f"run time {mc.get('time_s', 0)} s", "",
             "| screw | draws holding | fraction | 95% lower bound (Wilson) | worst case | worst case N | nominal N | not settled | blew up |",
             "|---|---:|---:|---:|---|---:|---:|---:|---:|"]
    for r in mc["screws"]:
        worst = "-" if r.get("worst_holds") is None else ("holds" if r["worst_holds"] else "fails")
        lines.append(f"| {r['id']} | {r['holds']}/{mc['draws']} | {100 * r['fraction']:.1f}% | {100 * r['lower_95']:.1f}% | {worst} | "
                     f"{thr(r.get('worst_threshold_n'))} | {thr(r.get('nominal_threshold_n'))} | {r.get('not_settled', 0)} | "
                     f"{r.get('blew_up', 0)} |")
    low = mc.get("worst_holds_below_99") or []
    if low:
        verdict = f"Screws the worst case calls 'holds' that hold in fewer than 99 % of the draws: {', '.join(map(str, low))}."
    elif any(r.get("worst_holds") for r in mc["screws"]):
        verdict = "Every screw the worst case calls 'holds' holds in at least 99 % of the draws."
    else:
        verdict = "The worst case calls no screw 'holds' over this set."
    lines += ["", verdict + f" (Worst case from {mc.get('worst_case_from', 'plan.json')}.)"]
    return lines


def sim_markdown(result: dict[str, Any], exp: dict[str, Any] | None, mc: dict[str, Any] | None = None) -> str:
    """The MuJoCo check beside all three models, every row where a model holds and MuJoCo fails, and (with ``mc``,
    ``simulate --samples``) the Monte-Carlo hold fractions beside the worst-case verdict."""
    lines: list[str] = []

    def thr(v: Any) -> str:
        return "never" if v is None or (isinstance(v, float) and math.isinf(v)) else f"{float(v):.1f}"

    def held(v: Any) -> str:
        return "-" if v is None else ("holds" if v else "fails")

    configs = result.get("configurations", {})
    if any(configs.values()):
        lines = ["MuJoCo check (simulation, not hardware): per configuration and screw", "",
                 "| n | screw | MuJoCo | moved mm | tilt deg | MuJoCo threshold N | judge (compliance) | judge threshold N | LP bound N | point | point threshold N |",
                 "|---|---|---|---:|---:|---:|---|---:|---:|---|---:|"]
        for n, rows in configs.items():
            for r in rows:
                lines.append(
                    f"| {n} | {r['id']} | {held(r['mujoco_holds'])}{'' if r.get('settled', True) else ' (tips under gravity)'} | "
                    f"{r['max_displacement_mm']:.3g} | {r['max_tilt_deg']:.3g} | {thr(r['mujoco_threshold_n'])} | "
                    f"{held(r.get('compliance_holds'))} | {thr(r.get('compliance_threshold_n'))} | {thr(r.get('area_capacity_n'))} | "
                    f"{held(r.get('point_holds'))} | {thr(r.get('point_threshold_n'))} |")
    agreement = result.get("agreement", {})
    models = agreement.get("models", {})
    if models:
        parts = [f"{name} {m['agree']}/{m['pairs']} ({100.0 * m['agree'] / m['pairs']:.0f}%)" for name, m in models.items() if m.get("pairs")]
        lines += ["", "Agreement with MuJoCo: " + ", ".join(parts) + f". Run time {result.get('run_time_s', 0)} s."]
    wrong = result.get("model_holds_mujoco_fails", [])
    if wrong:
        lines += ["", "Rows where a model says 'holds' and MuJoCo fails:", ""]
        lines += [f"- {w.get('model')}: {w.get('n')}P screw {w.get('id')} (model {thr(w.get('model_threshold_n'))} N, "
                  f"MuJoCo {thr(w.get('mujoco_threshold_n'))} N)" for w in wrong]
    elif configs:
        lines += ["", "No row where a model says 'holds' and MuJoCo fails."]
    if exp:
        presses = exp["presses_n"]
        head = " | ".join(f"balloons {p:g} N | clamp {p:g} N" for p in presses)
        lines += ["", f"Simulated repeatability ({exp['cycles']} press-and-turn cycles, torque {exp['torque_nmm']:g} N·mm, tool jitter "
                      f"sigma {exp['sigma_mm']:g} mm, clamp {exp['clamp_force_n']:g} N; {exp['note']}; run time {exp.get('run_time_s', 0)} s)", "",
                  f"| screw | {head} |", "|---|" + "---:|" * (2 * len(presses))]
        for r in exp["rows"]:
            vals = " | ".join(f"{100 * r[f'balloons_{p:g}N']:.0f}% | {100 * r[f'clamp_{p:g}N']:.0f}%" for p in presses)
            lines.append(f"| {r['id']} | {vals} |")
    if mc:
        lines += monte_carlo_markdown(mc)
    return "\n".join(lines) + "\n"
