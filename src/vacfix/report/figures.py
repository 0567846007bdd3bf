"""The paper's figures, redrawn from a read plan, its stage record and the part's footprint.

Every ``fig_*`` function returns a matplotlib Figure. :func:`write_figures`
renders each once at 300 dpi: the PNG for print is that raster, and a
half-size, 256-colour copy of it is what report.html embeds. Figures that
are mostly lines and text (the support configurations, the force evolution,
Table I) are also written as vector PDF; the two point-cloud figures are PNG
only, since their PDF would hold the same raster (and cost as much again to
write). One look throughout: 8-pt text, the same colours for the same
things, axes labelled with units.
"""

from __future__ import annotations

import io
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any, cast

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, PathPatch, Polygon  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
from numpy.typing import NDArray  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from vacfix.report.data import MODEL_TITLES, Footprint, PlanView, table1_data  # noqa: E402
from vacfix.results import Configuration, ScrewVerdict, fmt_press  # noqa: E402

KEPT = "#1a9850"
REMOVED = "#d73027"
CONTEXT = "#bdbdbd"
COM = "#e41a1c"
CONTACT = "#2166ac"
BALLOON = ["#2166ac", "#f46d43", "#66bd63", "#984ea3"]
STYLE: dict[str, Any] = {
    "legend.frameon": True,
    "legend.framealpha": 0.85,
    "legend.edgecolor": "none",
    "legend.borderpad": 0.3,
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "legend.fontsize": 7,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.0,
    "savefig.dpi": 300,
    "figure.dpi": 100,
    "pdf.compression": 6,
    "axes.titley": 1.0,  # a fixed title position: matplotlib's automatic one measures every axis again on each draw
    "axes.titlepad": 3.0,
}
COLUMN_IN = 3.5
PAGE_IN = 7.16
PRINT_DPI = 300
"""Resolution of every PNG (print quality)."""
POINT_DPI = 300
"""Resolution of the rasterised point clouds inside a PDF."""

FIGURES = ("step1-4", "step2_problem", "convexhull", "ft", "table1")
VECTOR = ("convexhull", "ft")
"""Figures also written as PDF (lines and text, so the vector file is worth having). The point clouds are
PNG only (their PDF would hold the same raster), and Table I's print forms are table1.tex/.md/.csv."""

PNG_INFO = {"Software": "vacfix (matplotlib Agg)"}


# --- common pieces -------------------------------------------------------------------------


def outline_patch(footprint: Footprint, **kwargs: Any) -> PathPatch:
    """The footprint's loops (holes included) as one patch."""
    verts: list[NDArray[np.float64]] = []
    codes: list[NDArray[np.uint8]] = []
    for loop in footprint.loops:
        verts.append(np.vstack([loop, loop[:1]]))
        c = np.full(len(loop) + 1, MplPath.LINETO, dtype=np.uint8)
        c[0], c[-1] = MplPath.MOVETO, MplPath.CLOSEPOLY
        codes.append(c)
    path = MplPath(np.vstack(verts), np.concatenate(codes)) if verts else MplPath(np.zeros((1, 2)))
    return PathPatch(path, **kwargs)


