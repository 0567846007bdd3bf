"""Reading a mesh file: a regular file, within a size limit, in a format vacfix knows.

Only a regular file is opened (a pipe, a device or a link to one is refused
after ``os.stat``, before anything could block), at most ``max_mesh_bytes()``
of it (``VACFIX_MAX_MESH_MB``, default 1024). Compressed files, images and
truncated binary STLs get a message saying what they are. Binary STL is read
straight into arrays; every other format through trimesh. The arrays come back
unprocessed: no vertex is merged and no face dropped or reordered.
"""

from __future__ import annotations

import hashlib
import io
import os
import stat
import warnings as _warnings
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.errors import ConfigError, MeshError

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


def read_mesh_arrays(path: str | Path, max_bytes: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.int64], str]:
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
    vertices, faces, digest = read_mesh_arrays(path, max_bytes)
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False), digest
