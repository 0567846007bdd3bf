"""Load a part's mesh, bring it into the resting pose, and find its mass and COM.

The posed frame is the world frame: millimetres, +Z up, gravity along -Z.
Posing applies, in order: the unit scale (``units``), the fixed rotation that
turns the file's ``up`` axis into +Z (the convention of
``shared/meshes/cases.yaml``), then an optional 4x4 ``transform`` given in the
posed millimetre frame.

Reading. Only a regular file is opened (a pipe, a device or a link to one is
refused after ``os.stat``, before anything could block), at most
``max_mesh_bytes()`` of it (``VACFIX_MAX_MESH_MB``, default 1024). Compressed
files, images and truncated binary STLs get a message saying what they are.
Binary STL is read straight into arrays; every other format through trimesh.

What loading does to the mesh, and nothing more:

- merges vertices whose coordinates agree after rounding to 1e-8 file units
  (trimesh's ``tol.merge``), keeping the first occurrence's coordinates and
  numbering the merged vertices in order of first occurrence (exactly what
  ``trimesh.Trimesh(process=True)`` does), and drops vertices no face uses;
- drops faces of zero area (below 1e-12 of the largest side squared) from the
  mesh the pipeline uses, and reports how many. Watertightness, winding and
  the mass properties are judged on the mesh with them (slivers are part of
  a closed surface's topology);
- flips every face when a closed, consistently wound mesh has negative volume
  (it was inside out).

It does not remove duplicate faces, repair winding or holes, split bodies or
reorder faces: the faces keep the file's order, so a face index means the same
in the file, the mesh and the stage record.
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
import stat
import warnings as _warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.errors import ConfigError, MeshError

log = logging.getLogger(__name__)

UNIT_SCALE = {"mm": 1.0, "m": 1000.0, "in": 25.4, "cm": 10.0}
"""Scale from a file's unit to millimetres."""

# Rows map file coordinates to posed ones: posed = R @ file.
UP_ROTATIONS: dict[str, NDArray[np.float64]] = {
    "+Z": np.eye(3),
    "-Z": np.diag([1.0, -1.0, -1.0]),
    "+Y": np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]),
    "-Y": np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]),
    "+X": np.array([[0, 0, -1.0], [0, 1.0, 0], [1.0, 0, 0]]),
    "-X": np.array([[0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]]),
}

DEFAULT_DENSITY_G_CM3 = 1.05
"""ABS, used when the mass comes from a watertight mesh's volume."""


