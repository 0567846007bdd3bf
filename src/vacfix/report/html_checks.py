"""The page's checks beyond the plan: MuJoCo's verdicts and the Monte-Carlo draws (sim.json), and the
plan over the uncertainty set (plan.json's robustness section)."""

from __future__ import annotations

import base64
import html
from typing import Any

from vacfix.report.data import MODEL_TITLES, PlanView
from vacfix.report.html_markup import bound_text, html_table, none_inf, press_text


def sim_section(sim: dict[str, Any]) -> str:
    """The MuJoCo check: per configuration and screw MuJoCo beside the models, the agreement, every row where a model
    says "holds" and MuJoCo fails, the Monte-Carlo draws and the repeatability study (whichever sim.json has)."""
    result = sim.get("simulation", sim) if isinstance(sim.get("simulation"), dict) else sim
    rows, classes = [], []

    def word(x: Any) -> str:
        return "" if x is None else ("holds" if x else "FAILS")

    def cls(x: Any) -> str:
        return "" if x is None else ("ok" if x else "fail")

    for n, rs in (result.get("configurations") or {}).items():
        for r in rs:
            th = r.get("mujoco_threshold_n")
            rows.append([f"{n}P", str(r["id"]), word(r["mujoco_holds"]), "never" if th is None else f"{th:.2f}",
                         f"{r['max_displacement_mm']:.3g}", f"{r['max_tilt_deg']:.3g}", word(r.get("compliance_holds")),
                         word(r.get("area_holds")), word(r.get("point_holds"))])
            classes.append(["", "", cls(r["mujoco_holds"]), "", "", "", cls(r.get("compliance_holds")), cls(r.get("area_holds")),
                            cls(r.get("point_holds"))])
    out = "<h2 id='mujoco'>MuJoCo check (simulation, not hardware)</h2>" + html_table(
        ["config", "screw", "MuJoCo", "MuJoCo threshold N", "moved mm", "tilt °", "compliance", "LP bound", "point"], rows, classes, tid="mujoco-rows")
    agreement = result.get("agreement") or {}
    models = agreement.get("models") or {}
    if models:
        parts = []
        for m in ("compliance", "lp", "point"):
            a = models.get(m)
            if a and a.get("pairs"):
                parts.append(f"{MODEL_TITLES[m]} {a['agree']}/{a['pairs']}" + (f" ({a['percent']:g}%)" if a.get("percent") is not None else ""))
        out += "<p class='note'>Agreement with MuJoCo: " + "; ".join(parts) + ".</p>"
    false = result.get("model_holds_mujoco_fails") or []
    if false:
        frows = [[f"{r['n']}P", str(r["id"]), MODEL_TITLES.get(r["model"], r["model"]),
                  "never" if r.get("model_threshold_n") is None else f"{r['model_threshold_n']:.2f}",
                  "never" if r.get("mujoco_threshold_n") is None else f"{r['mujoco_threshold_n']:.2f}",
                  f"{r['max_displacement_mm']:.3g}", f"{r['max_tilt_deg']:.3g}", "yes" if r.get("seal_lost") else "no"] for r in false]
        out += ("<h3>Every row where a model says “holds” and MuJoCo fails</h3>"
                + html_table(["config", "screw", "model", "model threshold N", "MuJoCo threshold N", "moved mm", "tilt °", "seal lost"], frows,
                              [["", "", "", "", "fail", "", "", ""]] * len(frows), tid="mujoco-false-holds"))
    else:
        out += "<p class='note'>No row where a model says “holds” and MuJoCo fails.</p>"
    mc = sim.get("monte_carlo")
    if isinstance(mc, dict) and mc.get("screws"):
        mrows = [[str(r["id"]), f"{r['holds']}/{mc['draws']}", f"{100 * r['fraction']:.1f}%", f"{100 * r['lower_95']:.1f}%",
                  "-" if r.get("worst_holds") is None else ("holds" if r["worst_holds"] else "FAILS")] for r in mc["screws"]]
        mcls = [["", "", "ok" if r["fraction"] >= 0.99 else "fail", "", "" if r.get("worst_holds") is None else ("ok" if r["worst_holds"] else "fail")]
                for r in mc["screws"]]
        out += (f"<h3 id='monte-carlo'>Monte-Carlo: {mc['draws']} draws of the uncertainty set ({html.escape(str(mc.get('uncertainty_text', '')))}), "
                f"the {mc.get('n')}-module plan</h3>"
                + html_table(["screw", "draws holding", "fraction", "95% lower bound (Wilson)", "worst case over the set"], mrows, mcls, tid="mc-rows"))
    exp = sim.get("experiments")
    if exp:
        presses = exp["presses_n"]
        head = ["screw"] + [f"{k} {p:g} N" for p in presses for k in ("balloons", "clamp")]
        erows = [[str(r["id"])] + [f"{100 * r[f'{k}_{p:g}N']:.0f}%" for p in presses for k in ("balloons", "clamp")] for r in exp["rows"]]
        out += f"<h3>Simulated repeatability ({exp['cycles']} cycles; {html.escape(exp['note'])})</h3>" + html_table(head, erows)
    return out


