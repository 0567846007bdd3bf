"""The cell sheet: a top view of the table for the person setting up the cell.

Coordinates are given from the reference corner R, the minimum corner of the
part's footprint (its bounding box in the posed frame): X along +x, Y along
+y, in mm. Each magnetic base is drawn at its footprint with its id, its
(X, Y) and the actuator extension.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any, cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from vacfix.report.data import PlanView  # noqa: E402
from vacfix.report.figures import COM, CONTACT, STYLE, outline_xy  # noqa: E402


def cell_rows(view: PlanView) -> list[dict[str, float | int | str]]:
    """One row per module of the chosen plan, coordinates from the reference corner."""
    if view.chosen_n is None:
        return []
    ref = view.bounds[0, :2]
    rows = []
    for m in view.configs[view.chosen_n].modules:
        rows.append(
            {
                "module": m["id"],
                "X_mm": round(m["x_mm"] - ref[0], 1),
                "Y_mm": round(m["y_mm"] - ref[1], 1),
                "extension_mm": round(m["extension_mm"], 1),
                "contact_z_mm": round(m["contact_z_mm"], 2),
                "in_stroke": "yes" if m["in_stroke"] else "NO",
            }
        )
    return rows


def cell_csv(view: PlanView) -> str:
    rows = cell_rows(view)
    buf = io.StringIO()
    fields = ["module", "X_mm", "Y_mm", "extension_mm", "contact_z_mm", "in_stroke"]
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()


def fig_cell_sheet(view: PlanView, outline: NDArray[np.float64]) -> Figure:
    """The table's top view with bases, ids, coordinates, extensions, outline and COM."""
    cup = view.data["inputs"]["cup"]
    base = float(cup.get("base_size_mm", 50.0))
    ref = view.bounds[0, :2]
    rows = cell_rows(view)
    with plt.rc_context(cast(Any, STYLE)):
        fig, ax = plt.subplots(figsize=(7.0, 5.6), constrained_layout=True)
        o = outline - ref
        ax.add_patch(Polygon(o, closed=True, fc="#f0f0f0", ec="0.3", lw=0.8, label="part outline (above)"))
        for r in rows:
            x, y = float(r["X_mm"]), float(r["Y_mm"])
            ax.add_patch(Rectangle((x - base / 2, y - base / 2), base, base, fc="#c6dbef", ec=CONTACT, lw=1.0, alpha=0.85))
            ax.add_patch(Circle((x, y), view.radius, fc="white", ec=CONTACT, lw=0.8))
            ax.text(x, y, str(r["module"]), ha="center", va="center", fontsize=9, weight="bold", color=CONTACT)
            ax.annotate(
                f"#{r['module']}  X {x:.1f}  Y {y:.1f} mm\nextension {float(r['extension_mm']):.1f} mm",
                (x, y - base / 2), xytext=(0, -4), textcoords="offset points", ha="center", va="top", fontsize=7,
            )
        com = view.com[:2] - ref
        ax.plot(*com, marker="+", ms=10, mew=1.5, color=COM, label="COM")
        ax.plot(0, 0, marker="s", ms=6, color="k")
        ax.annotate("R (0, 0)", (0, 0), xytext=(-4, -10), textcoords="offset points", ha="right", fontsize=7)
        ax.annotate("", xy=(30, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="->", lw=0.8))
        ax.annotate("", xy=(0, 30), xytext=(0, 0), arrowprops=dict(arrowstyle="->", lw=0.8))
        ax.text(32, 0, "X", va="center", fontsize=7)
        ax.text(0, 32, "Y", ha="center", fontsize=7)
        ax.set_aspect("equal")
        ext = view.bounds[1, :2] - ref
        pad = base
        ax.set_xlim(-pad, ext[0] + pad)
        ax.set_ylim(-pad - 15, ext[1] + pad)
        ax.set_xlabel("X from R [mm]")
        ax.set_ylabel("Y from R [mm]")
        table_z = view.data.get("table_z_mm")
        n = view.chosen_n
        ax.set_title(
            f"Cell sheet: {n} balloon hands ({cup['name']}), top view of the table\n"
            f"R = min corner of the part's footprint, ({ref[0]:.1f}, {ref[1]:.1f}) mm in the CAD frame; table plane at z = {table_z:.1f} mm",
            fontsize=7,
        )
        ax.grid(lw=0.3, alpha=0.4)
        ax.legend(loc="upper right", frameon=False)
    return fig


def write_cell_sheet(view: PlanView, folder: Path, mesh_vertices: NDArray[np.float64] | None = None) -> list[Path]:
    """cell_sheet.pdf, cell_sheet.png and cell_sheet.csv into folder."""
    fig = fig_cell_sheet(view, outline_xy(view, mesh_vertices))
    paths = [folder / "cell_sheet.pdf", folder / "cell_sheet.png", folder / "cell_sheet.csv"]
    fig.savefig(paths[0], metadata={"CreationDate": None})
    fig.savefig(paths[1], dpi=200)
    plt.close(fig)
    paths[2].write_text(cell_csv(view), encoding="utf-8")
    return paths