@dataclass(frozen=True)
class PosedMesh:
    """A mesh in the posed frame with the part's mass properties."""

    mesh: trimesh.Trimesh
    """The posed triangle mesh, mm, +Z up."""
    source: str
    """Where it came from (file path, or a description for in-memory meshes)."""
    sha256: str
    """SHA-256 of the source file's bytes ('' for in-memory meshes)."""
    mass_kg: float
    """Mass of the part (kg)."""
    com: NDArray[np.float64]
    """(3,) centre of mass, mm, posed frame."""
    mass_source: Literal["given", "volume"]
    """Whether the mass was given or computed from volume x density."""
    com_source: Literal["given", "volume", "surface"]
    """Given, volume centroid (watertight), or area-weighted surface centroid."""
    watertight: bool
    """Whether the posed mesh is a closed, consistently wound volume."""
    units: str = "mm"
    """Unit of the source file."""
    up: str = "+Z"
    """Axis of the source file that points up."""
    transform: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    """(4, 4) file -> posed frame, including scale and up rotation."""
    n_degenerate_dropped: int = 0
    """Faces of zero area removed on load."""
    warnings: tuple[str, ...] = ()
    """Things the user should know (units, COM guesses, ...)."""

    def __post_init__(self) -> None:
        if self.com.shape != (3,) or not np.all(np.isfinite(self.com)):
            raise MeshError(f"{self.source}: centre of mass must be three finite numbers")
        if not (np.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ConfigError(f"mass must be a positive number of kg, got {self.mass_kg}")

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) min and max corner of the posed mesh (mm)."""
        return np.asarray(self.mesh.bounds, dtype=np.float64)


def pose_matrix(units: str = "mm", up: str = "+Z", transform: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """The 4x4 matrix from file coordinates to the posed millimetre frame."""
    if units not in UNIT_SCALE:
        raise ConfigError(f"unknown units {units!r}: use one of {', '.join(UNIT_SCALE)}")
    key = up.upper()
    if not key.startswith(("+", "-")):
        key = "+" + key
    if key not in UP_ROTATIONS:
        raise ConfigError(f"unknown up axis {up!r}: use one of {', '.join(UP_ROTATIONS)}")
    m = np.eye(4)
    m[:3, :3] = UP_ROTATIONS[key] * UNIT_SCALE[units]
    if transform is not None:
        t = np.asarray(transform, dtype=np.float64)
        if t.shape != (4, 4) or not np.all(np.isfinite(t)):
            raise ConfigError("--transform must be 16 finite numbers (a 4x4 matrix, row-major)")
        if abs(np.linalg.det(t[:3, :3])) < 1e-12:
            raise ConfigError("--transform is singular: its 3x3 part must be invertible")
        m = t @ m
    return m


MAX_MESH_MB = 1024
"""Default largest mesh file read, in MiB (a binary STL of ~21 million triangles)."""

_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attributes", "<u2")])
"""One triangle of a binary STL (50 bytes) after the 84-byte header."""

_NOT_MESHES = (
    (b"\x1f\x8b", "is gzip-compressed", "gunzip it first"),
    (b"BZh", "is bzip2-compressed", "bunzip2 it first"),
    (b"\xfd7zXZ\x00", "is xz-compressed", "unxz it first"),
    (b"\x28\xb5\x2f\xfd", "is zstd-compressed", "unzstd it first"),
    (b"PK\x03\x04", "is a ZIP archive, not a mesh", "extract the part's STL/OBJ/PLY/OFF/GLB file from it"),
    (b"\x89PNG", "is a PNG image, not a mesh", "give the part's STL/OBJ/PLY/OFF/GLB file"),
    (b"\xff\xd8\xff", "is a JPEG image, not a mesh", "give the part's STL/OBJ/PLY/OFF/GLB file"),
    (b"%PDF", "is a PDF document, not a mesh", "give the part's STL/OBJ/PLY/OFF/GLB file"),
)
"""Leading bytes of files people give by mistake: (magic, what it is, the fix)."""


def max_mesh_bytes() -> int:
    """The largest mesh file read, in bytes: ``VACFIX_MAX_MESH_MB`` (MiB) or ``MAX_MESH_MB``."""
    text = os.environ.get("VACFIX_MAX_MESH_MB", "").strip()
    if not text:
        return MAX_MESH_MB << 20
    try:
        mb = float(text)
    except ValueError:
        raise ConfigError(f"VACFIX_MAX_MESH_MB={text!r} is not a number: give the limit in MiB, e.g. 2048") from None
    if not (np.isfinite(mb) and mb > 0):
        raise ConfigError(f"VACFIX_MAX_MESH_MB={text!r} must be a positive number of MiB, e.g. 2048")
    return int(mb * (1 << 20))


def _file_kind(mode: int) -> str:
    """What a non-regular, non-folder file is, for messages."""
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _megabytes(n: int) -> str:
    return f"{n / (1 << 20):,.1f} MB"


def _read_bytes(p: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, or a MeshError saying why not.

    The path is checked with ``os.stat`` before it is opened, and the open
    descriptor again (non-blocking), so a pipe or device never blocks a read.
    """
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise MeshError(f"mesh file '{p}' is a link to '{os.readlink(p)}', which does not exist: check the path") from None
        raise MeshError(f"mesh file '{p}' not found: check the path") from None
    except OSError as exc:
        raise MeshError(f"cannot read mesh file '{p}': {exc.strerror}: check the path and its permissions") from None
    if stat.S_ISDIR(st.st_mode):
        raise MeshError(f"'{p}' is a folder, not a mesh file: give the path of an STL/OBJ/PLY/OFF/GLB file")
    via = f" (through the link to '{os.path.realpath(p)}')" if os.path.islink(p) else ""
    if not stat.S_ISREG(st.st_mode):
        raise MeshError(
            f"mesh file '{p}' is {_file_kind(st.st_mode)}{via}, not a regular file: "
            "give the path of the STL/OBJ/PLY/OFF/GLB file itself"
        )
    too_big = (
        f"mesh file '{p}' is over the {_megabytes(limit)} vacfix reads: simplify the mesh "
        "(a million triangles is plenty for a 1 mm grid) or raise the limit with VACFIX_MAX_MESH_MB"
    )
    if st.st_size > limit:
        raise MeshError(too_big.replace("is over", f"is {_megabytes(st.st_size)}, over", 1))
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(p, flags)
    except OSError as exc:
        raise MeshError(f"cannot read mesh file '{p}': {exc.strerror}: check its permissions") from None
    with os.fdopen(fd, "rb") as fh:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):  # swapped for something else since the stat
            raise MeshError(f"mesh file '{p}' is {_file_kind(mode)}, not a regular file: give the path of the mesh file itself")
        try:
            data = fh.read(limit + 1)
        except OSError as exc:
            raise MeshError(f"cannot read mesh file '{p}': {exc.strerror}: copy it to a local disk and try again") from None
    if len(data) > limit:
        raise MeshError(too_big)
    return data


