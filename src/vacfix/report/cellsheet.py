"""The cell sheet: a top view of the table for the person setting up the cell.

It shows the part's real footprint (the outline of its XY projection, holes
included), each module's square magnetic base (``cup.base_size_mm``) with
its number, its coordinates and the actuator extension, and the reference
corner R: the minimum corner of the part's footprint (its bounding box in
the posed frame), from which X runs along +x and Y along +y, in mm.
"""

from __future__ import annotations

import csv
import io
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any, cast

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402
from matplotlib.transforms import Affine2D  # noqa: E402

from vacfix.report.data import Footprint, PlanView  # noqa: E402
from vacfix.report.figures import COM, CONTACT, STYLE, encode_png, outline_patch, rasterize, save_pdf  # noqa: E402

FIELDS = ["module", "X_mm", "Y_mm", "extension_mm", "contact_z_mm", "tilt_deg"]
"""The cell sheet CSV's columns."""


def cell_rows(view: PlanView) -> list[dict[str, float | int]]:
    """One row per module of the chosen plan, coordinates from the reference corner."""
    c = view.chosen
    if c is None:
        return []
    ref = view.bounds[0, :2]
    return [{"module": m.id, "X_mm": round(m.x - float(ref[0]), 1), "Y_mm": round(m.y - float(ref[1]), 1),
             "extension_mm": round(m.extension_mm, 1), "contact_z_mm": round(m.contact_z, 2), "tilt_deg": round(m.tilt_deg, 1)}
            for m in c.modules]


def cell_csv(view: PlanView) -> str:
    """The cell sheet as CSV (see FIELDS)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    for r in cell_rows(view):
        w.writerow(r)
    return buf.getvalue()


def fig_cell_sheet(view: PlanView, footprint: Footprint) -> Figure:
    """The table's top view: footprint, bases with ids, coordinates and extensions, R, COM."""
    cup = view.cup
    base = float(cup.base_size_mm)
    ref = view.bounds[0, :2]
    rows = cell_rows(view)
    c = view.chosen
    with matplotlib.rc_context(cast(Any, STYLE)):
        fig = Figure(figsize=(7.0, 5.6))
        ax = fig.subplots()
        fig.subplots_adjust(left=0.1, right=0.98, bottom=0.09, top=0.93)
        shifted = Affine2D().translate(-float(ref[0]), -float(ref[1]))
        patch = outline_patch(footprint, fc="#f0f0f0", ec="0.3", lw=0.8, label=f"part footprint (above the table; {footprint.source})")
        patch.set_transform(shifted + ax.transData)
        ax.add_patch(patch)
        for r in rows:
            x, y = float(r["X_mm"]), float(r["Y_mm"])
            ax.add_patch(Rectangle((x - base / 2, y - base / 2), base, base, fc="#c6dbef", ec=CONTACT, lw=1.0, alpha=0.85,
                                   label="magnetic base" if r is rows[0] else None))
            ax.add_patch(Circle((x, y), view.radius, fc="white", ec=CONTACT, lw=0.8))
            ax.text(x, y, str(r["module"]), ha="center", va="center", fontsize=9, weight="bold", color=CONTACT)
            ax.annotate(f"#{r['module']}  X {x:.1f}  Y {y:.1f} mm\nextension {float(r['extension_mm']):.1f} mm",
                        (x, y - base / 2), xytext=(0, -4), textcoords="offset points", ha="center", va="top", fontsize=7)
        com = view.com[:2] - ref
        ax.plot(float(com[0]), float(com[1]), marker="+", ms=10, mew=1.5, color=COM, ls="none", label="COM")
        ax.plot(0, 0, marker="s", ms=6, color="k", ls="none")
        ax.annotate("R (0, 0)", (0, 0), xytext=(-4, -10), textcoords="offset points", ha="right", fontsize=7)
        ax.annotate("", xy=(30, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="->", lw=0.8))
        ax.annotate("", xy=(0, 30), xytext=(0, 0), arrowprops=dict(arrowstyle="->", lw=0.8))
        ax.text(32, 0, "X", va="center", fontsize=7)
        ax.text(0, 32, "Y", ha="center", fontsize=7)
        ax.set_aspect("equal")
        ext = view.bounds[1, :2] - ref
        pad = base
        ax.set_xlim(-pad, float(ext[0]) + pad)
        ax.set_ylim(-pad - 15, float(ext[1]) + pad)
        ax.set_xlabel("X from R [mm]")
        ax.set_ylabel("Y from R [mm]")
        if c is None:
            head = "Cell sheet: no plan (no admissible configuration)"
            table = ""
        else:
            head = f"Cell sheet: {c.n} balloon hands ({cup.name}), top view of the table"
            table = f"; table at z = {c.table_z_mm:.1f} mm, stroke {cup.stroke_mm:g} mm"
        ax.set_title(f"{head}{table}\nR = the min corner of the part's footprint, ({ref[0]:.1f}, {ref[1]:.1f}) mm in the CAD frame; "
                     "extension = actuator travel above its zero", fontsize=7)
        ax.grid(lw=0.3, alpha=0.4)
        ax.legend(loc="upper right")
    return fig


def write_cell_sheet(view: PlanView, folder: Path, footprint: Footprint, pool: Executor | None = None) -> tuple[list[Path], Future[bytes]]:
    """cell_sheet.pdf, cell_sheet.png (300 dpi) and cell_sheet.csv into folder.

    Args:
        pool: where the PNG is encoded (the caller's worker thread); a private one when None.

    Returns:
        The paths, and (the future of) the display PNG for report.html.
    """
    fig = fig_cell_sheet(view, footprint)
    paths = [folder / "cell_sheet.pdf", folder / "cell_sheet.png", folder / "cell_sheet.csv"]
    img = rasterize(fig)
    if pool is None:
        done: Future[bytes] = Future()
        done.set_result(encode_png(img, paths[1]))
    else:
        done = pool.submit(encode_png, img, paths[1])
    save_pdf(fig, paths[0])
    paths[2].write_text(cell_csv(view), encoding="utf-8")
    return paths, done
