"""One look for every figure: 8-pt text, the same colours for the same things, axes labelled with units.

The colours and the rc settings (:data:`STYLE`), the page and column widths,
and the pieces the figures share: the part's outline, the XY axes around it,
a rasterised point cloud and one legend below the figure.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import PathPatch  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from vacfix.report.data import Footprint, PlanView  # noqa: E402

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
"""A column's width (inches)."""
PAGE_IN = 7.16
"""A page's width (inches)."""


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


def xy_axes(ax: Axes, view: PlanView, footprint: Footprint) -> None:
    """A top view: the part's outline, equal axes in mm, limits the part's bounds plus 4 %."""
    ax.add_patch(outline_patch(footprint, fill=False, lw=0.6, ec="0.4"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    lo, hi = view.bounds[0, :2], view.bounds[1, :2]
    pad = 0.04 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)


def dots(ax: Axes, xy: NDArray[np.float64], s: float, color: str, label: str | None = None, zorder: float = 2) -> None:
    """A dense point cloud: one rasterised collection (a raster inside a PDF, no per-point vector objects)."""
    ax.scatter(xy[:, 0], xy[:, 1], s=s, c=color, lw=0, label=label, rasterized=True, zorder=zorder)


def legend_below(fig: Figure, entries: list[tuple[str, str, float]], ncol: int) -> None:
    """One legend below the figure: (colour, label, marker size) per entry."""
    handles = [Line2D([], [], ls="none", marker="o", ms=ms, mew=0, color=colour) for colour, _, ms in entries]
    fig.legend(handles, [label for _, label, _ in entries], loc="lower center", ncol=ncol, frameon=False)