def _binary_stl(data: bytes) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """Vertices (3n, 3) and faces (n, 3) of a binary STL, or None when the bytes are not one.

    A file is binary when its size is exactly what its header's triangle count
    says (also when the header starts with "solid", as some exporters write).
    """
    if len(data) < 84:
        return None
    n = int.from_bytes(data[80:84], "little")
    if len(data) != 84 + 50 * n:
        return None
    blob = np.frombuffer(data, dtype=_STL_RECORD, count=n, offset=84)
    vertices = blob["vertices"].reshape(-1, 3).astype(np.float64)
    return vertices, np.arange(3 * n, dtype=np.int64).reshape(-1, 3)


def _read_mesh(path: str | Path, max_bytes: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.int64], str]:
    """Vertices, faces and the SHA-256 of a mesh file, unprocessed (see :func:`read_mesh_file`)."""
    p = Path(path)
    data = _read_bytes(p, max_mesh_bytes() if max_bytes is None else max_bytes)
    digest = hashlib.sha256(data).hexdigest()
    if not data[:4096].strip() and not data.strip():  # look past the first 4 KB only when it is blank
        raise MeshError(f"mesh file '{p}' is empty: export the part again from CAD")
    ext = p.suffix.lower().lstrip(".")
    binary = _binary_stl(data) if ext == "stl" else None
    if binary is not None:
        if binary[1].shape[0] == 0:
            raise MeshError(f"binary STL '{p}' holds no triangles (its header says 0): export the part as a surface mesh")
        return binary[0], binary[1], digest
    for magic, what, fix in _NOT_MESHES:
        if data.startswith(magic):
            raise MeshError(f"mesh file '{p}' {what}: {fix}")
    if ext == "stl" and not data[:4096].lstrip()[:5].lower() == b"solid" and len(data) >= 84:
        n_tri = int.from_bytes(data[80:84], "little")
        if len(data) < 84 + 50 * n_tri:
            raise MeshError(
                f"binary STL '{p}' is truncated: its header announces {n_tri:,} triangles ({84 + 50 * n_tri:,} bytes) "
                f"but the file has {len(data):,} bytes; export or copy it again"
            )
    if ext not in trimesh.available_formats():
        raise MeshError(
            f"mesh file '{p}' has an unknown extension '.{ext}': use STL, OBJ, PLY, OFF or GLB"
        )
    try:
        with _warnings.catch_warnings():
            _warnings.simplefilter("ignore")
            loaded = trimesh.load(io.BytesIO(data), file_type=ext, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on corrupt files
        reason = str(exc).splitlines()[0][:160] if str(exc) and not isinstance(exc, ImportError) else "unreadable content"
        raise MeshError(
            f"mesh file '{p}' could not be read as {ext.upper()} ({reason}): "
            "check that it is a valid, complete mesh file"
        ) from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"mesh file '{p}' holds no triangles: export the part as a surface mesh")
    return np.asarray(loaded.vertices, dtype=np.float64), np.asarray(loaded.faces, dtype=np.int64), digest


