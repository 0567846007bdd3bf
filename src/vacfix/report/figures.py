"""The paper's figures, redrawn from plan.json (and the mesh outline).

Every function returns a matplotlib Figure; :func:`write_figures` saves each
as PNG (300 dpi) and PDF (vector). One look throughout: 8-pt text, the
same colours for the same things, axes labelled with units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402
from numpy.typing import NDArray  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from vacfix.report.data import ConfigView, PlanView  # noqa: E402

KEPT = "#1a9850"
REMOVED = "#d73027"
CONTEXT = "#bdbdbd"
COM = "#e41a1c"
CONTACT = "#2166ac"
BALLOON = ["#2166ac", "#f46d43", "#66bd63", "#984ea3"]
STYLE: dict[str, Any] = {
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
}
COLUMN_IN = 3.5
PAGE_IN = 7.16

FIGURES = ("step1-4", "step2_problem", "convexhull", "ft", "table1")


def outline_xy(view: PlanView, mesh_vertices: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """(K, 2) the part's XY outline (convex hull of the mesh, else of the sampled points)."""
    pts = mesh_vertices[:, :2] if mesh_vertices is not None and len(mesh_vertices) >= 3 else view.points[:, :2]
    try:
        hull = ConvexHull(pts)
        return np.asarray(pts[hull.vertices])
    except Exception:
        lo, hi = view.bounds[0, :2], view.bounds[1, :2]
        return np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])


