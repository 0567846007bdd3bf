"""report.html: one self-contained page, a few MB, that works offline.

What it holds: the judge's verdict as the plan says it, all three models
side by side per screw, the placement, the search, the warnings, the
MuJoCo check when there is one, an interactive 3D view (the mesh, one
toggleable layer of points per stage, the cups, the screws with their axes,
the COM), the figures and the parameters.

How it stays small: plotly.js (4.8 MB) and the 3D view's arrays travel
deflate-compressed and base64-encoded inside the page and are inflated by
the browser's own ``DecompressionStream``; the arrays are typed (float32
coordinates, uint16/uint32 indices) rather than JSON numbers; the mesh is
decimated for display by vertex clustering with each cluster's vertex
placed by its quadric error (so flat faces, edges and the silhouette stay
where they are); the figures are half-size 256-colour copies of the print
PNGs. Nothing is fetched from a network.

This module assembles the page (:func:`write_report`); its parts live beside it:

* :mod:`vacfix.report.html_verdicts`: the headline, the per-screw verdicts, the placement, the search;
* :mod:`vacfix.report.html_checks`: the MuJoCo check, the Monte-Carlo draws and the robustness section;
* :mod:`vacfix.report.html_markup`: tables and numbers in words;
* :mod:`vacfix.report.scene3d` and :mod:`vacfix.report.display_mesh`: the 3D view's traces and meshes;
* :mod:`vacfix.report.assets`: plotly.js, the loader and the style sheet.

Every name they define that the page uses stays importable from here.
"""

from __future__ import annotations

import base64
import dataclasses
import html
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.report.assets import CSS, LOADER, ZLEVEL, b64_block, json_block, plotly_js_deflated
from vacfix.report.data import MODEL_TITLES, PlanView
from vacfix.report.display_mesh import MAX_DISPLAY_FACES, cup_meshes, decimate
from vacfix.report.html_checks import mc_rows, robustness_section, sim_section
from vacfix.report.html_markup import html_table, screw_list
from vacfix.report.html_verdicts import (
    headline,
    headline_class,
    model_cell,
    model_order,
    model_summary,
    placement_table,
    search_table,
    verdict_table,
)
from vacfix.report.scene3d import (
    MAX_DISPLAY_POINTS,
    STAGE_COLOURS,
    Payload,
    Scene,
    build_scene,
    build_scene_payload,
    read_scene,
)

__all__ = [
    "CAPTIONS",
    "CSS",
    "LOADER",
    "MAX_DISPLAY_FACES",
    "MAX_DISPLAY_POINTS",
    "STAGE_COLOURS",
    "ZLEVEL",
    "Payload",
    "Scene",
    "build_scene",
    "build_scene_payload",
    "cup_meshes",
    "decimate",
    "headline",
    "headline_class",
    "mc_rows",
    "model_cell",
    "model_order",
    "model_summary",
    "placement_table",
    "plotly_js_deflated",
    "read_scene",
    "robustness_section",
    "scene_html",
    "search_table",
    "sim_section",
    "verdict_table",
    "write_report",
]


def scene_html(scene: Scene, plotly_js: str) -> str:
    """The 3D view: its div, the compressed plotly.js and arrays, the trace spec and the loader."""
    spec, data, note = scene
    return (f'<div id="view3d" style="height:640px"><p class="note">loading the 3D view…</p></div><p class="note">{html.escape(note)}.</p>'
            + b64_block("plotly-js", plotly_js) + b64_block("scene-data", data) + json_block("scene-spec", spec)
            + f"<script>{LOADER}</script>")


CAPTIONS = {
    "fig_step1-4": "Support point selection pipeline (Steps 1-4).",
    "fig_step2_problem": "Step-2 points kept and rejected by the continuity filter, top and side views.",
    "fig_convexhull": "Support configurations on the XY plane: contact disks, support region, COM.",
    "fig_ft": "Force per balloon under the increasing press: the point model's contact forces (solid, the paper's figure) and the "
              "compliance model's cup normal forces up to their first limit (dashed); the dotted line is the judge's first limit.",
    "fig_table1": "Table I: the point model's pull/push forces per balloon at the required press.",
    "cell_sheet": "Cell sheet: top view of the table with the part's footprint, the magnetic bases and the reference corner.",
}


def _params(view: PlanView) -> list[list[str]]:
    """The parameters table: the config, the cup, the mesh and the software versions."""
    pf = view.plan
    rows = [[k, str(v)] for k, v in dataclasses.asdict(pf.config).items() if k != "extra"]
    rows += [[f"cup.{k}", str(v)] for k, v in dataclasses.asdict(pf.cup).items()]
    rows += [["mesh.source", pf.mesh.source], ["mesh.sha256", pf.mesh.sha256], ["mesh.units", pf.mesh.units], ["mesh.up", pf.mesh.up],
             ["mesh.faces", f"{pf.mesh.n_faces:,}"], ["mesh.watertight", str(pf.mesh.watertight)]]
    rows += [[f"software.{k}", v] for k, v in pf.software.items()]
    return rows