def mc_rows(sim: dict[str, Any] | None, n: int | None) -> dict[str, dict[str, Any]]:
    """sim.json's Monte-Carlo rows of configuration n, by screw id (empty when there are none)."""
    mc = (sim or {}).get("monte_carlo")
    if not isinstance(mc, dict) or mc.get("n") != n:
        return {}
    return {str(r.get("id")): r for r in mc.get("screws", []) if isinstance(r, dict)}


def robustness_section(view: PlanView, images: dict[str, bytes], sim: dict[str, Any] | None = None) -> str:
    """The plan over the uncertainty set: the verdict, per screw nominal vs worst case and the driver, the COM margin,
    the other configurations, what to do, and the figure (COM region and polygons on the top view, the bars)."""
    from vacfix.report.summary import margin_line
    from vacfix.robust.worst import GROUP_NAMES

    rob = view.plan.robustness
    if rob is None:
        return ""
    a = rob.chosen
    cls = "ok" if rob.is_robust else ("mixed" if a is not None and a.holds_nominal else "fails")
    how = ("chosen by its worst case over the set (--robust: the robust search)" if rob.mode == "robust"
           else "the nominal plan, assessed over the set (vacfix plan --robust chooses by the worst case)")
    out = [f"<h2 id='robustness'>Robustness over the uncertainty set</h2><p id='robust-verdict' class='headline {cls}'>"
           f"<b>{html.escape(rob.verdict())}</b></p>",
           f"<p class='note'>The uncertainty set: {html.escape(rob.uncertainty.describe())}. The plan: {html.escape(how)}; "
           f"robust work {rob.time_s:.1f} s.</p>"]
    if a is not None:
        mc = mc_rows(sim, rob.chosen_n)
        header = ["screw", "nominal N", "what gives (nominal)", "worst case N", "what gives (worst)", "worst found N", "driver", "over the set"]
        if mc:
            header += ["MuJoCo draws holding", "95% lower bound"]
        rows, classes = [], []
        for s in a.screws:
            row = [s.id, press_text(s.nominal_n), s.nominal_limit or "-", press_text(s.worst_n), s.worst_limit or "-", press_text(s.upper_n),
                   GROUP_NAMES.get(s.driver, s.driver) or "-", "holds" if s.holds_worst else "FAILS"]
            cl = ["", "ok" if s.holds_nominal else "fail", "", "ok" if s.holds_worst else "fail", "", "", "", "ok" if s.holds_worst else "fail"]
            if mc:
                r = mc.get(s.id, {})
                frac, low = r.get("fraction"), r.get("lower_95")
                row += ["-" if frac is None else f"{100 * frac:.1f}% ({r.get('holds')}/{(sim or {}).get('monte_carlo', {}).get('draws')})",
                        "-" if low is None else f"{100 * low:.1f}%"]
                cl += ["", ""]
            rows.append(row)
            classes.append(cl)
        out.append(html_table(header, rows, classes, tid="robust-screws"))
        margin = margin_line(a)
        if margin:
            out.append(f"<p class='note'>{html.escape(margin)}.</p>")
        if a.notes:
            out.append("<p class='note'>How: " + html.escape("; ".join(a.notes)) + ".</p>")
    others = [(n, o) for n, o in sorted(rob.assessments.items()) if n != rob.chosen_n and o is not None]
    if others:
        out.append("<ul>" + "".join(f"<li>{n}P over the set: {'holds' if o.holds_worst else 'fails'} (worst screw {press_text(o.worst_n)} N; "
                                    f"nominal {'holds' if o.holds_nominal else 'fails'})</li>" for n, o in others) + "</ul>")
    if rob.messages:
        out.append("<ul id='robust-messages'>" + "".join(f"<li>{html.escape(m)}</li>" for m in rob.messages) + "</ul>")
    if rob.searches:
        srows = [[f"{n}", "proven" if s.get("proven") else "stopped", press_text(none_inf(s.get("key_n"))), bound_text(none_inf(s.get("bound_n"))),
                  f"{s.get('rounds', 0)} + {s.get('warm_rounds', 0)} on a lattice", f"{s.get('cases_used', 0):,} of {s.get('cases_total', 0):,}",
                  f"{float(s.get('time_s', 0.0)):.1f}"] for n, s in sorted(rob.searches.items())]
        out.append("<h3>Robust search</h3>" + html_table(["modules", "search", "worst-case key N", "bound N", "rounds", "load cases used", "time s"],
                                                            srows, tid="robust-search"))
    if "fig_robust" in images:
        data = base64.b64encode(images["fig_robust"]).decode("ascii")
        out.append(f"<figure><img alt='fig_robust' src='data:image/png;base64,{data}'><figcaption class='note'>The plan over the "
                   "uncertainty set: the COM tolerance region (orange) and how far the COM may move before a screw fails, with the "
                   "other quantities nominal (green) and at their worst (red, dashed); per screw the nominal and worst-case first-limit "
                   "press, with the MuJoCo Monte-Carlo hold fraction above each screw once `vacfix simulate --samples N` has run. "
                   "Print version: fig_robust.png (300 dpi).</figcaption></figure>")
    return "".join(out)
