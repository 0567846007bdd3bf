"""The forces per balloon: Fig. "ft" (along the increasing press, per screw) and Table I (at the required press)."""

from __future__ import annotations

from typing import Any, cast

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from vacfix.report.data import MODEL_TITLES, PlanView, table1_data
from vacfix.report.plotting import BALLOON, COLUMN_IN, PAGE_IN, REMOVED, STYLE
from vacfix.results import Configuration, ScrewVerdict, fmt_press


def point_forces(c: Configuration, press: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P, S, n) the point model's contact forces along a press sweep (N; negative = suction)."""
    return np.asarray(c.point_alpha[None] + np.asarray(press)[:, None, None] * c.point_beta[None])


def cup_forces(c: Configuration, press: NDArray[np.float64]) -> NDArray[np.float64]:
    """(P, S, n) the compliance model's net normal force of each cup along a press sweep (N; push > 0)."""
    return np.asarray(c.cup_alpha[None] + np.asarray(press)[:, None, None] * c.cup_beta[None])


def judge_label(v: ScrewVerdict, press: float) -> str:
    """'holds (first limit 27.8 N, peel at cup 2)' or 'FAILS at 12.1 N (tilts)', by the judge."""
    j = v.verdict
    limit = f", {j.limit}" if j.limit else ""
    if j.holds:
        return f"holds (first limit {fmt_press(j.threshold)} N{limit})"
    return f"FAILS at {fmt_press(j.threshold)} N{(' (' + j.limit + ')') if j.limit else ''}"


def fig_ft(view: PlanView) -> Figure:
    """Fig. "ft": force per balloon under the increasing press, per screw, for each best configuration.

    Solid lines: the point model's contact forces (the paper's figure). Dashed:
    the compliance model's net normal force of each cup, drawn up to its first
    limit (beyond it balloons do not follow the linear model). The dotted
    vertical line is the judge's first-limit press; the title says the judge's
    verdict. The point lines carry ``gid = "ft:{n}P:screw{id}:point:B{j}"``, the
    cup lines ``"ft:{n}P:screw{id}:cup:B{j}"``, so tests can compare the plotted
    data with plan.json.
    """
    ns = list(view.configs)
    s = len(view.screw_ids)
    cols = min(s, 5)
    rows_per = int(np.ceil(s / cols))
    n_rows = max(1, rows_per * len(ns))
    press = view.sweep
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(PAGE_IN, 1.3 * n_rows + 0.55))
        axes = fig.subplots(n_rows, cols, squeeze=False, sharex=True)
        fig.subplots_adjust(left=0.075, right=0.99, bottom=0.42 / (1.3 * n_rows + 0.55) + 0.05, top=1.0 - 0.12 / (1.3 * n_rows + 0.55),
                            wspace=0.32, hspace=0.55)
        for b, n in enumerate(ns):
            c = view.configs[n]
            fp = point_forces(c, press)
            fc = cup_forces(c, press)
            for k, sid in enumerate(view.screw_ids):
                ax = axes[b * rows_per + k // cols, k % cols]
                v = c.verdicts[k]
                ct = v.compliance.threshold
                reach = press <= ct if np.isfinite(ct) else np.ones(press.shape, dtype=bool)
                for j in range(n):
                    colour = BALLOON[j % 4]
                    (line,) = ax.plot(press, fp[:, k, j], color=colour, lw=0.9)
                    line.set_gid(f"ft:{n}P:screw{sid}:point:B{j + 1}")
                    (cup,) = ax.plot(press[reach], fc[reach, k, j], color=colour, lw=0.8, ls=(0, (3, 1.5)))
                    cup.set_gid(f"ft:{n}P:screw{sid}:cup:B{j + 1}")
                    if not reach.all() and reach.any():
                        ax.plot(press[reach][-1], fc[reach, k, j][-1], marker="x", ms=3, mew=0.8, color=colour)
                # Plain lines over the sweep (axhline's mixed transform costs several times more on 18+ axes).
                ax.plot(press[[0, -1]], [-view.f_max, -view.f_max], color=REMOVED, lw=0.7, ls="--")
                ax.plot(press[[0, -1]], [0.0, 0.0], color="0.6", lw=0.4)
                t = v.threshold
                if np.isfinite(t) and t <= press[-1]:
                    ax.axvline(t, color="k", lw=0.7, ls=":")
                    ax.annotate(f"{t:.1f} N", (t, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -8), textcoords="offset points",
                                fontsize=6)
                ax.set_title(f"screw {sid}: " + ("holds" if v.holds else f"FAILS at {t:.1f} N"), color="k" if v.holds else REMOVED,
                             fontsize=7)
                # Few ticks: matplotlib makes an object per tick, and 18+ small axes are most of this figure's cost.
                ax.yaxis.set_major_locator(MaxNLocator(4))
                ax.grid(lw=0.3, alpha=0.5)
            for k in range(s, rows_per * cols):
                axes[b * rows_per + k // cols, k % cols].axis("off")
        axes[0, 0].xaxis.set_major_locator(MaxNLocator(4))  # shared by every axes
        for ax in axes[-1]:
            ax.set_xlabel("press [N]")
        for b, n in enumerate(ns):
            for r in range(rows_per):
                axes[b * rows_per + r, 0].set_ylabel(f"{n}P: force [N]")
        handles: list[Any] = [Line2D([], [], color=BALLOON[j % 4], lw=0.9) for j in range(max(ns, default=0))]
        labels = [f"B{j + 1}" for j in range(max(ns, default=0))]
        handles += [Line2D([], [], color="0.3", lw=0.9), Line2D([], [], color="0.3", lw=0.8, ls=(0, (3, 1.5))),
                    Line2D([], [], color=REMOVED, ls="--", lw=0.7), Line2D([], [], color="k", ls=":", lw=0.7)]
        labels += ["point model (paper)", "compliance: cup normal force, to its first limit", f"-f_max = -{view.f_max:g} N",
                   f"{MODEL_TITLES[view.judge]} (judge): first limit"]
        fig.legend(handles, labels, loc="lower center", ncol=4, frameon=False, fontsize=6.5)
        if not ns:
            axes[0, 0].text(0.5, 0.5, "no admissible configuration", ha="center", va="center", transform=axes[0, 0].transAxes)
    return fig


def fig_table1(view: PlanView) -> Figure:
    """Table I rendered as a figure: the point model's forces per balloon at the required press (the paper's table)."""
    _, values, ns = table1_data(view.plan)
    header = ["Screw"] + [f"{n}P B{j + 1}" for n in ns for j in range(n)]
    rows, colours = [], []
    for sid, vals in zip(view.screw_ids, values):
        rows.append([sid] + [f"{v:.2f}" for v in vals if v is not None])
        colours.append(["white"] + ["#fde0dd" if v < -view.f_max else ("#f7f7f7" if v >= 0 else "#fff7bc") for v in vals if v is not None])
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(COLUMN_IN * 1.4, 0.22 * (len(rows) + 2) + 0.4))
        ax = fig.subplots()
        ax.axis("off")
        if rows and len(header) > 1:
            table = ax.table(cellText=rows, colLabels=header, cellColours=colours, loc="center", cellLoc="right")
            table.auto_set_font_size(False)
            table.set_fontsize(7)
            table.scale(1.0, 1.15)
        ax.set_title(f"Table I: point-model forces per balloon at {view.press:g} N press [N] (negative = suction; red: beyond -{view.f_max:g} N)",
                     fontsize=7)
    return fig