def read_mesh_file(path: str | Path, max_bytes: int | None = None) -> tuple[trimesh.Trimesh, str]:
    """Read a mesh file as one unprocessed Trimesh; return it with its SHA-256.

    Args:
        path: an STL/OBJ/PLY/OFF/GLB file (a regular file; links are followed).
        max_bytes: largest file size read (default :func:`max_mesh_bytes`).

    Raises:
        MeshError: not a regular file, too large, compressed, empty, truncated
            or unreadable; the message names the file and the fix.
    """
    vertices, faces, digest = _read_mesh(path, max_bytes)
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False), digest


@dataclass(frozen=True)
class EdgeTopology:
    """How the edges of a triangle mesh pair up (judged on merged vertices)."""

    n_edges: int
    """Distinct undirected edges."""
    n_open: int
    """Edges used by one face only (holes, cracks)."""
    n_nonmanifold: int
    """Edges shared by more than two faces."""
    n_misoriented: int
    """Edges shared by two faces that run along it in the same direction (inconsistent winding)."""

    @property
    def closed(self) -> bool:
        """Every edge is shared by exactly two faces."""
        return self.n_open == 0 and self.n_nonmanifold == 0

    @property
    def watertight(self) -> bool:
        """Closed and consistently wound: a volume (trimesh's is_watertight and is_winding_consistent)."""
        return self.closed and self.n_misoriented == 0

    def describe(self) -> str:
        """Why the mesh is not watertight, e.g. 'is not watertight (12 open edges)'."""
        if self.watertight:
            return "is watertight"
        if self.closed:
            return (
                f"is closed but inconsistently wound ({self.n_misoriented:,} edges join two faces "
                "that run along them in the same direction)"
            )
        parts = [f"{self.n_open:,} open edges"] if self.n_open else []
        if self.n_nonmanifold:
            parts.append(f"{self.n_nonmanifold:,} edges shared by more than two faces")
        if self.n_misoriented:
            parts.append(f"{self.n_misoriented:,} edges between faces of opposite winding")
        return f"is not watertight ({', '.join(parts)})"


def edge_topology(faces: NDArray[np.int64]) -> EdgeTopology:
    """Count open, non-manifold and misoriented edges of (F, 3) faces.

    The same judgement as trimesh's ``is_watertight`` / ``is_winding_consistent``:
    an edge pair is consistent when the two faces run along it in opposite
    directions.
    """
    faces = np.asarray(faces, dtype=np.int64)
    tail = faces.ravel()  # directed edges tail -> head: (f0, f1), (f1, f2), (f2, f0) per face
    head = faces[:, [1, 2, 0]].ravel()
    n_vertices = int(tail.max()) + 1 if tail.size else 1
    key = np.minimum(tail, head) * n_vertices + np.maximum(tail, head)
    order = np.argsort(key)
    key = key[order]
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    count = np.diff(np.r_[start, key.shape[0]])
    pair = start[count == 2]
    # The two faces of an edge run along it in opposite directions iff one's tail is the other's head.
    misoriented = tail[order[pair]] != head[order[pair + 1]]
    return EdgeTopology(
        n_edges=int(start.shape[0]),
        n_open=int(np.count_nonzero(count == 1)),
        n_nonmanifold=int(np.count_nonzero(count > 2)),
        n_misoriented=int(np.count_nonzero(misoriented)),
    )


def _row_hash(columns: list[NDArray[np.int64]]) -> NDArray[np.int64]:
    """(U,) a 64-bit hash of each row of three int64 columns (wrapping arithmetic)."""
    h = columns[0] * np.int64(-7046029254386353131)
    h += columns[1] * np.int64(4354685564936845319)
    h ^= h >> 29
    h += columns[2] * np.int64(-4658895280553007687)
    return h


