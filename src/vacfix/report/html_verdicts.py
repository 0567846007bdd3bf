"""The plan in words: the headline, each model's verdict per screw, the placement and the search.

Every sentence says exactly what the plan says: the judge's verdict first,
then the LP bound and the other model beside it.
"""

from __future__ import annotations

import math

import numpy as np

from vacfix.report.data import MODEL_TITLES, PlanView
from vacfix.report.html_markup import bound_text, html_table, press_text, screw_list
from vacfix.results import Configuration, ModelVerdict, ScrewVerdict


def model_order(judge: str) -> tuple[str, str, str]:
    """The columns: the judge first, then the LP bound, then the other model."""
    return (judge, "lp", "point" if judge == "compliance" else "compliance")


def model_cell(model: str, v: ScrewVerdict) -> tuple[str, str]:
    """One model's verdict on one screw in words, and its cell class."""
    m: ModelVerdict = getattr(v, model)
    word = "holds" if m.holds else "FAILS"
    if model == "lp":
        text = (f"{word} · at most {press_text(m.threshold)} N with any distribution" if math.isfinite(m.threshold)
                else f"{word} · some distribution holds at any press")
    else:
        limit = f" ({m.limit})" if m.limit else ""
        if not math.isfinite(m.threshold):
            text = f"{word} · no limit at any press"
        elif m.threshold <= 0.0:
            text = f"{word} · not even under gravity alone{limit}"
        else:
            text = f"{word} · first limit {press_text(m.threshold)} N{limit}"
        if model == "point" and not v.in_equilibrium:
            text += f" · not an equilibrium (residual {v.residual_moment:.1f} N·mm, {v.residual_force:.2f} N)"
    return text, "ok" if m.holds else "fail"


def model_summary(model: str, c: Configuration, judge: str) -> str:
    """One model's verdict on a whole configuration in one sentence (the list under the headline)."""
    failing = [v for v in c.verdicts if not getattr(v, model).holds]
    title = MODEL_TITLES[model] + (" (the judge)" if model == judge else "")
    if model == "lp":
        if not failing:
            return (f"{title}: some cup-force distribution holds every screw, the most for the worst screw "
                    f"{press_text(c.worst_by('lp'))} N: an upper bound on any fixture with these contacts, not what passive balloons do")
        return f"{title}: no cup-force distribution at all holds screw(s) {screw_list(failing)}, so no fixture with these contacts can"
    if not failing:
        text = f"{title}: holds every screw (worst first limit {press_text(c.worst_by(model))} N)"
    else:
        text = f"{title}: fails screw(s) " + ", ".join(f"{v.screw.id} ({getattr(v, model).limit or 'fails'} at {press_text(getattr(v, model).threshold)} N)"
                                                       for v in failing)
    if model == "point":
        off = [v for v in c.verdicts if not v.in_equilibrium]
        if off:
            text += f"; its least-squares forces are not an equilibrium for screw(s) {screw_list(off)}"
    return text


def headline(view: PlanView) -> tuple[str, bool]:
    """The plan's verdict in one sentence, exactly as the plan says it, and whether it is a 'holds'."""
    pf = view.plan
    c = view.chosen
    press = f"{view.press:g} N"
    if c is None:
        return (f"No plan: no admissible configuration of {pf.config.n_min}-{pf.config.n_max} balloon hands "
                f"({pf.cup.name}) for this part (see the warnings).", False)
    holds = bool(pf.holds_all and c.holds_all)
    judge = MODEL_TITLES[view.judge]
    if holds:
        verdict = f"holds every screw at {press}"
    else:
        verdict = (f"does NOT hold every screw at {press}: {len(c.failing)} of {len(c.verdicts)} fail ("
                   + "; ".join(f"screw {v.screw.id}: {v.verdict.limit or 'fails'} at {press_text(v.threshold)} N" for v in c.failing) + ")")
    others = [m for m in model_order(view.judge)[1:] if not c.holds_all_by(m)]
    doubt = ""
    if holds and others:
        doubt = (" The " + " and the ".join(MODEL_TITLES[m] for m in others) + (" do" if len(others) > 1 else " does")
                 + " not hold every screw: see the verdicts per screw.")
    return (f"{c.n} balloon hands ({pf.cup.name}): {verdict}, by the {judge} (the judge of the {pf.config.profile} profile)."
            + doubt, holds)