def _xy_axes(ax: Axes, view: PlanView, footprint: Footprint) -> None:
    ax.add_patch(outline_patch(footprint, fill=False, lw=0.6, ec="0.4"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    lo, hi = view.bounds[0, :2], view.bounds[1, :2]
    pad = 0.04 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)


def _dots(ax: Axes, xy: NDArray[np.float64], s: float, color: str, label: str | None = None, zorder: float = 2) -> None:
    """A dense point cloud: one rasterised collection (a raster inside a PDF, no per-point vector objects)."""
    ax.scatter(xy[:, 0], xy[:, 1], s=s, c=color, lw=0, label=label, rasterized=True, zorder=zorder)


def _scatter_stage(ax: Axes, view: PlanView, before: str, after: str, title: str, s: float = 1.2) -> None:
    was = view.in_set(before)
    kept = view.in_set(after)
    removed = was & ~kept
    _dots(ax, view.points[removed, :2], s, REMOVED)
    _dots(ax, view.points[kept, :2], s, KEPT)
    # The counts go in the title and the colours in one legend below the figure: a legend inside would hide points.
    ax.set_title(f"{title}: kept {kept.sum():,}, removed {removed.sum():,}")


def _key(fig: Figure, entries: list[tuple[str, str, float]], ncol: int) -> None:
    """One legend below the figure: (colour, label, marker size) per entry."""
    handles = [Line2D([], [], ls="none", marker="o", ms=ms, mew=0, color=colour) for colour, _, ms in entries]
    fig.legend(handles, [label for _, label, _ in entries], loc="lower center", ncol=ncol, frameon=False)


# --- Fig. "step1-4" and "step2_problem" ---------------------------------------------------------


def fig_stages(view: PlanView, footprint: Footprint) -> Figure:
    """Fig. "step1-4": the pipeline stages over the underside, kept vs removed."""
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(PAGE_IN, PAGE_IN * 0.66))
        axes = fig.subplots(2, 2)
        fig.subplots_adjust(left=0.07, right=0.99, bottom=0.12, top=0.955, wspace=0.18, hspace=0.3)
        ax = axes.ravel()
        low = view.hit_order == 0
        _xy_axes(ax[0], view, footprint)
        _dots(ax[0], view.points[~low, :2], 0.6, CONTEXT, zorder=1)
        _scatter_stage(ax[0], view, "P0", "P_support", f"Step 1: sampling, P0 {len(view.points):,} → P_support")
        _xy_axes(ax[1], view, footprint)
        _scatter_stage(ax[1], view, "P_support", "P3", "Step 2: seal ring")
        _xy_axes(ax[2], view, footprint)
        _scatter_stage(ax[2], view, "P3", "P4", "Step 3: continuity")
        _xy_axes(ax[3], view, footprint)
        p4 = view.in_set("P4")
        _dots(ax[3], view.points[p4, :2], 1.0, CONTEXT)
        lo, hi = view.bounds[0, :2], view.bounds[1, :2]
        side = view.cell_side
        for x in np.arange(lo[0], hi[0] + side, side):
            ax[3].axvline(x, color="0.7", lw=0.4, ls=":")
        for y in np.arange(lo[1], hi[1] + side, side):
            ax[3].axhline(y, color="0.7", lw=0.4, ls=":")
        c = view.chosen
        if c is not None:
            ax[3].scatter(c.points[:, 0], c.points[:, 1], s=18, c=CONTACT, zorder=3)
        ax[3].scatter(view.com[0], view.com[1], s=22, c=COM, marker="o", zorder=4)
        ax[3].set_title(f"Step 4: {p4.sum():,} candidates, cells d = {side * np.sqrt(2):.0f} mm")
        key = [(KEPT, "kept", 4.0), (REMOVED, "removed", 4.0), (CONTEXT, "hits above the lowest (step 1) / candidates (step 4)", 4.0)]
        key += [] if c is None else [(CONTACT, f"the plan's {c.n} contacts", 5.0)]
        _key(fig, key + [(COM, "COM", 5.0)], ncol=len(key) + 1)
    return fig


def fig_step2_problem(view: PlanView, footprint: Footprint) -> Figure:
    """Fig. "step2_problem": which P3 points the continuity filter keeps and rejects."""
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(PAGE_IN, PAGE_IN * 0.4))
        axes = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.3]})
        fig.subplots_adjust(left=0.07, right=0.99, bottom=0.22, top=0.92, wspace=0.2)
        p3 = view.in_set("P3")
        kept = view.in_set("P4")
        rejected = p3 & ~kept
        _xy_axes(axes[0], view, footprint)
        _dots(axes[0], view.points[kept, :2], 1.2, KEPT)
        _dots(axes[0], view.points[rejected, :2], 1.2, REMOVED)
        axes[0].set_title(f"Step-2 points, top view: kept {kept.sum():,}, rejected {rejected.sum():,}")
        # Side view: upper (a) and lower (b) parts of the Step-2 points.
        z = view.points[:, 2]
        zk = z[p3] if p3.any() else z
        mid = float(np.median(zk))
        ax = axes[1]
        _dots(ax, np.column_stack([view.points[kept, 0], z[kept]]), 1.2, KEPT)
        _dots(ax, np.column_stack([view.points[rejected, 0], z[rejected]]), 1.8, REMOVED)
        ax.axhline(mid, color="0.5", lw=0.5, ls="--")
        ax.text(0.01, 0.97, "(a) upper part", transform=ax.transAxes, va="top")
        ax.text(0.01, 0.03, "(b) lower part", transform=ax.transAxes, va="bottom")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_title(f"side view: continuity δ with neighbours within r = {view.radius:g} mm")
        _key(fig, [(KEPT, "kept (P4)", 4), (REMOVED, "Z-discontinuous (rejected by Step 3)", 4)], ncol=2)
    return fig