def write_report(view: PlanView, folder: Path, images: dict[str, bytes], vertices: NDArray[np.float64] | None,
                 faces: NDArray[np.int64] | None, sim: dict[str, Any] | None = None, plotly_js: str | None = None,
                 scene: Scene | None = None) -> Path:
    """Write report.html into folder.

    Args:
        images: per file stem (``fig_ft``, ``cell_sheet``, ...) the PNG to embed.
        vertices, faces: the posed mesh for the 3D view (None: points, cups and screws only).
        sim: the MuJoCo check (see :func:`vacfix.report.write_report_files`).
        plotly_js: :func:`plotly_js_deflated`'s text, when the caller computed it already.
        scene: :func:`build_scene_payload`'s result, when the caller computed it already.
    """
    pf = view.plan
    parts: list[str] = []
    title = f"vacfix plan: {html.escape(Path(pf.mesh.source).name)}"
    parts.append(f"<h1>{title}</h1>")
    text, _ = headline(view)
    parts.append(f"<p id='headline' class='headline {headline_class(view)}'><b>{html.escape(text)}</b></p>")
    c = view.chosen
    if c is not None:
        items = [model_summary(m, c, view.judge) for m in model_order(view.judge)]
        parts.append("<ul id='models'>" + "".join(f"<li>{html.escape(t)}</li>" for t in items) + "</ul>")
    parts.append(f"<p class='note'>Part mass {pf.mass_kg:.3f} kg ({html.escape(pf.mass_source)}), COM "
                 f"({', '.join(f'{x:.1f}' for x in pf.com)}) mm ({html.escape(pf.com_source)}); required press {view.press:g} N; "
                 f"cup {html.escape(pf.cup.name)}: r = {pf.cup.radius_mm:g} mm, f_max = {pf.cup.f_max_n:g} N.</p>")
    if pf.warnings:
        parts.append("<h2 id='warnings'>Warnings</h2><ul>" + "".join(f'<li class="warn">{html.escape(w)}</li>' for w in pf.warnings) + "</ul>")
    if c is not None:
        parts.append(f"<h2 id='verdicts'>Per-screw verdicts: the plan, {c.n} modules</h2>" + verdict_table(view, c))
        parts.append("<p class='note'>“At most X N with any distribution”: the LP bound, the largest press for which any admissible "
                     "distribution of ring forces (friction, vacuum preload) holds; an upper bound on any fixture with these contacts. "
                     "The point model is the paper's: minimum-norm least-squares contact forces; “not an equilibrium” means they leave "
                     "force or moment unbalanced beyond the tolerance, so its “holds” is not physically checked there.</p>")
        parts.append(f"<h2 id='placement'>Placement ({c.n} modules)</h2>" + placement_table(view, c))
    for n, other in view.configs.items():
        if other is c:
            continue
        verdict = "holds every screw" if other.holds_all else f"fails screw(s) {screw_list(other.failing)}"
        parts.append(f"<details><summary>Best {n}P: {html.escape(MODEL_TITLES[view.judge])} {verdict}</summary>"
                     + verdict_table(view, other) + placement_table(view, other) + "</details>")
    parts.append(robustness_section(view, images, sim))
    parts.append("<h2 id='search'>Search</h2>" + search_table(view))
    parts.append("<h2>3D view</h2>" + scene_html(scene if scene is not None else build_scene_payload(view, vertices, faces),
                                                 plotly_js if plotly_js is not None else plotly_js_deflated()))
    parts.append("<h2>Figures</h2>")
    for stem, cap in CAPTIONS.items():
        if stem in images:
            data = base64.b64encode(images[stem]).decode("ascii")
            parts.append(f"<figure><img alt='{html.escape(stem)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption class='note'>{html.escape(cap)} Print version: {html.escape(stem)}.png (300 dpi).</figcaption></figure>")
    if sim:
        parts.append(sim_section(sim))
    parts.append("<h2>Stage counts</h2>" + html_table(["set", "points", "removed", "stage"],
                                                        [[str(r["set"]), f"{r['count']:,}", f"{r['removed']:,}" if r["removed"] else "", str(r["by"])]
                                                         for r in pf.count_table]))
    parts.append("<h2>Parameters</h2>" + html_table(["parameter", "value"], _params(view)))
    page = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>{title}</title><style>{CSS}</style></head>"
        "<body>" + "\n".join(parts)
        + f"<p class='note'>Written by vacfix {html.escape(pf.software.get('vacfix', '?'))} from a plan made at "
        f"{html.escape(pf.created_utc)}; works offline (no network requests).</p></body></html>\n"
    )
    path = folder / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
