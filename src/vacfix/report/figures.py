"""The paper's figures, redrawn from a read plan, its stage record and the part's footprint.

Every ``fig_*`` function returns a matplotlib Figure. :func:`write_figures`
renders each once at 300 dpi: the PNG for print is that raster, and a
half-size, 256-colour copy of it is what report.html embeds. Figures that
are mostly lines and text (the support configurations, the force evolution,
Table I) are also written as vector PDF; the two point-cloud figures are PNG
only, since their PDF would hold the same raster (and cost as much again to
write). One look throughout: 8-pt text, the same colours for the same
things, axes labelled with units.

This module draws a figure by name and writes them all (:func:`write_figures`);
the figures live beside it: :mod:`vacfix.report.fig_points` (the point clouds),
:mod:`vacfix.report.fig_support` (the configurations, the robustness view),
:mod:`vacfix.report.fig_forces` (the force evolution, Table I), with the common
look in :mod:`vacfix.report.plotting` and the file writing in
:mod:`vacfix.report.render`. Every name they define stays importable from here.
"""

from __future__ import annotations

from concurrent.futures import Executor, Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

from vacfix.report.data import Footprint, PlanView  # noqa: E402
from vacfix.report.fig_forces import cup_forces, fig_ft, fig_table1, judge_label, point_forces  # noqa: E402
from vacfix.report.fig_points import fig_stages, fig_step2_problem  # noqa: E402
from vacfix.report.fig_support import fig_convexhull, fig_robust, mc_fractions, support_polygon  # noqa: E402
from vacfix.report.plotting import (  # noqa: E402
    BALLOON,
    COLUMN_IN,
    COM,
    CONTACT,
    CONTEXT,
    KEPT,
    PAGE_IN,
    REMOVED,
    STYLE,
    dots,
    legend_below,
    outline_patch,
    xy_axes,
)
from vacfix.report.render import PNG_INFO, POINT_DPI, PRINT_DPI, encode_png, rasterize, save_pdf  # noqa: E402

FIGURES = ("step1-4", "step2_problem", "convexhull", "ft", "table1")
VECTOR = ("convexhull", "ft")
"""Figures also written as PDF (lines and text, so the vector file is worth having). The point clouds are
PNG only (their PDF would hold the same raster), and Table I's print forms are table1.tex/.md/.csv."""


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


def figure_names(view: PlanView) -> tuple[str, ...]:
    """The figures a plan gets: FIGURES, and ``robust`` when the plan has a robustness section."""
    return FIGURES + (("robust",) if view.plan.robustness is not None else ())


def write_figures(view: PlanView, folder: Path, footprint: Footprint, pool: Executor | None = None,
                  sim: dict[str, Any] | None = None, names: tuple[str, ...] | None = None) -> tuple[list[Path], dict[str, bytes]]:
    """Draw the figures into folder: ``fig_<name>.png`` (300 dpi), and ``.pdf`` for the VECTOR ones.

    Args:
        pool: where the PNGs are encoded (a worker thread of the caller's); a private one when None.
        sim: sim.json's content, for the Monte-Carlo hold fractions on ``fig_robust``.
        names: which figures, in this order; every one the plan gets (:func:`figure_names`) when None.

    Returns:
        The paths written, and per file stem the display PNG for report.html.
    """
    own = pool is None
    workers = ThreadPoolExecutor(max_workers=1) if pool is None else pool
    out: list[Path] = []
    display: dict[str, Future[bytes]] = {}
    try:
        for name in figure_names(view) if names is None else names:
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


__all__ = [
    "BALLOON",
    "COLUMN_IN",
    "COM",
    "CONTACT",
    "CONTEXT",
    "FIGURES",
    "KEPT",
    "PAGE_IN",
    "PNG_INFO",
    "POINT_DPI",
    "PRINT_DPI",
    "REMOVED",
    "STYLE",
    "VECTOR",
    "cup_forces",
    "dots",
    "draw_figure",
    "encode_png",
    "fig_convexhull",
    "fig_ft",
    "fig_robust",
    "fig_stages",
    "fig_step2_problem",
    "fig_table1",
    "figure_names",
    "judge_label",
    "legend_below",
    "mc_fractions",
    "outline_patch",
    "point_forces",
    "rasterize",
    "save_pdf",
    "support_polygon",
    "write_figures",
    "xy_axes",
]