# --- Fig. "convexhull" ---------------------------------------------------------------------------


def support_polygon(points_xy: NDArray[np.float64], radius: float, k: int = 48) -> NDArray[np.float64]:
    """(K, 2) outline of the convex hull of disks of the given radius at the points."""
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring = radius * np.column_stack([np.cos(t), np.sin(t)])
    pts = (points_xy[:, None, :] + ring[None]).reshape(-1, 2)
    return np.asarray(pts[ConvexHull(pts).vertices])


def _draw_config(ax: Axes, view: PlanView, c: Configuration, footprint: Footprint, title: str) -> None:
    _xy_axes(ax, view, footprint)
    p4 = view.in_set("P4")
    _dots(ax, view.points[p4, :2], 0.8, CONTEXT)
    ax.add_patch(Polygon(support_polygon(c.points[:, :2], view.radius), closed=True, fc=CONTACT, alpha=0.12, ec=CONTACT, lw=0.8,
                         label="support region"))
    for j, p in enumerate(c.points):
        ax.add_patch(Circle((float(p[0]), float(p[1])), view.radius, fc="none", ec=CONTACT, lw=0.8))
        ax.annotate(f"B{j + 1}", (float(p[0]), float(p[1])), xytext=(4, 4), textcoords="offset points", fontsize=7, color=CONTACT)
    ax.scatter(c.points[:, 0], c.points[:, 1], s=10, c=CONTACT, zorder=3, label="balloon contacts")
    ax.scatter(view.com[0], view.com[1], s=18, c=COM, zorder=4, label="COM")
    ax.scatter(view.screw_positions[:, 0], view.screw_positions[:, 1], s=10, marker="x", c="k", lw=0.8, zorder=4, label="screws")
    verdict = "holds every screw" if c.holds_all else f"fails {len(c.failing)} of {len(c.verdicts)} screws"
    ax.set_title(f"{title}: margin {c.margin:.1f} mm; {verdict} ({view.judge})", color="k" if c.holds_all else REMOVED, fontsize=7)


def fig_convexhull(view: PlanView, footprint: Footprint) -> Figure:
    """Fig. "convexhull": best 2P and best 3P on the XY plane with disks, region and COM."""
    ns = [n for n in (2, 3) if n in view.configs] or list(view.configs)[:2]
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(PAGE_IN, PAGE_IN * 0.36))
        axes = fig.subplots(1, max(1, len(ns)), squeeze=False)
        fig.subplots_adjust(left=0.07, right=0.99, bottom=0.22, top=0.92, wspace=0.18)
        for ax, n in zip(axes[0], ns):
            _draw_config(ax, view, view.configs[n], footprint, f"best {n}P")
        if ns:  # one legend below both panels, so it hides no contact
            fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=4, frameon=False)
        if not ns:
            axes[0, 0].axis("off")
            axes[0, 0].text(0.5, 0.5, "no admissible configuration", ha="center", va="center", transform=axes[0, 0].transAxes)
    return fig


# --- Fig. "ft" ------------------------------------------------------------------------------------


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


# --- Table I ---------------------------------------------------------------------------------------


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


# --- Fig. "robust" -----------------------------------------------------------------------------------------


def mc_fractions(sim: dict[str, Any] | None, n: int | None, ids: list[str]) -> list[float] | None:
    """Per screw, the Monte-Carlo hold fraction of configuration n from sim.json (None when it has none for n)."""
    mc = (sim or {}).get("monte_carlo")
    if not isinstance(mc, dict) or mc.get("n") != n:
        return None
    by = {str(r.get("id")): r.get("fraction") for r in mc.get("screws", []) if isinstance(r, dict)}
    if not all(isinstance(by.get(i), (int, float)) for i in ids):
        return None
    return [float(by[i] or 0.0) for i in ids]