def _xy_axes(ax: plt.Axes, view: PlanView, outline: NDArray[np.float64]) -> None:
    ax.add_patch(Polygon(outline, closed=True, fill=False, lw=0.6, ec="0.4"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    lo, hi = view.bounds[0, :2], view.bounds[1, :2]
    pad = 0.04 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)


def _scatter_stage(ax: plt.Axes, view: PlanView, before: str, after: str, title: str, s: float = 1.2) -> None:
    was = view.in_set(before)
    kept = view.in_set(after)
    removed = was & ~kept
    ax.scatter(view.points[removed, 0], view.points[removed, 1], s=s, c=REMOVED, lw=0, label=f"removed ({removed.sum():,})", rasterized=True)
    ax.scatter(view.points[kept, 0], view.points[kept, 1], s=s, c=KEPT, lw=0, label=f"kept ({kept.sum():,})", rasterized=True)
    ax.set_title(title)
    ax.legend(loc="upper right", markerscale=4, frameon=False)


def fig_stages(view: PlanView, outline: NDArray[np.float64]) -> Figure:
    """Fig. "step1-4": the pipeline stages over the underside, kept vs removed."""
    with plt.rc_context(cast(Any, STYLE)):
        fig, axes = plt.subplots(2, 2, figsize=(PAGE_IN, PAGE_IN * 0.62), constrained_layout=True)
        ax = axes.ravel()
        low = view.hit_order == 0
        _xy_axes(ax[0], view, outline)
        ax[0].scatter(view.points[~low, 0], view.points[~low, 1], s=0.6, c=CONTEXT, lw=0, rasterized=True)
        _scatter_stage(ax[0], view, "P0", "P_support", f"Step 1: sampling and filters (P0 {len(view.points):,} → P_support)")
        _xy_axes(ax[1], view, outline)
        _scatter_stage(ax[1], view, "P_support", "P3", "Step 2: contact completeness (seal ring)")
        _xy_axes(ax[2], view, outline)
        _scatter_stage(ax[2], view, "P3", "P4", "Step 3: structural continuity")
        _xy_axes(ax[3], view, outline)
        p4 = view.in_set("P4")
        ax[3].scatter(view.points[p4, 0], view.points[p4, 1], s=1.0, c=CONTEXT, lw=0, label=f"candidates ({p4.sum():,})", rasterized=True)
        lo, hi = view.bounds[0, :2], view.bounds[1, :2]
        side = view.cell_side
        for x in np.arange(lo[0], hi[0] + side, side):
            ax[3].axvline(x, color="0.7", lw=0.4, ls=":")
        for y in np.arange(lo[1], hi[1] + side, side):
            ax[3].axhline(y, color="0.7", lw=0.4, ls=":")
        n = view.chosen_n
        if n is not None and n in view.configs:
            c = view.configs[n]
            ax[3].scatter(c.points[:, 0], c.points[:, 1], s=18, c=CONTACT, zorder=3, label=f"chosen {n}P contacts")
        ax[3].scatter(view.com[0], view.com[1], s=22, c=COM, marker="o", zorder=4, label="COM")
        ax[3].set_title(f"Step 4: configurations (cells d = {side * np.sqrt(2):.0f} mm)")
        ax[3].legend(loc="upper right", markerscale=1.5, frameon=False)
    return fig


def fig_step2_problem(view: PlanView, outline: NDArray[np.float64]) -> Figure:
    """Fig. "step2_problem": which P3 points the continuity filter keeps and rejects."""
    with plt.rc_context(cast(Any, STYLE)):
        fig, axes = plt.subplots(1, 2, figsize=(PAGE_IN, PAGE_IN * 0.36), constrained_layout=True,
                                 gridspec_kw={"width_ratios": [1.0, 1.3]})
        p3 = view.in_set("P3")
        kept = view.in_set("P4")
        rejected = p3 & ~kept
        _xy_axes(axes[0], view, outline)
        axes[0].scatter(view.points[kept, 0], view.points[kept, 1], s=1.2, c=KEPT, lw=0, label=f"kept ({kept.sum():,})", rasterized=True)
        axes[0].scatter(view.points[rejected, 0], view.points[rejected, 1], s=1.2, c=REMOVED, lw=0, label=f"Z-discontinuous ({rejected.sum():,})", rasterized=True)
        axes[0].set_title("Step 2 points, top view")
        axes[0].legend(loc="upper right", markerscale=4, frameon=False)
        # Side view: upper (a) and lower (b) parts of the Step-2 points.
        z = view.points[:, 2]
        zk = z[p3] if p3.any() else z
        mid = float(np.median(zk))
        ax = axes[1]
        ax.scatter(view.points[kept, 0], z[kept], s=1.2, c=KEPT, lw=0, rasterized=True, label="kept")
        ax.scatter(view.points[rejected, 0], z[rejected], s=1.8, c=REMOVED, lw=0, rasterized=True, label="rejected")
        ax.axhline(mid, color="0.5", lw=0.5, ls="--")
        ax.text(0.01, 0.97, "(a) upper part", transform=ax.transAxes, va="top")
        ax.text(0.01, 0.03, "(b) lower part", transform=ax.transAxes, va="bottom")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_title(f"side view: continuity δ with neighbours within r = {view.radius:g} mm")
        ax.legend(loc="upper right", markerscale=4, frameon=False)
    return fig


def support_polygon(points_xy: NDArray[np.float64], radius: float, k: int = 48) -> NDArray[np.float64]:
    """(K, 2) outline of the convex hull of disks of the given radius at the points."""
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring = radius * np.column_stack([np.cos(t), np.sin(t)])
    pts = (points_xy[:, None, :] + ring[None]).reshape(-1, 2)
    return np.asarray(pts[ConvexHull(pts).vertices])


def _draw_config(ax: plt.Axes, view: PlanView, c: ConfigView, outline: NDArray[np.float64], title: str) -> None:
    _xy_axes(ax, view, outline)
    p4 = view.in_set("P4")
    ax.scatter(view.points[p4, 0], view.points[p4, 1], s=0.8, c=CONTEXT, lw=0, rasterized=True)
    ax.add_patch(Polygon(support_polygon(c.points[:, :2], view.radius), closed=True, fc=CONTACT, alpha=0.12, ec=CONTACT, lw=0.8,
                         label="support region"))
    for j, p in enumerate(c.points):
        ax.add_patch(Circle(p[:2], view.radius, fc="none", ec=CONTACT, lw=0.8))
        ax.annotate(f"B{j + 1}", p[:2], xytext=(4, 4), textcoords="offset points", fontsize=7, color=CONTACT)
    ax.scatter(c.points[:, 0], c.points[:, 1], s=10, c=CONTACT, zorder=3, label="balloon contacts")
    ax.scatter(view.com[0], view.com[1], s=18, c=COM, zorder=4, label="COM")
    ax.scatter(view.screw_positions[:, 0], view.screw_positions[:, 1], s=10, marker="x", c="k", lw=0.8, zorder=4, label="screws")
    ax.set_title(f"{title}: margin {c.margin:.1f} mm")
    ax.legend(loc="upper right", frameon=False)


def fig_convexhull(view: PlanView, outline: NDArray[np.float64]) -> Figure:
    """Fig. "convexhull": best 2P and best 3P on the XY plane with disks, region and COM."""
    ns = [n for n in (2, 3, 4) if n in view.configs][:2] or list(view.configs)[:2]
    with plt.rc_context(cast(Any, STYLE)):
        fig, axes = plt.subplots(1, max(1, len(ns)), figsize=(PAGE_IN, PAGE_IN * 0.36), constrained_layout=True, squeeze=False)
        for ax, n in zip(axes[0], ns):
            _draw_config(ax, view, view.configs[n], outline, f"best {n}P")
    return fig


def fig_ft(view: PlanView) -> Figure:
    """Fig. "ft": force per balloon under the increasing press, per screw, 2P and 3P.

    Each balloon's line carries ``gid = "ft:{n}P:screw{id}:B{j}"`` so tests can
    compare the plotted data with plan.json.
    """
    ns = [n for n in (2, 3, 4) if n in view.configs]
    s = len(view.screw_ids)
    cols = min(s, 5)
    rows_per = int(np.ceil(s / cols))
    with plt.rc_context(cast(Any, STYLE)):
        fig, axes = plt.subplots(rows_per * len(ns), cols, figsize=(PAGE_IN, 1.35 * rows_per * len(ns) + 0.4),
                                 constrained_layout=True, squeeze=False, sharex=True)
        press = view.sweep
        for b, n in enumerate(ns):
            c = view.configs[n]
            f = c.forces(press)  # (P, S, n)
            for k, sid in enumerate(view.screw_ids):
                ax = axes[b * rows_per + k // cols, k % cols]
                for j in range(n):
                    (line,) = ax.plot(press, f[:, k, j], color=BALLOON[j % 4], label=f"B{j + 1}")
                    line.set_gid(f"ft:{n}P:screw{sid}:B{j + 1}")
                ax.axhline(-view.f_max, color=REMOVED, lw=0.7, ls="--")
                t = c.threshold[k]
                if np.isfinite(t) and t <= press[-1]:
                    ax.axvline(t, color="k", lw=0.6, ls=":")
                    ax.annotate(f"{t:.1f} N", (t, -view.f_max), xytext=(2, -9), textcoords="offset points", fontsize=6)
                ax.set_title(f"{n}P, screw {sid}" + ("" if c.holds[k] else " (fails)"), color="k" if c.holds[k] else REMOVED)
                ax.grid(lw=0.3, alpha=0.5)
            for k in range(s, rows_per * cols):
                axes[b * rows_per + k // cols, k % cols].axis("off")
        for ax in axes[-1]:
            ax.set_xlabel("press [N]")
        for ax in axes[:, 0]:
            ax.set_ylabel("force [N]")
        handles, labels = axes[(len(ns) - 1) * rows_per, 0].get_legend_handles_labels()
        handles.append(plt.Line2D([], [], color=REMOVED, ls="--", lw=0.7))
        labels.append(f"-f_max = -{view.f_max:g} N")
        fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)
    return fig


def fig_table1(view: PlanView) -> Figure:
    """Table I rendered as a figure: forces per balloon at the required press."""
    ns = [n for n in (2, 3) if n in view.configs]
    header = ["Screw"] + [f"{n}P B{j + 1}" for n in ns for j in range(n)]
    rows = []
    colours = []
    for k, sid in enumerate(view.screw_ids):
        vals = []
        cols = []
        for n in ns:
            f = view.configs[n].forces(np.array([view.press]))[0, k]
            vals += [f"{v:.2f}" for v in f]
            cols += ["#fde0dd" if v < -view.f_max else ("#f7f7f7" if v >= 0 else "#fff7bc") for v in f]
        rows.append([sid] + vals)
        colours.append(["white"] + cols)
    with plt.rc_context(cast(Any, STYLE)):
        fig, ax = plt.subplots(figsize=(COLUMN_IN * 1.4, 0.22 * (len(rows) + 2) + 0.4))
        ax.axis("off")
        table = ax.table(cellText=rows, colLabels=header, cellColours=colours, loc="center", cellLoc="right")
        table.auto_set_font_size(False)
        table.set_fontsize(7)
        table.scale(1.0, 1.15)
        ax.set_title(f"Table I: forces per balloon at {view.press:g} N press [N] (negative = suction; red: beyond -{view.f_max:g} N)")
    return fig


def write_figures(view: PlanView, folder: Path, mesh_vertices: NDArray[np.float64] | None = None) -> list[Path]:
    """Draw every figure into folder as PNG (300 dpi) and PDF; return the paths."""
    outline = outline_xy(view, mesh_vertices)
    figs = {
        "step1-4": fig_stages(view, outline),
        "step2_problem": fig_step2_problem(view, outline),
        "convexhull": fig_convexhull(view, outline),
        "ft": fig_ft(view),
        "table1": fig_table1(view),
    }
    out = []
    for name, fig in figs.items():
        for ext in ("png", "pdf"):
            path = folder / f"fig_{name}.{ext}"
            fig.savefig(path, dpi=300, metadata={"CreationDate": None} if ext == "pdf" else None)
            out.append(path)
        plt.close(fig)
    return out
