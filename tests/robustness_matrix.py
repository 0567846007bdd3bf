"""The bad-input matrix: each row builds an input, runs the CLI, and says what must happen.

``tests/test_robustness.py`` runs every row; ``scripts/robustness_doc.py``
runs them too and writes ``docs/robustness.md`` from what vacfix actually did.

Every row runs with the row's temporary folder as the working directory.
Rows marked ``hang`` are inputs that used to hang or exhaust memory: they run
in a subprocess whose timeout is the assertion that they return. Rows marked
``subprocess`` need a fresh interpreter (an environment variable read at
start-up, a resource limit). ``after`` checks what must still be there (the
user's files), ``around`` holds something during the run (a lock).
"""

from __future__ import annotations

import contextlib
import gzip
import io
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from pathlib import Path

import trimesh

from vacfix.examples import CASING_MESH, CASING_SCREWS

QUICK = ["--nmax", "2", "--no-report", "--quiet"]
HANG_TIMEOUT_S = 30.0
"""Generous: the hang rows return in well under 2 s (docs/robustness.md lists the measured times)."""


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
    after: Callable[[Path], None] | None = None
    """Asserts what must hold afterwards (the user's files are still there)."""
    around: Callable[[Path], AbstractContextManager[None]] | None = None
    """Something held while the command runs (e.g. another run's lock)."""
    env: dict[str, str] = field(default_factory=dict)
    """Environment for the run; a value "{tmp}/..." is under the row's folder."""
    subprocess: bool = False
    """Run ``python -m vacfix`` in a fresh interpreter."""
    hang: bool = False
    """An input that used to hang or run out of memory: a subprocess with a timeout."""
    fsize: int | None = None
    """RLIMIT_FSIZE for the subprocess (writes past it fail like a full disk)."""
    xfail: str | None = None
    """Why the row is expected to fail for now (strict: it must fail)."""


# --- inputs -------------------------------------------------------------------------------


def _box(path: Path, extents=(100.0, 60.0, 30.0)) -> Path:
    trimesh.creation.box(extents=extents).export(path)
    return path


def _screws(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


BOX_SCREWS = "screws:\n  - {id: a, position: [0, 0, 15]}\n"


def _plan(mesh: Path | str, *extra: str, out: Path | str, screws: Path | str = CASING_SCREWS) -> list[str]:
    return ["plan", str(mesh), "--screws", str(screws), "--out", str(out), *QUICK, *extra]


def _cand(tmp: Path, *extra: str, screws: str | None = BOX_SCREWS, name: str = "s.yaml") -> list[str]:
    """`vacfix candidates` on a small box (quick), with a screw file."""
    args = ["candidates", str(_box(tmp / "box.stl")), "--out", str(tmp / "out"), "--quiet"]
    if screws is not None:
        args += ["--screws", str(_screws(tmp / name, screws))]
    return args + list(extra)


def _flags(*flags: str) -> Callable[[Path], list[str]]:
    return lambda tmp: _plan(CASING_MESH, *flags, out=tmp / "out")


def _to(out: str, *flags: str) -> Callable[[Path], list[str]]:
    """`vacfix plan` of the example into ``out`` (a path as the user types it, relative to the row's folder)."""
    return lambda tmp: _plan(CASING_MESH, *flags, out=out)


def _screw_file(text: str, name: str = "s.yaml") -> Callable[[Path], list[str]]:
    return lambda tmp: _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / name, text))


def _cup_file(text: str, name: str = "cup.yaml") -> Callable[[Path], list[str]]:
    def build(tmp: Path) -> list[str]:
        (tmp / name).write_text(text)
        return _plan(CASING_MESH, "--cup", str(tmp / name), out=tmp / "out")

    return build


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def _zero(path: Path) -> Path:
    path.symlink_to("/dev/zero")
    return path


BOMB = "".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 9) if p else ', '.join(['lol'] * 9)}]\n"
               for p, c in zip([""] + list("abcdefgh"), "abcdefghi"))
"""The 'billion laughs': nine levels of nine aliases each (387 million values expanded)."""


# --- a vacfix-written folder and a real plan, made once per process --------------------------

_CACHE: dict[str, Path] = {}


def demo_folder() -> Path:
    """A folder `vacfix demo` wrote (quick settings), made once per process."""
    if "demo" not in _CACHE:
        from vacfix.cli.main import main

        base = Path(tempfile.mkdtemp(prefix="vacfix-matrix-"))
        import atexit

        atexit.register(shutil.rmtree, base, True)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            code = main(["demo", "--out", str(base / "demo"), *QUICK])
        assert code in (0, 1), code
        _CACHE["demo"] = base / "demo"
    return _CACHE["demo"]


def _copy_demo(tmp: Path, name: str = "demo") -> Path:
    dest = tmp / name
    shutil.copytree(demo_folder(), dest, symlinks=True)
    return dest