def _merge_groups(vertices: NDArray[np.float64], used: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Group vertices ``used`` (sorted indices) whose coordinates round alike at trimesh's tol.merge.

    Returns:
        order: (U,) the used vertices sorted by group;
        start: (G,) where each group begins in ``order``.
    """
    scale = 10 ** trimesh.util.decimal_to_digits(trimesh.tol.merge)
    # (U,) per coordinate, rounded as trimesh's merge rounds them.
    rounded = [(np.ascontiguousarray(vertices[:, d])[used] * scale).round().astype(np.int64) for d in range(3)]
    # One int64 hash per vertex, sorted; vertices sharing a hash are checked
    # equal, and a collision falls back to sorting the rows themselves.
    h = _row_hash(rounded)
    order = np.argsort(h)
    hs = h[order]
    new = np.r_[True, hs[1:] != hs[:-1]]
    start = np.flatnonzero(new)
    first = order[start[np.cumsum(new) - 1]]  # (U,) the first vertex of each one's hash run
    if not all(np.array_equal(r[order], r[first]) for r in rounded):
        order = np.lexsort(rounded[::-1])
        differs = np.zeros(order.shape[0] - 1, dtype=bool)
        for r in rounded:
            differs |= r[order][1:] != r[order][:-1]
        start = np.flatnonzero(np.r_[True, differs])
    return used[order], start


def _merged(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], order: NDArray[np.int64], start: NDArray[np.int64],
    used: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The mesh on merged vertices, keeping only the vertices flagged ``used``.

    Each group is represented by its first used vertex and the groups are
    numbered by it, which is how trimesh's merge (``unique_rows`` with
    ``keep_order``) numbers them.
    """
    big = np.iinfo(np.int64).max
    rep = np.minimum.reduceat(np.where(used[order], order, big), start)  # (G,)
    keep = rep != big
    is_start = np.zeros(order.shape[0], dtype=bool)
    is_start[start] = True
    group = np.cumsum(is_start) - 1  # (U,) group of each entry of order
    rank = np.full(rep.shape[0], -1, dtype=np.int64)
    kept = np.flatnonzero(keep)
    rank[kept[np.argsort(rep[kept], kind="stable")]] = np.arange(kept.shape[0])
    inverse = np.full(vertices.shape[0], -1, dtype=np.int64)
    inverse[order] = rank[group]
    return vertices[np.sort(rep[kept])], inverse[faces]


def _face_areas(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.float64]:
    """(F,) triangle areas, 0.5 |(b - a) x (c - a)|, per coordinate column (bit for bit
    what ``np.linalg.norm(np.cross(...), axis=1)`` gives, without (F, 3) temporaries)."""
    col = [np.ascontiguousarray(vertices[:, d]) for d in range(3)]
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    u = [w[b] - w[a] for w in col]
    v = [w[c] - w[a] for w in col]
    cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    return 0.5 * np.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])


