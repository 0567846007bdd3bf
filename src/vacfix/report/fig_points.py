"""The point-cloud figures: Fig. "step1-4" (the pipeline's stages over the underside) and Fig. "step2_problem"
(what the continuity filter keeps and rejects)."""

from __future__ import annotations

from typing import Any, cast

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from vacfix.report.data import Footprint, PlanView
from vacfix.report.plotting import COM, CONTACT, CONTEXT, KEPT, PAGE_IN, REMOVED, STYLE, dots, legend_below, xy_axes


def _scatter_stage(ax: Axes, view: PlanView, before: str, after: str, title: str, s: float = 1.2) -> None:
    """The points of set ``before`` on ax, green where they are in ``after`` too and red where not, with the counts in the title."""
    was = view.in_set(before)
    kept = view.in_set(after)
    removed = was & ~kept
    dots(ax, view.points[removed, :2], s, REMOVED)
    dots(ax, view.points[kept, :2], s, KEPT)
    # The counts go in the title and the colours in one legend below the figure: a legend inside would hide points.
    ax.set_title(f"{title}: kept {kept.sum():,}, removed {removed.sum():,}")


def fig_stages(view: PlanView, footprint: Footprint) -> Figure:
    """Fig. "step1-4": the pipeline stages over the underside, kept vs removed."""
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(PAGE_IN, PAGE_IN * 0.66))
        axes = fig.subplots(2, 2)
        fig.subplots_adjust(left=0.07, right=0.99, bottom=0.12, top=0.955, wspace=0.18, hspace=0.3)
        ax = axes.ravel()
        low = view.hit_order == 0
        xy_axes(ax[0], view, footprint)
        dots(ax[0], view.points[~low, :2], 0.6, CONTEXT, zorder=1)
        _scatter_stage(ax[0], view, "P0", "P_support", f"Step 1: sampling, P0 {len(view.points):,} → P_support")
        xy_axes(ax[1], view, footprint)
        _scatter_stage(ax[1], view, "P_support", "P3", "Step 2: seal ring")
        xy_axes(ax[2], view, footprint)
        _scatter_stage(ax[2], view, "P3", "P4", "Step 3: continuity")
        xy_axes(ax[3], view, footprint)
        p4 = view.in_set("P4")
        dots(ax[3], view.points[p4, :2], 1.0, CONTEXT)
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
        legend_below(fig, key + [(COM, "COM", 5.0)], ncol=len(key) + 1)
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
        xy_axes(axes[0], view, footprint)
        dots(axes[0], view.points[kept, :2], 1.2, KEPT)
        dots(axes[0], view.points[rejected, :2], 1.2, REMOVED)
        axes[0].set_title(f"Step-2 points, top view: kept {kept.sum():,}, rejected {rejected.sum():,}")
        # Side view: upper (a) and lower (b) parts of the Step-2 points.
        z = view.points[:, 2]
        zk = z[p3] if p3.any() else z
        mid = float(np.median(zk))
        ax = axes[1]
        dots(ax, np.column_stack([view.points[kept, 0], z[kept]]), 1.2, KEPT)
        dots(ax, np.column_stack([view.points[rejected, 0], z[rejected]]), 1.8, REMOVED)
        ax.axhline(mid, color="0.5", lw=0.5, ls="--")
        ax.text(0.01, 0.97, "(a) upper part", transform=ax.transAxes, va="top")
        ax.text(0.01, 0.03, "(b) lower part", transform=ax.transAxes, va="bottom")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
        ax.set_title(f"side view: continuity δ with neighbours within r = {view.radius:g} mm")
        legend_below(fig, [(KEPT, "kept (P4)", 4), (REMOVED, "Z-discontinuous (rejected by Step 3)", 4)], ncol=2)
    return fig