def _damaged(mutate: Callable[[dict], None], stages: Callable[[dict], None] | None = None) -> Callable[[Path], list[str]]:
    """A copy of the demo's plan.json (and stages.npz) with one thing broken."""

    def build(tmp: Path) -> list[str]:
        import hashlib

        import numpy as np

        data = json.loads((demo_folder() / "plan.json").read_text())
        record = data["stages"]["record"]["file"]
        if stages is None:
            shutil.copy2(demo_folder() / record, tmp / record)
        else:  # a damaged stage record whose hash is made to match, so only its shape is wrong
            with np.load(demo_folder() / record) as z:
                arrays = {k: z[k] for k in z.files}
            stages(arrays)
            buf = io.BytesIO()
            np.savez(buf, **arrays)
            (tmp / record).write_bytes(buf.getvalue())
            data["stages"]["record"]["sha256"] = hashlib.sha256(buf.getvalue()).hexdigest()
        mutate(data)
        (tmp / "plan.json").write_text(json.dumps(data))
        return ["report", str(tmp / "plan.json"), "--out", str(tmp / "out")]

    return build


def _intact(*names: str, absent: tuple[str, ...] = ()) -> Callable[[Path], None]:
    """Every name is still there (and every ``absent`` name is not)."""

    def check(tmp: Path) -> None:
        for n in names:
            assert (tmp / n).exists() or (tmp / n).is_symlink(), f"{n} is gone"
        for n in absent:
            assert not (tmp / n).exists(), f"{n} was written"

    return check


# --- the original rows ------------------------------------------------------------------------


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


def screws_missing(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, out=tmp / "out", screws=tmp / "none.yaml")


def screw_far_away(tmp: Path) -> list[str]:
    text = "screws:\n  - {id: near, position: [0, 0, 64]}\n  - {id: far, position: [5000, 0, 64]}\n"
    return _plan(CASING_MESH, "--mass", "1.19", out=tmp / "out", screws=_screws(tmp / "s.yaml", text))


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


# --- ownership: never delete what vacfix did not write -----------------------------------------


def inputs_folder(tmp: Path) -> list[str]:
    work = tmp / "work"
    work.mkdir()
    _box(work / "part.stl")
    _screws(work / "s.yaml", BOX_SCREWS)
    (work / "notes.txt").write_text("mine")
    (work / "photos").mkdir()
    (work / "photos" / "a.jpg").write_bytes(b"jpg")
    (work / ".hidden").write_text("x")
    return ["plan", str(work / "part.stl"), "--screws", str(work / "s.yaml"), "--out", str(work), "--force", *QUICK]


def _user_added(name: str, folder: bool = False, *extra: str) -> Callable[[Path], list[str]]:
    def build(tmp: Path) -> list[str]:
        out = _copy_demo(tmp, "out")
        if folder:
            (out / name).mkdir()
            (out / name / "IMG_1.jpg").write_bytes(b"jpg")
        else:
            (out / name).write_text("mine")
        return _plan(CASING_MESH, *extra, out=out)

    return build


def unmarked_vacfix_names(tmp: Path) -> list[str]:
    out = tmp / "out"
    out.mkdir()
    (out / "plan.json").write_text("{}")
    (out / "table1.csv").write_text("screw\n")
    return _plan(CASING_MESH, out=out)


def marker_and_invoice(tmp: Path) -> list[str]:
    # What `vacfix report Downloads/plan.json --force` used to leave: a stamped marker beside the user's files.
    dl = tmp / "Downloads"
    dl.mkdir()
    (dl / ".vacfix-output").write_text("written by vacfix\n")
    (dl / "plan.json").write_text("{}")
    (dl / "invoice.pdf").write_bytes(b"%PDF-1.4")
    return _plan(CASING_MESH, out=dl)


def report_copied_plan(tmp: Path) -> list[str]:
    dl = tmp / "Downloads"
    dl.mkdir()
    shutil.copy2(demo_folder() / "plan.json", dl / "plan.json")
    shutil.copy2(demo_folder() / "stages.npz", dl / "stages.npz")
    (dl / "invoice.pdf").write_bytes(b"%PDF-1.4")
    (dl / "holiday").mkdir()
    (dl / "holiday" / "a.jpg").write_bytes(b"jpg")
    return ["report", str(dl / "plan.json"), "--force"]


def report_keeps_subfolders(tmp: Path) -> list[str]:
    demo = _copy_demo(tmp)
    (demo / "photos").mkdir()
    (demo / "photos" / "rig.jpg").write_bytes(b"jpg")
    (demo / "frames_screw0").mkdir()
    (demo / "frames_screw0" / "frame_000.png").write_bytes(b"png")
    return ["report", str(demo), "--quiet"]


def home_out(tmp: Path) -> list[str]:
    (tmp / "home").mkdir()
    (tmp / "home" / "thesis.tex").write_text("x")
    return _plan(CASING_MESH, "--force", out=tmp / "home")


def out_is_file(tmp: Path) -> list[str]:
    (tmp / "out").write_text("x")
    return _plan(CASING_MESH, out=tmp / "out")


def dangling_link(tmp: Path) -> list[str]:
    (tmp / "out").symlink_to(tmp / "nowhere")
    return _plan(CASING_MESH, out=tmp / "out")