def headline_class(view: PlanView) -> str:
    """'ok' (the judge holds every screw and so do the other models), 'mixed' (the judge holds, another model does not), 'fails'."""
    c = view.chosen
    _, holds = headline(view)
    if c is None or not holds:
        return "fails"
    return "ok" if all(c.holds_all_by(m) for m in ("compliance", "lp", "point")) else "mixed"


def verdict_table(view: PlanView, c: Configuration) -> str:
    """Per screw: the judge, the LP bound and the other model side by side, and the forces at the required press."""
    order = model_order(view.judge)
    header = ["screw"] + [MODEL_TITLES[m] + (" — the judge" if m == view.judge else "") for m in order]
    header += ["cup forces N (compliance)", "moves mm / tilts °", "contact forces N (point)"]
    rows, classes = [], []
    for v in c.verdicts:
        cells = [model_cell(m, v) for m in order]
        rows.append([v.screw.id] + [t for t, _ in cells] + [", ".join(f"{x:.2f}" for x in v.cup_forces),
                                                             f"{v.displacement_mm:.3f} / {v.tilt_deg:.3f}",
                                                             ", ".join(f"{x:.2f}" for x in v.point_forces)])
        classes.append([""] + [k for _, k in cells] + ["", "", "fail" if np.any(v.point_forces < -view.f_max) else ""])
    return html_table(header, rows, classes, tid=f"verdicts-{c.n}")


def placement_table(view: PlanView, c: Configuration) -> str:
    """Per module: where it goes, its seat and its extension (flagged outside the stroke), and the table plane."""
    stroke = view.cup.stroke_mm
    rows, classes = [], []
    for m in c.modules:
        inside = -1e-6 <= m.extension_mm <= stroke + 1e-6
        rows.append([str(m.id), f"{m.x:.1f}", f"{m.y:.1f}", f"{m.contact_z:.2f}", f"{m.tilt_deg:.1f}", f"{m.seat_flatness_mm:.2f}",
                     f"{m.extension_mm:.1f}" + ("" if inside else " (outside the stroke!)")])
        classes.append(["", "", "", "", "", "", "" if inside else "fail"])
    return (html_table(["module", "x mm", "y mm", "contact z mm", "tilt °", "seat flatness mm", f"extension mm (stroke 0-{stroke:g})"], rows, classes,
                        tid=f"placement-{c.n}")
            + f"<p class='note'>Table plane at z = {c.table_z_mm:.1f} mm for this configuration (each module's base "
            f"{view.cup.base_height_mm:g} mm high at zero extension); COM margin {c.margin:.1f} mm. "
            "The cell sheet gives the coordinates from the reference corner.</p>")


def search_table(view: PlanView) -> str:
    """Per number of modules: what the search found, its proven bound and gap, its time and counts."""
    pf = view.plan
    rows, classes = [], []
    for n in range(pf.config.n_min, pf.config.n_max + 1):
        if n not in pf.configurations:
            rows.append([f"{n}", "not searched: fewer modules hold every screw", "", "", "", "", ""])
            classes.append([""] * 7)
            continue
        c = pf.configurations[n]
        if c is None:
            rows.append([f"{n}", "no admissible configuration (see the warnings)", "", "", "", "", ""])
            classes.append([""] * 7)
            continue
        s = c.search
        gap = 0.0 if s.proven else (s.bound - s.worst if math.isfinite(s.bound) else math.inf)
        counts = ", ".join(f"{k} {v:,}" for k, v in s.counts.items())
        rows.append([f"{n}" + (" (the plan)" if n == pf.chosen_n else ""), "proven optimum" if s.proven else "stopped at the time limit",
                     press_text(s.worst), bound_text(s.bound), bound_text(max(gap, 0.0)), f"{s.time_s:.1f}", counts])
        classes.append(["", "ok" if s.proven else "fail", "", "", "", "", ""])
    return (html_table(["modules", "search", "best: worst screw's first limit N", "bound N", "gap N", "time s", "counts"], rows, classes,
                        tid="search")
            + "<p class='note'>The bound is proven: no configuration of that many modules has a worst screw above it. "
            "A search stopped by its time limit returns the best found; rerun with --time-limit 0 to prove the optimum.</p>")
