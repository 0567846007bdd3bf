"""Pictures of a robust assessment, drawn on a caller's matplotlib Axes (the report saves them).

* :func:`draw_com_region`: the plan's top view: contacts and cup disks, the
  screws, the nominal COM, the COM tolerance region and the robustness
  polygons (others nominal, others at their worst).
* :func:`draw_worst_bars`: per screw, the nominal and the worst-case
  first-limit press beside the required press.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.robust.worst import GROUP_NAMES, RobustAssessment


def tolerance_outline(com_xy: NDArray[np.float64], assessment: RobustAssessment, samples: int = 72) -> NDArray[np.float64]:
    """(P, 2) outline of the set's COM region in the top view (mm): the box's rectangle or the ellipse."""
    dx, dy, _ = assessment.uncertainty.com_mm
    if assessment.uncertainty.com_shape == "box":
        corners = np.array([(-dx, -dy), (dx, -dy), (dx, dy), (-dx, dy), (-dx, -dy)])
        return np.asarray(com_xy[None, :] + corners, dtype=np.float64)
    t = np.linspace(0.0, 2 * np.pi, samples + 1)
    return np.asarray(com_xy[None, :] + np.column_stack([dx * np.cos(t), dy * np.sin(t)]), dtype=np.float64)


def draw_com_region(ax: Any, assessment: RobustAssessment, points: NDArray[np.float64], radius_mm: float,
                    screws_xy: NDArray[np.float64] | None = None, title: str = "", cap_mm: float | None = None) -> None:
    """The top view: cups, screws, the nominal COM, its tolerance region and the robustness polygons.

    Args:
        ax: a matplotlib Axes.
        assessment: from :func:`vacfix.robust.assess_robust` (with its polygons).
        points: (n, 3) the configuration's contacts (mm).
        radius_mm: cup radius (mm).
        screws_xy: (S, 2) screw positions, drawn as crosses.
        title: the Axes title.
        cap_mm: draw unbounded polygon directions at this distance (default: twice the contacts' spread).
    """
    from matplotlib.patches import Circle, Polygon

    pts = np.asarray(points, dtype=np.float64)
    spread = float(np.max(np.ptp(pts[:, :2], axis=0))) if pts.shape[0] > 1 else 50.0
    cap = cap_mm if cap_mm is not None else 2.0 * spread + 2 * radius_mm
    for k, p in enumerate(pts):
        ax.add_patch(Circle((p[0], p[1]), radius_mm, facecolor="#1f5fa8", alpha=0.35, edgecolor="#1f5fa8"))
        ax.annotate(str(k + 1), (p[0], p[1]), ha="center", va="center", fontsize=8, color="white")
    if screws_xy is not None and len(screws_xy):
        s = np.asarray(screws_xy, dtype=np.float64)
        ax.plot(s[:, 0], s[:, 1], "x", color="#444444", ms=5, label="screws")
    for poly, style, label in ((assessment.polygon_nominal, dict(color="#2a9d4a", lw=1.6), "COM may move (others nominal)"),
                               (assessment.polygon, dict(color="#c0392b", lw=1.6, ls="--"), "COM may move (others at worst)")):
        if poly is None:
            continue
        com = poly.com_xy
        if poly.holds_at_nominal:
            ax.add_patch(Polygon(poly.vertices(cap), closed=True, fill=False, label=label, **style))
        else:
            ax.plot([com[0]], [com[1]], "o", mfc="none", ms=14, label=f"{label}: none", **style)
    if assessment.polygon is not None:
        com = assessment.polygon.com_xy
        outline = tolerance_outline(com, assessment)
        ax.fill(outline[:, 0], outline[:, 1], color="#f0a30a", alpha=0.35, label="COM tolerance")
        ax.plot([com[0]], [com[1]], "o", color="k", ms=4, label="nominal COM")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)  # below: inside it hides the cups
    ax.autoscale_view()


def draw_worst_bars(ax: Any, assessment: RobustAssessment, cap_n: float | None = None, title: str = "",
                    mc_fraction: Sequence[float] | None = None) -> None:
    """Per screw, nominal and worst-case first-limit press (bars; 'never' drawn at the cap with a mark), the required press.

    Args:
        ax: a matplotlib Axes.
        assessment: the robust assessment.
        cap_n: where to draw 'never' (default: 1.5 x the largest finite press, at least 2 x the required press).
        title: the Axes title.
        mc_fraction: (S,) MuJoCo hold fractions to print above the bars.
    """
    screws = assessment.screws
    finite = [v for s in screws for v in (s.nominal_n, s.worst_n) if math.isfinite(v)]
    cap = cap_n or max(2.0 * assessment.press_n, 1.5 * max(finite, default=assessment.press_n))
    x = np.arange(len(screws))
    nom = np.array([min(s.nominal_n, cap) for s in screws])
    worst = np.array([min(s.worst_n, cap) for s in screws])
    ax.bar(x - 0.2, nom, 0.4, color="#7fa7d6", label="nominal")
    ax.bar(x + 0.2, worst, 0.4, color=["#2a9d4a" if s.holds_worst else "#c0392b" for s in screws], label="worst case")
    for k, s in enumerate(screws):
        if not math.isfinite(s.nominal_n):
            ax.text(k - 0.2, cap, "∞", ha="center", va="bottom", fontsize=7)
        if not math.isfinite(s.worst_n):
            ax.text(k + 0.2, cap, "∞", ha="center", va="bottom", fontsize=7)
        if s.driver:  # upwards from the bar's foot, so a worst case of 0 N does not write it over the axis
            ax.text(k + 0.2, 0.02 * cap, GROUP_NAMES.get(s.driver, s.driver), rotation=90, ha="center", va="bottom", fontsize=5)
        if mc_fraction is not None:
            ax.text(k, cap * 1.06, f"{100 * mc_fraction[k]:.0f}%", ha="center", fontsize=6)
    ax.axhline(assessment.press_n, color="k", lw=1, ls=":", label=f"required {assessment.press_n:g} N")
    ax.set_xticks(x)
    ax.set_xticklabels([s.id for s in screws], fontsize=7)
    ax.set_ylabel("first-limit press (N)")
    ax.set_ylim(0, cap * 1.15)
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, frameon=False)  # below: the hold % sit on top