@contextlib.contextmanager
def _held_lock(tmp: Path) -> Iterator[None]:
    import fcntl

    fd = os.open(tmp / ".out.vacfix-lock", os.O_RDWR | os.O_CREAT, 0o644)
    os.write(fd, b"4242\n")
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        yield
    finally:
        os.close(fd)
        os.unlink(tmp / ".out.vacfix-lock")


# --- hangs ---------------------------------------------------------------------------------------


def fifo_mesh(tmp: Path) -> list[str]:
    return _plan(_fifo(tmp / "pipe.stl"), out=tmp / "out")


def zero_mesh(tmp: Path) -> list[str]:
    return _plan(_zero(tmp / "zero.stl"), out=tmp / "out")


def fifo_screws(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, out=tmp / "out", screws=_fifo(tmp / "s.yaml"))


def zero_screws(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, out=tmp / "out", screws=_zero(tmp / "s.yaml"))


def fifo_cup(tmp: Path) -> list[str]:
    return _plan(CASING_MESH, "--cup", str(_fifo(tmp / "cup.yaml")), out=tmp / "out")


def fifo_plan(tmp: Path) -> list[str]:
    return ["report", str(_fifo(tmp / "plan.json")), "--out", str(tmp / "out")]


def many_screws_file(tmp: Path) -> list[str]:
    lines = "".join(f"  - {{id: s{k}, position: [{k % 100}, {k // 100 % 100}, 60]}}\n" for k in range(600_000))
    return _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / "s.yaml", "screws:\n" + lines))


