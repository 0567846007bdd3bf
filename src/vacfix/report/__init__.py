"""Figures, report.html and the cell sheet, all redrawn from plan.json plus the mesh."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vacfix.errors import MeshError, PlanFileError
from vacfix.report.data import PlanView


def load_plan_mesh(data: dict[str, Any], mesh_path: str | Path | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The posed mesh a plan was made from, from its file (or mesh_path).

    Raises:
        PlanFileError: the mesh file is missing; it names the file and the fix.
    """
    from vacfix.inputs.mesh import clean_mesh, read_mesh_file

    info = data["inputs"]["mesh"]
    path = Path(mesh_path) if mesh_path is not None else Path(info["source"])
    if not path.exists():
        raise PlanFileError(
            f"the plan's mesh '{path}' is not there: pass --mesh FILE to say where the mesh ({info['sha256'][:12]}...) is now"
        )
    try:
        raw, digest = read_mesh_file(path)
    except MeshError as exc:
        raise PlanFileError(str(exc)) from None
    if info["sha256"] and digest != info["sha256"]:
        raise PlanFileError(
            f"mesh '{path}' is not the one the plan was made from (SHA-256 {digest[:12]}... vs {info['sha256'][:12]}...): "
            "pass --mesh with the original file, or re-run vacfix plan"
        )
    _, mesh, _ = clean_mesh(raw, str(path))
    mesh.apply_transform(np.array(info["transform"], float))
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def write_report_files(data: dict[str, Any], folder: Path, vertices: np.ndarray | None, faces: np.ndarray | None,
                       sim: dict[str, Any] | None = None) -> list[Path]:
    """Figures (PNG + PDF), cell sheet (PDF, PNG, CSV) and report.html (with the MuJoCo check, if given) into folder."""
    from vacfix.report.cellsheet import write_cell_sheet
    from vacfix.report.figures import write_figures
    from vacfix.report.html import write_report

    view = PlanView.from_dict(data)
    paths = write_figures(view, folder, vertices)
    paths += write_cell_sheet(view, folder, vertices)
    paths.append(write_report(view, folder, paths, vertices, faces, sim))
    return paths


__all__ = ["PlanView", "load_plan_mesh", "write_report_files"]
