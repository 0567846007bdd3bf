"""The top views of the supports: Fig. "convexhull" (the best configurations with their disks, support region
and COM) and Fig. "robust" (the plan over the uncertainty set)."""

from __future__ import annotations

from typing import Any, cast

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from vacfix.report.data import Footprint, PlanView
from vacfix.report.plotting import COM, CONTACT, CONTEXT, PAGE_IN, REMOVED, STYLE, dots, outline_patch, xy_axes
from vacfix.results import Configuration


def support_polygon(points_xy: NDArray[np.float64], radius: float, k: int = 48) -> NDArray[np.float64]:
    """(K, 2) outline of the convex hull of disks of the given radius at the points."""
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring = radius * np.column_stack([np.cos(t), np.sin(t)])
    pts = (points_xy[:, None, :] + ring[None]).reshape(-1, 2)
    return np.asarray(pts[ConvexHull(pts).vertices])


def _draw_config(ax: Axes, view: PlanView, c: Configuration, footprint: Footprint, title: str) -> None:
    """One configuration on a top view: the candidates, the support region, the disks, the COM, the screws and the verdict."""
    xy_axes(ax, view, footprint)
    p4 = view.in_set("P4")
    dots(ax, view.points[p4, :2], 0.8, CONTEXT)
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
