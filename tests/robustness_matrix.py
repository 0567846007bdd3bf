"""The bad-input matrix: each row builds an input, runs the CLI, and says what must happen.

``tests/test_robustness.py`` runs every row; ``scripts/robustness_doc.py``
runs them too and writes ``docs/robustness.md`` from what vacfix actually did.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import trimesh

from vacfix.examples import CASING_MESH, CASING_SCREWS

QUICK = ["--nmax", "2", "--no-report", "--search-budget", "20000", "--quiet"]


@dataclass(frozen=True)
class Row:
    name: str
    """What the input is."""
    build: Callable[[Path], list[str]]
    """Writes the input under a folder and returns the CLI arguments."""
    code: tuple[int, ...]
    """Allowed exit codes."""
    message: str
    """A regular expression the stderr must match."""
    expected: str
    """The documented behaviour, in words."""


def _box(path: Path, extents=(100.0, 60.0, 30.0)) -> Path:
    trimesh.creation.box(extents=extents).export(path)
    return path


def _screws(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _plan(mesh: Path | str, *extra: str, out: Path, screws: Path | str = CASING_SCREWS) -> list[str]:
    return ["plan", str(mesh), "--screws", str(screws), "--out", str(out), *QUICK, *extra]


def missing(tmp: Path) -> list[str]:
    return _plan(tmp / "nope.stl", out=tmp / "out")


def directory(tmp: Path) -> list[str]:
    (tmp / "adir.stl").mkdir()
    return _plan(tmp / "adir.stl", out=tmp / "out")


def empty(tmp: Path) -> list[str]:
    (tmp / "empty.stl").write_bytes(b"")
    return _plan(tmp / "empty.stl", out=tmp / "out")


def truncated(tmp: Path) -> list[str]:
    data = CASING_MESH.read_bytes()[:5000]
    (tmp / "cut.stl").write_bytes(data)
    return _plan(tmp / "cut.stl", out=tmp / "out")


def ascii_garbage(tmp: Path) -> list[str]:
    (tmp / "garbage.stl").write_text("solid part\n facet normal 0 0 1\n  outer loop\n   vertex 1 2 x\n what is this\nendsolid\n")
    return _plan(tmp / "garbage.stl", out=tmp / "out")


def png_renamed(tmp: Path) -> list[str]:
    (tmp / "picture.stl").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    return _plan(tmp / "picture.stl", out=tmp / "out")


def zero_faces(tmp: Path) -> list[str]:
    (tmp / "points.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    return _plan(tmp / "points.obj", out=tmp / "out")


def nan_vertices(tmp: Path) -> list[str]:
    (tmp / "nan.obj").write_text("v 0 0 0\nv 10 0 0\nv 0 nan 0\nv 0 0 inf\nf 1 2 3\nf 1 2 4\n")
    return _plan(tmp / "nan.obj", "--mass", "1", out=tmp / "out")


def all_degenerate(tmp: Path) -> list[str]:
    (tmp / "flat.obj").write_text("v 0 0 0\nv 1 1 1\nv 2 2 2\nv 3 3 3\nf 1 2 3\nf 2 3 4\n")
    return _plan(tmp / "flat.obj", "--mass", "1", out=tmp / "out")


def single_triangle(tmp: Path) -> list[str]:
    (tmp / "tri.obj").write_text("v 0 0 0\nv 100 0 0\nv 0 100 0\nf 1 2 3\n")
    return _plan(tmp / "tri.obj", "--mass", "0.2", "--com", "20,20,5", out=tmp / "out")


def metres_without_units(tmp: Path) -> list[str]:
    return _plan(_box(tmp / "metres.stl", (0.1, 0.06, 0.03)), out=tmp / "out")


def upside_down(tmp: Path) -> list[str]:
    # An open dome resting on its rim, opening downwards: everything visible from
    # below is steep or above the COM.
    dome = trimesh.creation.icosphere(4, radius=50.0)
    dome.update_faces(dome.triangles_center[:, 2] > 0)
    dome.remove_unreferenced_vertices()
    dome.export(tmp / "dome.stl")
    return _plan(tmp / "dome.stl", "--mass", "0.3", out=tmp / "out")


def too_many_rays(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, "--max-rays", "1000", out=tmp / "out")


def screws_missing(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, out=tmp / "out", screws=tmp / "none.yaml")


def screws_bad_yaml(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / "s.yaml", "screws: [\n  - {id: a, position: [0, 0"))


def screws_duplicate(tmp: Path) -> list[str]:
    text = "screws:\n  - {id: a, position: [0, 0, 64]}\n  - {id: a, position: [10, 0, 64]}\n"
    return _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / "s.yaml", text))


def screws_nan(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / "s.yaml", "screws:\n  - {id: a, position: [.nan, 0, 64]}\n"))


def screws_zero_axis(tmp: Path) -> list[str]:
    text = "screws:\n  - {id: a, position: [0, 0, 64], axis: [0, 0, 0]}\n"
    return _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / "s.yaml", text))


def screw_far_away(tmp: Path) -> list[str]:
    text = "screws:\n  - {id: near, position: [0, 0, 64]}\n  - {id: far, position: [5000, 0, 64]}\n"
    return _plan(CASING_MESH, "--mass", "1.19", out=tmp / "out", screws=_screws(tmp / "s.yaml", text))


def mass_nonpositive(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, "--mass", "-1", out=tmp / "out")


def com_outside(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, "--com", "150,0,30", out=tmp / "out")


def contradictory(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, "--nmin", "3", "--nmax", "2", out=tmp / "out")


def unknown_cup(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, "--cup", "sgb99", out=tmp / "out")


def unwritable_out(tmp: Path) -> list[str]:
    (tmp / "afile").write_text("x")
    return _plan(CASING_MESH, out=tmp / "afile" / "out")


def foreign_out(tmp: Path) -> list[str]:
    (tmp / "out").mkdir()
    (tmp / "out" / "notes.txt").write_text("mine")
    return _plan(CASING_MESH, out=tmp / "out")


def other_schema(tmp: Path) -> list[str]:
    (tmp / "plan.json").write_text(json.dumps({"schema": "vacfix.plan", "schema_version": 99}))
    return ["report", str(tmp / "plan.json"), "--out", str(tmp / "out")]


def not_a_plan(tmp: Path) -> list[str]:
    (tmp / "plan.json").write_text(json.dumps({"hello": 1}))
    return ["report", str(tmp / "plan.json"), "--out", str(tmp / "out")]


ROWS: list[Row] = [
    Row("missing mesh file", missing, (2,), r"not found: check the path", "one line naming the file; exit 2"),
    Row("a folder instead of a file", directory, (2,), r"is a folder", "names the folder, asks for a mesh file; exit 2"),
    Row("empty file", empty, (2,), r"is empty", "says the file is empty; exit 2"),
    Row("truncated binary STL", truncated, (2,), r"is truncated", "says how many triangles the header announces and how short the file is; exit 2"),
    Row("ASCII STL with garbage", ascii_garbage, (2,), r"could not be read|no faces|holds no", "says it cannot be read as STL; exit 2"),
    Row("a PNG renamed .stl", png_renamed, (2,), r"is a PNG image, not a mesh", "says it is an image, not a mesh; exit 2"),
    Row("zero faces", zero_faces, (2,), r"no faces|holds no", "says the mesh has no faces; exit 2"),
    Row("NaN / inf vertices", nan_vertices, (2,), r"NaN or infinite", "counts the bad vertices; exit 2"),
    Row("all faces degenerate", all_degenerate, (2,), r"degenerate", "says every face has zero area; exit 2"),
    Row("a single flat triangle", single_triangle, (0, 1, 2), r"", "a flat part of zero volume: planned like any other (warnings for the far screws), or a clear 'no configuration'; never a traceback"),
    Row("a mesh in metres without --units", metres_without_units, (2,), r"--units", "warns that the size is implausible and names --units; then no candidates; exit 2"),
    Row("upside down (nothing usable below the COM)", upside_down, (2,), r"no contact candidate survives", "says no candidate survives Steps 1-3 and suggests --up; exit 2"),
    Row("more rays than the cap", too_many_rays, (2,), r"--max-rays", "says how many rays it would need and names --grid / --max-rays; exit 2"),
    Row("screw file missing", screws_missing, (2,), r"not found.*--screws", "names the file and --screws; exit 2"),
    Row("screw file: bad YAML", screws_bad_yaml, (2,), r"not valid YAML", "names the file and the parse error; exit 2"),
    Row("screw file: duplicate ids", screws_duplicate, (2,), r"entry 1.*duplicate id 'a'", "names the file, the entry and the id; exit 2"),
    Row("screw file: NaN position", screws_nan, (2,), r"entry 0.*NaN", "names the file and the entry; exit 2"),
    Row("screw file: zero axis", screws_zero_axis, (2,), r"zero vector", "names the entry and asks for a push direction; exit 2"),
    Row("a screw far outside the part", screw_far_away, (0, 1), r"far outside the part", "plans, with a warning naming the screw; exit 0 or 1"),
    Row("mass <= 0", mass_nonpositive, (2,), r"mass must be a positive", "asks for a positive mass; exit 2"),
    Row("COM outside the mesh bounds", com_outside, (0, 1), r"outside the part's bounding box", "plans, with a warning about --com; exit 0 or 1"),
    Row("contradictory options (--nmin > --nmax)", contradictory, (2,), r"n_min <= n_max", "says which options conflict; exit 2"),
    Row("unknown cup model", unknown_cup, (2,), r"unknown cup model 'sgb99'.*sgb10", "lists the valid names; exit 2"),
    Row("unwritable output folder", unwritable_out, (2,), r"cannot create the output folder", "names the folder; exit 2"),
    Row("output folder holding someone else's files", foreign_out, (2,), r"was not written by vacfix.*--force", "refuses, names --force; the files are untouched; exit 2"),
    Row("plan.json of another schema version", other_schema, (2,), r"schema version 99", "says which version it reads; exit 2"),
    Row("a JSON file that is not a plan", not_a_plan, (2,), r"not a vacfix plan", "says so; exit 2"),
]