def fig_robust(view: PlanView, footprint: Footprint, sim: dict[str, Any] | None = None) -> Figure:
    """Fig. "robust": the plan over the uncertainty set. Left, the top view with the part's outline, the cups, the
    nominal COM, its tolerance region and the COM robustness polygons; right, per screw the nominal and the worst-case
    first-limit press beside the required press (with the Monte-Carlo hold fractions when sim.json has them)."""
    from vacfix.robust.figures import draw_com_region, draw_worst_bars

    rob = view.plan.robustness
    a = rob.chosen if rob is not None else None
    c = view.chosen
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(PAGE_IN, PAGE_IN * 0.5))
        ax0, ax1 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.25]})
        fig.subplots_adjust(left=0.07, right=0.99, bottom=0.27, top=0.92, wspace=0.22)
        if a is None or c is None:
            for ax in (ax0, ax1):
                ax.axis("off")
            ax0.text(0.5, 0.5, "no configuration assessed over the uncertainty set", ha="center", va="center", transform=ax0.transAxes)
            return fig
        ax0.add_patch(outline_patch(footprint, fill=False, lw=0.6, ec="0.4"))
        verdict = "robust" if a.holds_worst else ("holds only at the nominal point" if a.holds_nominal else "fails")
        draw_com_region(ax0, a, c.points, view.radius, view.screw_positions[:, :2], title=f"{c.n}P over the set: {verdict}")
        lo, hi = view.bounds[0, :2], view.bounds[1, :2]
        pad = 0.04 * float(np.max(hi - lo))
        ax0.set_xlim(lo[0] - pad, hi[0] + pad)
        ax0.set_ylim(lo[1] - pad, hi[1] + pad)
        draw_worst_bars(ax1, a, title="nominal vs worst case, per screw",
                        mc_fraction=mc_fractions(sim, view.chosen_n, view.screw_ids))
    return fig


# --- writing -----------------------------------------------------------------------------------------


def rasterize(fig: Figure, dpi: int = PRINT_DPI) -> Any:
    """fig drawn once by Agg at dpi, as an RGB PIL image."""
    from PIL import Image

    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    w, h = canvas.get_width_height()
    return Image.frombuffer("RGBA", (w, h), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")


def encode_png(img: Any, path: Path, dpi: int = PRINT_DPI) -> bytes:
    """Write img to path as the print PNG; return a half-size 256-colour PNG of it for report.html.

    Pure PIL work, which releases the GIL: it runs on a worker thread while the next figure is drawn.
    """
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for k, v in PNG_INFO.items():
        info.add_text(k, v)
    img.save(path, format="PNG", dpi=(dpi, dpi), pnginfo=info)
    small = img.reduce(2).quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    buf = io.BytesIO()
    small.save(buf, format="PNG")
    return buf.getvalue()


def save_pdf(fig: Figure, path: Path) -> None:
    """fig as a vector PDF (no creation date, so the same plan gives the same bytes)."""
    fig.savefig(path, format="pdf", dpi=POINT_DPI, metadata={"CreationDate": None, "Creator": "vacfix", "Producer": None})


def draw_figure(view: PlanView, footprint: Footprint, name: str) -> Figure:
    """One figure by name (see FIGURES)."""
    if name == "step1-4":
        return fig_stages(view, footprint)
    if name == "step2_problem":
        return fig_step2_problem(view, footprint)
    if name == "convexhull":
        return fig_convexhull(view, footprint)
    if name == "ft":
        return fig_ft(view)
    if name == "table1":
        return fig_table1(view)
    raise ValueError(f"unknown figure {name!r}: use one of {', '.join(FIGURES)}")


def write_figures(view: PlanView, folder: Path, footprint: Footprint, pool: Executor | None = None,
                  sim: dict[str, Any] | None = None) -> tuple[list[Path], dict[str, bytes]]:
    """Draw every figure into folder: ``fig_<name>.png`` (300 dpi), and ``.pdf`` for the VECTOR ones; ``fig_robust``
    too when the plan has a robustness section.

    Args:
        pool: where the PNGs are encoded (a worker thread of the caller's); a private one when None.
        sim: sim.json's content, for the Monte-Carlo hold fractions on ``fig_robust``.

    Returns:
        The paths written, and per file stem the display PNG for report.html.
    """
    own = pool is None
    workers = ThreadPoolExecutor(max_workers=1) if pool is None else pool
    out: list[Path] = []
    display: dict[str, Future[bytes]] = {}
    try:
        names = FIGURES + (("robust",) if view.plan.robustness is not None else ())
        for name in names:
            fig = fig_robust(view, footprint, sim) if name == "robust" else draw_figure(view, footprint, name)
            png = folder / f"fig_{name}.png"
            display[png.stem] = workers.submit(encode_png, rasterize(fig), png)
            out.append(png)
            if name in VECTOR:
                pdf = folder / f"fig_{name}.pdf"
                save_pdf(fig, pdf)
                out.append(pdf)
        return out, {k: f.result() for k, f in display.items()}
    finally:
        if own:
            workers.shutdown()