def thousand_and_one(tmp: Path) -> list[str]:
    data = {"screws": [{"id": str(k), "position": [k % 50, k // 50, 60]} for k in range(1001)]}
    return _plan(CASING_MESH, out=tmp / "out", screws=_screws(tmp / "s.json", json.dumps(data)))


# --- files vacfix reads -----------------------------------------------------------------------


def csv_bom(tmp: Path) -> list[str]:
    return _cand(tmp, screws="\ufeffid,x,y,z\na,0,0,15\nb,10,5,15\n", name="s.csv")


def csv_semicolons(tmp: Path) -> list[str]:
    return _cand(tmp, screws="id;x;y;z;torque\na;0,5;0;15;0\nb;10;5,25;15;2,5\n", name="s.csv")


def binary_screws(tmp: Path) -> list[str]:
    (tmp / "s.yaml").write_bytes(b"\x89\xff\x00\x01screws")
    return _plan(CASING_MESH, out=tmp / "out", screws=tmp / "s.yaml")


def screws_folder(tmp: Path) -> list[str]:
    (tmp / "s.yaml").mkdir()
    return _plan(CASING_MESH, out=tmp / "out", screws=tmp / "s.yaml")


def gzip_stl(tmp: Path) -> list[str]:
    (tmp / "part.stl").write_bytes(gzip.compress(CASING_MESH.read_bytes()))
    return _plan(tmp / "part.stl", out=tmp / "out")


def bad_winding(tmp: Path) -> list[str]:
    box = trimesh.creation.box(extents=(100.0, 60.0, 30.0))
    faces = box.faces.copy()
    faces[0] = faces[0][::-1]
    trimesh.Trimesh(box.vertices, faces, process=False).export(tmp / "wound.stl")
    return _plan(tmp / "wound.stl", out=tmp / "out", screws=_screws(tmp / "s.yaml", BOX_SCREWS))


# --- commands on a plan ---------------------------------------------------------------------------


def _on_demo(*args: str) -> Callable[[Path], list[str]]:
    def build(tmp: Path) -> list[str]:
        demo = _copy_demo(tmp)
        return [args[0], str(demo), *[a.replace("{tmp}", str(tmp)) for a in args[1:]]]

    return build


def plan_folder_without_plan(tmp: Path) -> list[str]:
    (tmp / "empty").mkdir()
    return ["report", str(tmp / "empty")]


def scene_exists(tmp: Path) -> list[str]:
    dl = tmp / "Downloads"
    dl.mkdir()
    shutil.copy2(demo_folder() / "plan.json", dl / "plan.json")
    shutil.copy2(demo_folder() / "stages.npz", dl / "stages.npz")
    (dl / "scene.xml").write_text("<mine/>")
    return ["export-mjcf", str(dl / "plan.json")]


def _del(*keys: str) -> Callable[[dict], None]:
    def mutate(d: dict) -> None:
        for k in keys[:-1]:
            d = d[k]
        del d[keys[-1]]

    return mutate


def _set(value: object, *keys: str) -> Callable[[dict], None]:
    def mutate(d: dict) -> None:
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value

    return mutate


def _short_record(arrays: dict) -> None:
    arrays["points"] = arrays["points"][:-5]


def _nothing(d: dict) -> None:
    pass


def plan_without_stages(tmp: Path) -> list[str]:
    argv = _damaged(_nothing)(tmp)
    (tmp / "stages.npz").unlink()
    return argv

ROWS: list[Row] = [
    # the mesh file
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
    Row("a named pipe (FIFO) as the mesh", fifo_mesh, (2,), r"is a named pipe \(FIFO\), not a regular file", "refuses before opening it (no hang); exit 2", hang=True),
    Row("a symbolic link to /dev/zero as the mesh", zero_mesh, (2,), r"character device", "refuses before reading (no memory blow-up); exit 2", hang=True),
    Row("a gzip-compressed .stl", gzip_stl, (2,), r"gzip|compressed", "says the file is gzip-compressed and to decompress it; exit 2"),
    Row("inconsistent winding (one face flipped)", bad_winding, (2,), r"wind|orient", "says the faces are inconsistently wound, not 'not watertight'; exit 2"),
    # part options
    Row("more rays than the cap", _flags("--max-rays", "1000"), (2,), r"--max-rays", "says how many rays it would need and names --grid / --max-rays; exit 2"),
    Row("mass <= 0", _flags("--mass", "-1"), (2,), r"argument --mass: must be above 0 kg", "names --mass and asks for a positive mass in kg; exit 2"),
    Row("--mass nan", _flags("--mass", "nan"), (2,), r"argument --mass: must be a finite number", "names --mass; exit 2"),
    Row("--mass 60 (implausible: warned)", lambda tmp: _cand(tmp, "--mass", "60"), (0,), r"warning: --mass is 60 kg, which is implausible",
        "plans, with a warning asking whether the mass is in kg; exit 0"),
    Row("--density 0", _flags("--density", "0"), (2,), r"argument --density: must be above 0", "names --density; exit 2"),
    Row("--density nan under PYTHONIOENCODING=ascii", _flags("--density", "nan"), (2,), r"argument --density: must be a finite number g/cm\\xb3",
        "the message's non-ASCII characters are escaped, not a crash; exit 2", env={"PYTHONIOENCODING": "ascii"}, subprocess=True),
    Row("COM outside the mesh bounds", _flags("--com", "150,0,30"), (0, 1), r"outside the part's bounding box", "plans, with a warning about --com; exit 0 or 1"),
    Row("--com -10,0,0 (a negative first value)", lambda tmp: _cand(tmp, "--com", "-10,0,0", "--mass", "1"), (0,), r"",
        "read as three numbers, not as an option; exit 0"),
    Row("--com nan,0,0", _flags("--com", "nan,0,0"), (2,), r"argument --com: must be 3 finite numbers", "names --com; exit 2"),
    Row("--com with two numbers", _flags("--com", "1,2"), (2,), r"argument --com: must be 3 comma-separated numbers", "names --com; exit 2"),
    Row("--transform with 15 numbers", _flags("--transform", ",".join(["1"] * 15)), (2,), r"argument --transform: must be 16", "names --transform; exit 2"),
    Row("--up Q", _flags("--up", "Q"), (2,), r"argument --up: must be one of \+X -X", "lists the axes; exit 2"),
    # pipeline and plan options
    Row("--grid 0", _flags("--grid", "0"), (2,), r"argument --grid: must be above 0 mm", "names --grid (not grid_mm) and the fix; exit 2"),
    Row("--grid nan", _flags("--grid", "nan"), (2,), r"argument --grid: must be a finite number", "names --grid; exit 2"),
    Row("--grid 0.05 (more memory than the machine has)", _flags("--grid", "0.05"), (2,), r"--grid 0.05 mm over this part gives about [\d,]+ surface points.*use --grid",
        "estimates the points and memory from the mesh before any ray is cast, names a coarser --grid; exit 2", hang=True),
    Row("--k 2", _flags("--k", "2"), (2,), r"argument --k: must be at least 3", "names --k; exit 2"),
    Row("--theta 100", _flags("--theta", "100"), (2,), r"argument --theta: must be at most 90", "names --theta; exit 2"),
    Row("--seal-rays 1e7", _flags("--seal-rays", "1e7"), (2,), r"argument --seal-rays: must be at most 10,000", "refuses before any work; exit 2", hang=True),
    Row("--seal-ratio 1.5", _flags("--seal-ratio", "1.5"), (2,), r"argument --seal-ratio: must be at most 1", "names --seal-ratio; exit 2"),
    Row("--delta -1", _flags("--delta", "-1"), (2,), r"argument --delta: must be above 0", "names --delta; exit 2"),
    Row("--press 1e12", _flags("--press", "1e12"), (2,), r"argument --press: must be at most 100,000 N", "refuses before any work (no sweep of 2e12 points); exit 2", hang=True),
    Row("--press -1", _flags("--press", "-1"), (2,), r"argument --press: must be at least 0 N", "names --press; exit 2"),
    Row("--sweep-step 1e-7", _flags("--sweep-step", "1e-7"), (2,), r"--sweep-step 1e-07 N steps makes 180,000,001 points.*use --sweep-step",
        "counts the sweep points up front and names a step; exit 2", hang=True),
    Row("--mu 1e308", _flags("--mu", "1e308"), (2,), r"argument --mu: must be at most 10", "refuses before any work (no overflow at the end); exit 2"),
    Row("--table-z nan", _flags("--table-z", "nan"), (2,), r"argument --table-z: must be a finite number", "names --table-z; exit 2"),
    Row("--table-z inf", _flags("--table-z", "inf"), (2,), r"argument --table-z: must be a finite number", "names --table-z; exit 2"),
    Row("--footprint inf", _flags("--footprint", "inf"), (2,), r"argument --footprint: must be a finite number", "names --footprint; exit 2"),
    Row("contradictory options (--nmin > --nmax)", _flags("--nmin", "3", "--nmax", "2"), (2,), r"--nmin 3 is more than --nmax 2", "names both flags; exit 2"),
    Row("--nmax 5", _flags("--nmax", "5"), (2,), r"argument --nmax: must be at most 4", "names --nmax; exit 2"),
    Row("--search-budget 0", _flags("--search-budget", "0"), (2,), r"argument --search-budget: must be at least 1", "refuses (it used to loop for ever); exit 2", hang=True),
    Row("--search-budget -5", _flags("--search-budget", "-5"), (2,), r"argument --search-budget: must be at least 1", "refuses (it used to loop for ever); exit 2", hang=True),
    Row("--time-limit -1", _flags("--time-limit", "-1"), (2,), r"argument --time-limit: must be at least 0 s", "names --time-limit; exit 2"),
    Row("--time-limit nan", _flags("--time-limit", "nan"), (2,), r"argument --time-limit: must be a finite number", "names --time-limit; exit 2"),
    Row("--profile bogus", _flags("--profile", "bogus"), (2,), r"argument --profile: invalid choice", "lists default and paper; exit 2"),
    Row("a misspelt option (--presss)", _flags("--presss", "5"), (2,), r"unknown option or extra argument '--presss' \(did you mean '--press'\?\)", "suggests the nearest option; exit 2"),
    # the screw file
    Row("screw file missing", screws_missing, (2,), r"not found.*--screws", "names the file and --screws; exit 2"),
    Row("screw file: a folder", screws_folder, (2,), r"is a folder: --screws takes a screw file", "names the folder; exit 2"),
    Row("screw file: empty", _screw_file(""), (2,), r"is empty", "says the file is empty; exit 2"),
    Row("screw file: not UTF-8", binary_screws, (2,), r"is not UTF-8 text", "says it is not a text file; exit 2"),
    Row("screw file: bad YAML", _screw_file("screws: [\n  - {id: a, position: [0, 0"), (2,), r"not valid YAML.*line", "names the file, the parse error and the line; exit 2"),
    Row("screw file: bad JSON", _screw_file('{"screws": [', "s.json"), (2,), r"not valid JSON.*line 1", "names the file, the parse error and the line; exit 2"),
    Row("screw file: a named pipe (FIFO)", fifo_screws, (2,), r"named pipe", "refuses before opening it (no hang); exit 2", hang=True),
    Row("screw file: a symbolic link to /dev/zero", zero_screws, (2,), r"character device", "refuses before reading; exit 2", hang=True),
    Row("screw file: 600,000 screws (21 MB)", many_screws_file, (2,), r"is 2\d\.\d MB; vacfix reads at most 1.0 MB", "refuses by the file's size before parsing; exit 2", hang=True),
    Row("screw file: 1,001 screws", thousand_and_one, (2,), r"holds 1,001 screws; vacfix plans at most 1,000", "says the limit and to split the file; exit 2", hang=True),
    Row("screw file: YAML alias bomb", _screw_file(BOMB + "screws: *i\n"), (2,), r"with every alias expanded, number more than 200,000",
        "refuses while scanning, before expanding anything (no 1.7 GB, no huge message); exit 2", hang=True),
    Row("screw file: recursive alias", _screw_file("screws: &s [*s]\n"), (2,), r"recursive alias", "refuses; exit 2", hang=True),
    Row("screw file: nested 100 deep", _screw_file("screws: " + "[" * 100 + "]" * 100 + "\n"), (2,), r"nested more than 32 deep", "refuses; exit 2"),
    Row("screw file: no 'screws' key (typo 'screwz')", _screw_file("screwz:\n  - {id: a, position: [0, 0, 64]}\n"), (2,), r"has no 'screws' list \(it has 'screwz': did you mean 'screws'\?\)", "suggests the key; exit 2"),
    Row("screw file: 'screws' not a list", _screw_file("screws: 5\n"), (2,), r"'screws' must be a non-empty list, got 5", "says what it got; exit 2"),
    Row("screw file: unknown top-level key", _screw_file("mass: 1.2\nscrews:\n  - {id: a, position: [0, 0, 64]}\n"), (2,), r"unknown key 'mass' \(did you mean 'mass_kg'\?\)", "suggests mass_kg; exit 2"),
    Row("screw file: typo 'axs:'", _screw_file("screws:\n  - {id: a, position: [0, 0, 64], axs: [1, 0, 0]}\n"), (2,), r"entry 0 \(id 'a'\): unknown key 'axs' \(did you mean 'axis'\?\)",
        "a horizontal screw is not planned as vertical: names the entry and suggests axis; exit 2"),
    Row("screw file: unknown key in JSON", _screw_file('{"screws": [{"id": "a", "position": [0, 0, 64], "torq": 5}]}', "s.json"), (2,), r"unknown key 'torq' \(did you mean 'torque'\?\)", "suggests torque; exit 2"),
    Row("screw file: duplicate ids", _screw_file("screws:\n  - {id: a, position: [0, 0, 64]}\n  - {id: a, position: [10, 0, 64]}\n"), (2,), r"entry 1.*duplicate id 'a'", "names the file, the entry and the id; exit 2"),
    Row("screw file: id with a line break", _screw_file('screws:\n  - {id: "a\\nb", position: [0, 0, 64]}\n'), (2,), r"line break", "asks for a one-line name; exit 2"),
    Row("screw file: id a list", _screw_file("screws:\n  - {id: [1], position: [0, 0, 64]}\n"), (2,), r"id must be text or a whole number", "names the entry; exit 2"),
    Row("screw file: NaN position", _screw_file("screws:\n  - {id: a, position: [.nan, 0, 64]}\n"), (2,), r"entry 0.*NaN", "names the file and the entry; exit 2"),
    Row("screw file: position true", _screw_file("screws:\n  - {id: a, position: [true, 0, 64]}\n"), (2,), r"position\[0\] must be a number.*a boolean", "booleans are not numbers; exit 2"),
    Row("screw file: position as text", _screw_file('screws:\n  - {id: a, position: ["1", 0, 64]}\n'), (2,), r"position\[0\] must be a number.*text", "text is not a number; exit 2"),
    Row("screw file: position 1e308", _screw_file("screws:\n  - {id: a, position: [1e308, 0, 64]}\n"), (2,), r"position\[0\] must be at most 1e\+06", "1e308 is read as a number (YAML 1.2) and refused as out of range; exit 2"),
    Row("screw file: 5e0 and 1.5e1 are numbers", lambda tmp: _cand(tmp, screws="screws:\n  - {id: a, position: [5e0, 1.5e1, 15]}\n"), (0,), r"",
        "exponent notation reads as numbers (YAML 1.2), not as text; exit 0"),
    Row("screw file: zero axis", _screw_file("screws:\n  - {id: a, position: [0, 0, 64], axis: [0, 0, 0]}\n"), (2,), r"zero vector", "names the entry and asks for a push direction; exit 2"),
    Row("screw file: torque .inf", _screw_file("screws:\n  - {id: a, position: [0, 0, 64], torque: .inf}\n"), (2,), r"torque must be finite", "names the entry; exit 2"),
    Row("screw file: mass_kg: true", _screw_file("mass_kg: true\nscrews:\n  - {id: a, position: [0, 0, 64]}\n"), (2,), r"mass_kg must be a number \(kg\), got True \(a boolean\)", "booleans are not a mass (it used to be 1 kg); exit 2"),
    Row("screw file: mass_kg: 1e9", _screw_file("mass_kg: 1e9\nscrews:\n  - {id: a, position: [0, 0, 64]}\n"), (2,), r"mass_kg must be at most 10000 kg", "refuses an absurd mass; exit 2"),
    Row("screw file: CSV with a byte-order mark", csv_bom, (0,), r"", "reads the header; exit 0"),
    Row("screw file: CSV with ';' and decimal commas", csv_semicolons, (0,), r"", "detects the separator; exit 0"),
    Row("screw file: CSV without a header row", lambda tmp: _cand(tmp, screws="a,0,0,15\nb,10,5,15\n", name="s.csv"), (2,), r"the first row 'a,0,0,15' is data, not a header",
        "shows the first row and asks for the header; exit 2"),
    Row("screw file: CSV with a misspelt column", lambda tmp: _cand(tmp, screws="id,x,y,z,axs\na,0,0,15,1\n", name="s.csv"), (2,), r"unknown column 'axs' \(did you mean 'ax'\?\)",
        "suggests the column; exit 2"),
    Row("a screw far outside the part", screw_far_away, (0, 1), r"far outside the part", "plans, with a warning naming the screw; exit 0 or 1"),
    # the cup
    Row("unknown cup model", _flags("--cup", "sgb99"), (2,), r"unknown cup model 'sgb99'.*sgb10", "lists the valid names; exit 2"),
    Row("cup file missing", _flags("--cup", "nocup.yaml"), (2,), r"cup file 'nocup.yaml' not found: check the path given to --cup", "names the file and --cup; exit 2"),
    Row("cup file: cups: 5", _cup_file("cups: 5\n"), (2,), r"'cups' must be a non-empty list of mappings, got 5", "says what it got; exit 2"),
    Row("cup file: cups: {a: 1}", _cup_file("cups: {a: 1}\n"), (2,), r"'cups' must be a non-empty list of mappings", "says what it got; exit 2"),
    Row("cup file: unknown key", _cup_file("name: x\nradius_mm: 8\nf_max: 5\n"), (2,), r"unknown key 'f_max' \(did you mean 'f_max_n'\?\)", "suggests the key; exit 2"),
    Row("cup file: radius_mm: true", _cup_file("name: x\nradius_mm: true\nf_max_n: 5\n"), (2,), r"radius_mm must be a number.*boolean", "booleans are not numbers; exit 2"),
    Row("cup file: negative f_max_n", _cup_file("name: x\nradius_mm: 8\nf_max_n: -5\n"), (2,), r"f_max_n must be > 0", "names the field; exit 2"),
    Row("cup file: YAML alias bomb", _cup_file(BOMB + "name: *i\n"), (2,), r"alias", "refuses while scanning; exit 2", hang=True),
    Row("cup file: a named pipe (FIFO)", fifo_cup, (2,), r"named pipe", "refuses before opening it; exit 2", hang=True),
    # the output folder
    Row("unwritable output folder", unwritable_out, (2,), r"cannot create the output folder", "names the folder; exit 2"),
    Row("output path is a file", out_is_file, (2,), r"exists and is a file", "asks for a folder name; exit 2"),
    Row("--out a symbolic link to nowhere", dangling_link, (2,), r"is a symbolic link to '.*nowhere', which does not exist", "names the link's target; exit 2"),
    Row("output folder holding someone else's files", foreign_out, (2,), r"was not written by vacfix: it holds 'notes.txt'.*--force does not change this",
        "refuses, naming the file; the files are untouched; exit 2", after=_intact("out/notes.txt")),
    Row("--out the inputs' folder, with --force", inputs_folder, (2,), r"holds the input file '.*part.stl'",
        "refuses before any work: the mesh, screws, notes, photos/ and hidden files stay; exit 2",
        after=_intact("work/part.stl", "work/s.yaml", "work/notes.txt", "work/photos/a.jpg", "work/.hidden")),
    Row("--out . (the working directory), with --force", _to(".", "--force"), (2,), r"--out '\.' is the working directory", "refuses; exit 2"),
    Row("--out sub/.. (the working directory), with --force", _to("sub/..", "--force"), (2,), r"--out 'sub/\.\.' is the working directory", "refuses before any work; exit 2"),
    Row("--out .. (above the working directory), with --force", _to("..", "--force"), (2,), r"is a folder above the working directory", "refuses; exit 2"),
    Row("--out /, with --force", _to("/", "--force"), (2,), r"--out '/' is the root folder", "refuses before any work; exit 2"),
    Row("--out the home folder, with --force", home_out, (2,), r"is your home folder", "refuses; exit 2", env={"HOME": "{tmp}/home"}, after=_intact("home/thesis.tex")),
    Row("a vacfix folder with a user file added", _user_added("notes.txt"), (2,), r"holds 'notes.txt', which vacfix did not write", "refuses, naming the file (it used to be deleted); exit 2", after=_intact("out/notes.txt", "out/plan.json")),
    Row("a vacfix folder with a user subfolder added", _user_added("photos", True), (2,), r"holds 'photos/', which vacfix did not write", "refuses, naming the folder; exit 2", after=_intact("out/photos/IMG_1.jpg")),
    Row("a vacfix folder with a hidden file added, with --force", _user_added(".hidden", False, "--force"), (2,), r"holds '.hidden'.*--force does not change this", "refuses, --force or not; exit 2", after=_intact("out/.hidden")),
    Row("a folder without the marker holding only vacfix's file names", unmarked_vacfix_names, (2,), r"has no vacfix marker.*pass --force", "asks for --force; exit 2", after=_intact("out/plan.json", "out/table1.csv")),
    Row("a stamped marker beside the user's invoice", marker_and_invoice, (2,), r"holds 'invoice.pdf', which vacfix did not write", "refuses: invoice.pdf stays; exit 2", after=_intact("Downloads/invoice.pdf")),
    Row("another run holds the output folder's lock", _flags(), (2,), r"another vacfix run \(process 4242\) is writing", "refuses at once, naming the other run; exit 2", around=_held_lock),
    Row("disk full while writing (a file size limit)", lambda tmp: _cand(tmp), (2,), r"cannot write '.*out/candidates.json': the file is too large.*nothing was replaced",
        "one line with the path and the reason; no temporary folder left; exit 2", subprocess=True, fsize=20_000),
    # commands on a plan
    Row("plan.json of another schema version", other_schema, (2,), r"schema version 99", "says which version it reads; exit 2"),
    Row("a JSON file that is not a plan", not_a_plan, (2,), r"not a vacfix plan", "says so; exit 2"),
    Row("report: a folder without plan.json", plan_folder_without_plan, (2,), r"holds no plan.json", "says so; exit 2"),
    Row("report: plan.json is a named pipe", fifo_plan, (2,), r"named pipe", "refuses before opening it; exit 2", hang=True),
    Row("report: plan.json without inputs.mesh", _damaged(_del("inputs", "mesh")), (2,), r"inputs\.mesh", "names the missing field; exit 2"),
    Row("report: plan.json without the mesh's sha256", _damaged(_del("inputs", "mesh", "sha256")), (2,), r"sha256", "names the missing field; exit 2"),
    Row("report: plan.json whose inputs is a list", _damaged(_set([], "inputs")), (2,), r"inputs", "names the field; exit 2"),
    Row("report: plan.json with a 2x2 transform", _damaged(_set([[1, 0], [0, 1]], "inputs", "mesh", "transform")), (2,), r"transform", "names the field; exit 2"),
    Row("report: plan.json with a null configuration", _damaged(_set(None, "inputs", "config")), (2,), r"config", "names the field; exit 2"),
    Row("report: plan.json with a short stage record", _damaged(_nothing, _short_record), (2,), r"points has \d+ rows for \d+ points", "names the column whose length is off; exit 2"),
    Row("report: plan.json with screws: []", _damaged(_set([], "inputs", "screws")), (2,), r"screws", "names the field; exit 2"),
    Row("report: plan.json without its stages.npz", plan_without_stages, (2,), r"stage record '.*stages.npz' is missing",
        "says the stage record is missing and to keep it beside plan.json; exit 2"),
    Row("report DIR keeps the folder's other entries", report_keeps_subfolders, (0,), r"",
        "redraws the report into the plan's folder and keeps photos/ and frames_screw0/; exit 0",
        after=_intact("demo/photos/rig.jpg", "demo/frames_screw0/frame_000.png", "demo/report.html")),
    Row("report Downloads/plan.json --force (a plan copied out of its folder)", report_copied_plan, (2,), r"was not written by vacfix.*pass --out NEW_FOLDER",
        "adds nothing to a folder vacfix did not write, stamps no marker; exit 2",
        after=_intact("Downloads/invoice.pdf", "Downloads/holiday/a.jpg", absent=("Downloads/.vacfix-output", "Downloads/report.html"))),
    Row("export-mjcf --n 7", _on_demo("export-mjcf", "--n", "7"), (2,), r"argument --n: must be at most 4", "names --n; exit 2"),
    Row("export-mjcf --n 4 (not in the plan)", _on_demo("export-mjcf", "--n", "4"), (2,), r"--n 4: this plan has no 4-module configuration; it has 2", "lists the plan's configurations; exit 2"),
    Row("export-mjcf --out nodir/x.xml", _on_demo("export-mjcf", "--out", "{tmp}/nodir/x.xml"), (2,), r"the folder '.*nodir' does not exist", "names the folder; exit 2"),
    Row("export-mjcf beside a plan.json vacfix did not write", scene_exists, (2,), r"already holds scene.xml: pass --force", "does not overwrite the user's scene.xml; exit 2", after=_intact("Downloads/scene.xml")),
    Row("simulate --experiments --cycles -1", _on_demo("simulate", "--experiments", "--cycles", "-1"), (2,), r"argument --cycles: must be at least 1", "names --cycles; exit 2"),
    Row("simulate --tol-mm -1", _on_demo("simulate", "--tol-mm", "-1"), (2,), r"argument --tol-mm: must be above 0 mm", "names --tol-mm; exit 2"),
    Row("simulate --screw with a typo", _on_demo("simulate", "--screw", "10"), (2,), r"--screw '10' is not a screw of this plan \(did you mean '1'\?\)", "suggests the nearest id (it used to write an empty result); exit 2"),
]


def run_row(row: Row, argv: list[str], tmp: Path, monkeypatch: object | None = None) -> tuple[int, str, float]:
    """Run a built row in ``tmp``: (exit code, stderr, seconds). In-process rows need pytest's monkeypatch
    (or None: then the working directory and environment are set and restored here)."""
    import subprocess
    import sys
    import time

    env = {k: v.replace("{tmp}", str(tmp)) for k, v in row.env.items()}
    t0 = time.perf_counter()
    if row.subprocess or row.hang:
        def limits() -> None:
            if row.fsize is not None:
                import resource

                resource.setrlimit(resource.RLIMIT_FSIZE, (row.fsize, resource.RLIM_INFINITY))

        proc = subprocess.run([sys.executable, "-m", "vacfix", *argv], cwd=tmp, env=dict(os.environ, **env),
                              capture_output=True, text=True, timeout=HANG_TIMEOUT_S, preexec_fn=limits)
        return proc.returncode, proc.stderr, time.perf_counter() - t0
    from vacfix.cli.main import main

    err = io.StringIO()
    with contextlib.ExitStack() as stack:
        if monkeypatch is not None:
            monkeypatch.chdir(tmp)  # type: ignore[attr-defined]
            for k, v in env.items():
                monkeypatch.setenv(k, v)  # type: ignore[attr-defined]
        else:
            stack.enter_context(_cwd_env(tmp, env))
        if row.around is not None:
            stack.enter_context(row.around(tmp))
        stack.enter_context(contextlib.redirect_stderr(err))
        stack.enter_context(contextlib.redirect_stdout(io.StringIO()))
        code = main(argv)
    return code, err.getvalue(), time.perf_counter() - t0


@contextlib.contextmanager
def _cwd_env(tmp: Path, env: dict[str, str]) -> Iterator[None]:
    old_cwd, old_env = os.getcwd(), {k: os.environ.get(k) for k in env}
    os.chdir(tmp)
    os.environ.update(env)
    try:
        yield
    finally:
        os.chdir(old_cwd)
        for k, v in old_env.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
