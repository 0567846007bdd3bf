"""Pictures of the access checks: columns, bases, cups and tools, colliding ones red.

For the report (``report/html.py``: :func:`plotly_traces` adds one Mesh3d per
solid to the 3D view) and the cell sheet (``report/cellsheet.py``:
:func:`draw_cell_sheet_overlay` draws the true base footprints and the table's
outline on its axes). Both take a :class:`~vacfix.access.check.FixtureCheck`, or
its ``to_dict()`` as stored in plan.json, so the report can draw from the file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access.check import FixtureCheck
from vacfix.access.geometry import ModuleGeometry, Table, ToolSpec
from vacfix.access.solids import module_pieces, tool_solid
from vacfix.inputs.screws import Screw

RED = "#d62728"
MODULE_COLOURS = {"cup": "#1f77b4", "column": "#7f7f7f", "base": "#8c564b"}
TOOL = "#2ca02c"


@dataclass(frozen=True)
class DrawSolid:
    """One solid to draw."""

    name: str
    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]
    colour: str
    colliding: bool


def _as_dict(check: FixtureCheck | dict[str, Any]) -> dict[str, Any]:
    return check.to_dict() if isinstance(check, FixtureCheck) else check


def scene_solids(check: FixtureCheck | dict[str, Any], module: ModuleGeometry, screws: Sequence[Screw], tool: ToolSpec) -> list[DrawSolid]:
    """The modules' pieces and the tools of one checked configuration, each coloured (red: colliding)."""
    d = _as_dict(check)
    points = np.array([[m["x_mm"], m["y_mm"], m["contact_z_mm"]] for m in d["modules"]], dtype=np.float64).reshape(-1, 3)
    out = []
    for pc in module_pieces(points, float(d["table_z_mm"]), module):
        hit = _piece_collides(d["modules"][pc.module], pc.kind)
        out.append(DrawSolid(f"module {pc.module + 1} {pc.kind}", pc.vertices, pc.faces, RED if hit else MODULE_COLOURS[pc.kind], hit))
    access = {t["screw"]: t for t in d["tool_access"]}
    for s in screws:
        v, f = tool_solid(np.asarray(s.position), np.asarray(s.axis), tool)
        clear = bool(access.get(s.id, {}).get("clear", True))
        out.append(DrawSolid(f"tool, screw {s.id}" + ("" if clear else " (blocked)"), v, f, TOOL if clear else RED, not clear))
    return out


def _piece_collides(m: dict[str, Any], kind: str) -> bool:
    """Which piece of a module to draw red: the one whose check failed (all of it when it blocks a tool)."""
    def neg(key: str) -> bool:
        v = m.get(key)
        return v is not None and v < 0

    if m["blocks_screws"] or not m["in_stroke"]:
        return True
    if kind == "cup":
        return neg("cup_gap_mm")
    if kind == "column":
        return neg("column_gap_mm")
    return neg("base_gap_mm") or not m["on_table"] or bool(m["overlaps"])


def plotly_traces(solids: Sequence[DrawSolid], opacity: float = 0.55) -> list[Any]:
    """One plotly Mesh3d per solid, legend-grouped by kind (modules, tools)."""
    import plotly.graph_objects as go

    traces = []
    for s in solids:
        v, f = s.vertices, s.faces
        group = "tools" if s.name.startswith("tool") else "modules"
        traces.append(go.Mesh3d(x=np.round(v[:, 0], 2), y=np.round(v[:, 1], 2), z=np.round(v[:, 2], 2), i=f[:, 0], j=f[:, 1], k=f[:, 2],
                                color=s.colour, opacity=opacity, name=s.name, legendgroup=group, showlegend=True, flatshading=True,
                                hovertext=s.name + (" — collides" if s.colliding else ""), hoverinfo="text"))
    return traces


def draw_cell_sheet_overlay(ax: Any, check: FixtureCheck | dict[str, Any], module: ModuleGeometry, table: Table,
                            ref: Sequence[float] = (0.0, 0.0)) -> None:
    """On a top-view matplotlib axes: each base's true footprint (red: colliding) and the table's outline.

    Args:
        ax: the axes, in coordinates from the reference corner ``ref`` (mm).
        check: the configuration's check (or its dict).
        module: the module geometry (base size).
        table: the table; an unbounded side is drawn to the axes' edge, dashed.
        ref: the reference corner R subtracted from posed-frame coordinates.
    """
    from matplotlib.patches import Rectangle

    d = _as_dict(check)
    hx, hy = module.base_half
    for m in d["modules"]:
        x, y = m["x_mm"] - ref[0], m["y_mm"] - ref[1]
        colour = RED if m["collides"] else MODULE_COLOURS["base"]
        ax.add_patch(Rectangle((x - hx, y - hy), 2 * hx, 2 * hy, fc="none", ec=colour, lw=1.4, ls="-"))
        if m["collides"]:
            ax.annotate("; ".join(m["problems"]), (x, y + hy), xytext=(0, 3), textcoords="offset points", ha="center", va="bottom",
                        fontsize=6, color=RED)
    if table.bounded:
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        tx0 = table.x0 - ref[0] if math.isfinite(table.x0) else x0
        tx1 = table.x1 - ref[0] if math.isfinite(table.x1) else x1
        ty0 = table.y0 - ref[1] if math.isfinite(table.y0) else y0
        ty1 = table.y1 - ref[1] if math.isfinite(table.y1) else y1
        ax.add_patch(Rectangle((tx0, ty0), tx1 - tx0, ty1 - ty0, fc="none", ec="k", lw=1.2, ls="--", label="table"))


def fig_access_3d(part_vertices: NDArray[np.float64], part_faces: NDArray[np.int64], solids: Sequence[DrawSolid], title: str = "",
                  max_faces: int = 6000) -> Any:
    """A static 3D picture (matplotlib) of the part and the solids, for documents."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(7.0, 5.0), constrained_layout=True)
    ax = fig.add_subplot(projection="3d")
    f = np.asarray(part_faces)
    if len(f) > max_faces:
        f = f[np.linspace(0, len(f) - 1, max_faces).astype(np.int64)]
    ax.add_collection3d(Poly3DCollection(np.asarray(part_vertices)[f], facecolor="#cccccc", edgecolor="none", alpha=0.35))
    pts = [np.asarray(part_vertices)]
    for s in solids:
        ax.add_collection3d(Poly3DCollection(s.vertices[s.faces], facecolor=s.colour, edgecolor="none", alpha=0.7 if s.colliding else 0.45))
        pts.append(s.vertices)
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    c, r = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=12, azim=-60)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    if title:
        ax.set_title(title, fontsize=8)
    return fig
