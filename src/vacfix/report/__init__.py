"""Figures, cell sheet and report.html, all redrawn from a read plan (plan.json + stages.npz) and the mesh.

    pf = vacfix.io.plan_file.read_plan(folder)
    vertices, faces = load_plan_mesh(pf)
    write_report_files(pf, out_folder, vertices, faces)
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import MeshError, PlanFileError
from vacfix.io.plan_file import PlanFile
from vacfix.report.data import Footprint, PlanView, footprint_from_mesh, footprint_from_record


def load_plan_mesh(pf: PlanFile, mesh_path: str | Path | None = None) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The posed mesh a plan was made from, from its file (or mesh_path): (V, 3) vertices (mm) and (F, 3) faces.

    Raises:
        PlanFileError: the mesh file is missing or is not the plan's (its SHA-256
            differs); the message names the file and the fix.
    """
    from vacfix.inputs.mesh import clean_mesh, read_mesh_file

    info = pf.mesh
    path = Path(mesh_path) if mesh_path is not None else Path(info.source)
    if not path.exists():
        raise PlanFileError(
            f"the plan's mesh '{path}' is not there: pass --mesh FILE to say where the mesh ({info.sha256[:12]}...) is now"
        )
    try:
        raw, digest = read_mesh_file(path)
    except MeshError as exc:
        raise PlanFileError(str(exc)) from None
    if info.sha256 and digest != info.sha256:
        raise PlanFileError(
            f"mesh '{path}' is not the one the plan was made from (SHA-256 {digest[:12]}... vs {info.sha256[:12]}...): "
            "pass --mesh with the original file, or re-run vacfix plan"
        )
    _, mesh, _ = clean_mesh(raw, str(path))
    mesh.apply_transform(np.asarray(info.transform, dtype=np.float64))
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def part_footprint(view: PlanView, vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None) -> Footprint:
    """The footprint from the mesh when there is one, else from the step-1 rays."""
    if vertices is not None and faces is not None and len(faces):
        return footprint_from_mesh(vertices, faces)
    return footprint_from_record(view.record)


SECOND_CORE = ("ft", "table1", "robust")
"""The figures drawn on a forked child when a second core is free: the force evolution (a panel per screw),
Table I and the robustness figure, about half the drawing time on the example (the rest, with the cell
sheet, here). Measured on the example's demo plan, six runs each, interleaved: the report in 2.17 s median
against 2.52 s with the robustness figure drawn here."""


def write_report_files(pf: PlanFile, folder: Path, vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None,
                       sim: dict[str, Any] | None = None) -> list[Path]:
    """Figures (PNG, and PDF where vector), cell sheet (PDF, PNG, CSV) and report.html (with the MuJoCo check, if given) into folder.

    Args:
        pf: the read plan (:func:`vacfix.io.plan_file.read_plan`); its stage record is loaded from beside it.
        folder: where to write (it must exist).
        vertices, faces: the posed mesh (:func:`load_plan_mesh`); None draws the footprint from the rays and
            leaves the mesh out of the 3D view.
        sim: what ``vacfix simulate`` wrote (sim.json: ``{"simulation": ..., "experiments": ...}``, or
            :func:`vacfix.sim.simulate_plan`'s result itself).

    Returns:
        The paths written, report.html last.
    """
    from vacfix._forked import Forked
    from vacfix.report.cellsheet import write_cell_sheet
    from vacfix.report.figures import figure_names, write_figures
    from vacfix.report.html import build_scene_payload, plotly_js_deflated, write_report

    view = PlanView.from_plan(pf)
    footprint = part_footprint(view, vertices, faces)
    names = figure_names(view)
    theirs = tuple(n for n in names if n in SECOND_CORE)
    mine = tuple(n for n in names if n not in theirs)
    # The heaviest figures on a forked child (a second core: matplotlib holds the GIL), the rest here; on a
    # worker thread meanwhile: plotly.js compressed, the 3D view's arrays built and compressed, the PNGs
    # encoded (zlib, PIL and numpy release the GIL). The child is forked before the thread starts.
    other = Forked(lambda: write_figures(view, folder, footprint, None, sim, theirs), allowed=None if theirs else False)
    with other, ThreadPoolExecutor(max_workers=1) as pool:
        plotly_js = pool.submit(plotly_js_deflated)
        scene = pool.submit(build_scene_payload, view, vertices, faces)
        paths, images = write_figures(view, folder, footprint, pool, sim, mine)
        sheet, sheet_png = write_cell_sheet(view, folder, footprint, pool)
        their_paths, their_images = other.result() if theirs else ([], {})
        paths = sorted(paths + their_paths, key=lambda p: (names.index(p.stem[4:]), p.suffix != ".png"))
        both = images | their_images
        images = {f"fig_{n}": both[f"fig_{n}"] for n in names}
        paths += sheet
        images["cell_sheet"] = sheet_png.result()
        paths.append(write_report(view, folder, images, vertices, faces, sim, plotly_js=plotly_js.result(), scene=scene.result()))
    return paths


__all__ = ["PlanView", "load_plan_mesh", "part_footprint", "write_report_files"]