def volume_and_centroid(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> tuple[float, NDArray[np.float64]]:
    """Signed volume (mm^3) and volume centroid (3,) of a closed triangle mesh.

    The formula and the order of every rounding are those of
    ``trimesh.triangles.mass_properties`` (Eberly's polyhedral integrals,
    offset to the middle of a sample of triangles), so the numbers equal
    ``Trimesh.volume`` and ``Trimesh.center_mass`` bit for bit; only the
    inertia, which vacfix does not use, is skipped.
    """
    col = [np.ascontiguousarray(vertices[:, d]) for d in range(3)]
    t = [[w[faces[:, k]] for w in col] for k in range(3)]  # t[corner][axis]: (F,)
    u = [t[1][d] - t[0][d] for d in range(3)]
    v = [t[2][d] - t[1][d] for d in range(3)]
    cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    sample = faces[:: faces.shape[0] // 10 + 1].ravel()
    offset = np.array([(w[sample].min() + w[sample].max()) / 2.0 for w in col])
    t = [[t[k][d] - offset[d] for d in range(3)] for k in range(3)]
    f1 = [t[0][d] + t[1][d] + t[2][d] for d in range(3)]
    f2 = [t[0][d] * t[0][d] + t[1][d] * t[1][d] + t[0][d] * t[1][d] + t[2][d] * f1[d] for d in range(3)]
    sums = np.array([(cross[0] * f1[0]).sum()] + [(cross[d] * f2[d]).sum() for d in range(3)])
    integrated = sums / np.array([6.0, 24.0, 24.0, 24.0])
    volume = float(integrated[0])
    return volume, integrated[1:4] / volume + offset


def clean_mesh(mesh: trimesh.Trimesh, source: str) -> tuple[trimesh.Trimesh, trimesh.Trimesh, int]:
    """Validate and tidy a mesh.

    Returns:
        whole: the mesh with duplicate vertices merged and every face kept
            (zero-area slivers are part of a closed surface's topology, so
            watertightness and mass properties are judged on this one);
        clean: the same without degenerate faces (what the pipeline uses);
        n_bad: the number of degenerate faces dropped.
    """
    return _clean(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64), source)


def _clean(
    vertices: NDArray[np.float64], faces: NDArray[np.int64], source: str
) -> tuple[trimesh.Trimesh, trimesh.Trimesh, int]:
    """:func:`clean_mesh` on arrays: one vertex merge serves both meshes."""
    if faces.size == 0:
        raise MeshError(f"{source}: the mesh has no faces: export the part as a surface mesh")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshError(f"{source}: faces must be triangles: triangulate the mesh when exporting it")
    if not np.isfinite(vertices).all():
        bad = int(np.count_nonzero(~np.all(np.isfinite(vertices), axis=1)))
        raise MeshError(
            f"{source}: {bad} vertices have NaN or infinite coordinates: repair or re-export the mesh"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(f"{source}: faces refer to vertices that do not exist (a corrupt file): export the part again from CAD")
    area = _face_areas(vertices, faces)
    referenced = np.zeros(len(vertices), dtype=bool)
    referenced[faces] = True
    used = np.flatnonzero(referenced)
    scale = float(np.max(np.ptp(vertices[used], axis=0))) or 1.0
    good = area > (1e-12 * scale * scale)
    n_bad = int(np.count_nonzero(~good))
    if not np.any(good):
        raise MeshError(f"{source}: all {len(faces)} faces are degenerate (zero area, a corrupt file): export the part again from CAD")
    if n_bad:
        log.info("%s: dropped %d degenerate faces", source, n_bad)
    order, start = _merge_groups(vertices, used)
    whole_v, whole_f = _merged(vertices, faces, order, start, referenced)
    if n_bad:
        in_good = np.zeros(len(vertices), dtype=bool)
        in_good[faces[good]] = True
        clean_v, clean_f = _merged(vertices, faces[good], order, start, in_good)
    else:
        clean_v, clean_f = whole_v.copy(), whole_f.copy()
    whole = trimesh.Trimesh(vertices=whole_v, faces=whole_f, process=False, validate=False)
    clean = trimesh.Trimesh(vertices=clean_v, faces=clean_f, process=False, validate=False)
    return whole, clean, n_bad


def load_mesh(
    path: str | Path | trimesh.Trimesh,
    *,
    units: str = "mm",
    up: str = "+Z",
    transform: NDArray[np.float64] | None = None,
    mass_kg: float | None = None,
    com: NDArray[np.float64] | list[float] | None = None,
    density_g_cm3: float = DEFAULT_DENSITY_G_CM3,
) -> PosedMesh:
    """Load, pose and measure a part.

    Args:
        path: mesh file, or an in-memory ``trimesh.Trimesh`` (already in file units).
        units: the file's length unit: mm, m, in (or cm).
        up: which of the file's axes points up (±X, ±Y, ±Z).
        transform: optional (4, 4) extra transform in the posed mm frame.
        mass_kg: part mass; required when the mesh is not watertight.
        com: (3,) centre of mass in the posed frame (mm), overriding the estimate.
        density_g_cm3: density for the mass of a watertight mesh without ``mass_kg``.

    Returns:
        The posed mesh with mass, COM and warnings.

    Raises:
        MeshError: the file is not a readable mesh (see :func:`read_mesh_file`),
            or it is closed but inconsistently wound and no ``mass_kg`` is given.
        ConfigError: a bad option, or an open mesh without ``mass_kg``.
    """
    if isinstance(path, trimesh.Trimesh):
        vertices, faces = np.asarray(path.vertices, dtype=np.float64), np.asarray(path.faces, dtype=np.int64)
        digest, source = "", "<in-memory mesh>"
    else:
        vertices, faces, digest = _read_mesh(path)
        source = str(path)
    matrix = pose_matrix(units, up, transform)
    whole, mesh, n_bad = _clean(vertices, faces, source)
    del vertices, faces
    mesh.apply_transform(matrix)
    whole.apply_transform(matrix)
    warns: list[str] = []
    if n_bad:
        warns.append(f"dropped {n_bad} degenerate (zero-area) faces")

    extent = float(np.max(mesh.extents))
    if extent < 2.0 or extent > 5000.0:
        warns.append(
            f"the posed part's largest side is {extent:.4g} mm, which is implausible for an appliance: "
            f"is the file in another unit? pass --units m or --units in (now --units {units})"
        )

    topology = edge_topology(whole.faces)
    watertight = topology.watertight
    volume, centroid = volume_and_centroid(whole.vertices, whole.faces) if watertight else (0.0, np.zeros(3))
    if watertight and volume < 0:
        whole.invert()
        mesh.invert()
        volume = -volume
        centroid = volume_and_centroid(whole.vertices, whole.faces)[1]
    why_not = topology.describe() if not watertight else "encloses no volume"
    watertight = watertight and volume > 0

    if mass_kg is not None:
        if not (np.isfinite(mass_kg) and mass_kg > 0):
            raise ConfigError(f"--mass must be a positive number of kg, got {mass_kg}")
        mass, mass_source = float(mass_kg), "given"
    elif watertight:
        if not density_g_cm3 > 0:
            raise ConfigError(f"--density must be positive, got {density_g_cm3}")
        mass, mass_source = volume * 1e-3 * density_g_cm3 * 1e-3, "volume"
    elif topology.closed and topology.n_misoriented:
        raise MeshError(
            f"{source}: the mesh {why_not}, so its volume and mass cannot be computed: orient its faces "
            "consistently (trimesh.repair.fix_winding, or MeshLab's Re-Orient all faces coherently) or pass --mass KG"
        )
    else:
        raise ConfigError(f"{source}: the mesh {why_not}, so its mass cannot be computed: pass --mass KG")

    lo, hi = np.asarray(mesh.bounds)
    if com is not None:
        c = np.asarray(com, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ConfigError("--com must be three finite numbers X,Y,Z in mm (posed frame)")
        com_arr, com_source = c, "given"
        if np.any(c < lo - 1e-6) or np.any(c > hi + 1e-6):
            warns.append(
                f"the given COM {np.round(c, 2).tolist()} lies outside the part's bounding box "
                f"{np.round(lo, 1).tolist()}..{np.round(hi, 1).tolist()}: check --com is in the posed frame"
            )
    elif watertight:
        com_arr, com_source = centroid, "volume"
    else:
        areas = mesh.area_faces
        com_arr = (mesh.triangles_center * areas[:, None]).sum(axis=0) / areas.sum()
        com_source = "surface"
        warns.append(
            f"the mesh {why_not}: COM taken as the area-weighted surface centroid "
            "(a thin-shell casing); pass --com X,Y,Z if you know it"
        )
    for w in warns:
        log.info("%s: %s", source, w)
    return PosedMesh(
        mesh=mesh,
        source=source,
        sha256=digest,
        mass_kg=mass,
        com=np.asarray(com_arr, dtype=np.float64),
        mass_source=mass_source,  # type: ignore[arg-type]
        com_source=com_source,  # type: ignore[arg-type]
        watertight=watertight,
        units=units,
        up=up,
        transform=matrix,
        n_degenerate_dropped=n_bad,
        warnings=tuple(warns),
    )
