"""Load a part's mesh, bring it into the resting pose, and find its mass and COM.

The posed frame is the world frame: millimetres, +Z up, gravity along -Z.
Posing applies, in order: the unit scale (``units``), the fixed rotation that
turns the file's ``up`` axis into +Z (the convention of
``shared/meshes/cases.yaml``), then an optional 4x4 ``transform`` given in the
posed millimetre frame.
"""

from __future__ import annotations

import hashlib
import logging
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


def read_mesh_file(path: str | Path) -> tuple[trimesh.Trimesh, str]:
    """Read a mesh file as one unprocessed Trimesh; return it with its SHA-256."""
    p = Path(path)
    if not p.exists():
        raise MeshError(f"mesh file '{p}' not found: check the path")
    if p.is_dir():
        raise MeshError(f"'{p}' is a folder, not a mesh file: give the path of an STL/OBJ/PLY/OFF/GLB file")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise MeshError(f"cannot read mesh file '{p}': {exc.strerror}") from None
    if not data.strip():
        raise MeshError(f"mesh file '{p}' is empty: export the part again from CAD")
    ext = p.suffix.lower().lstrip(".")
    for magic, kind in ((b"\x89PNG", "a PNG image"), (b"\xff\xd8\xff", "a JPEG image"), (b"%PDF", "a PDF document"), (b"PK\x03\x04", "a ZIP archive")):
        if data.startswith(magic):
            raise MeshError(f"'{p}' is {kind}, not a mesh: give the part's STL/OBJ/PLY/OFF/GLB file")
    if ext == "stl" and not data.lstrip()[:5].lower() == b"solid" and len(data) >= 84:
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
            loaded = trimesh.load(p, file_type=ext, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on corrupt files
        reason = str(exc).splitlines()[0][:160] if str(exc) and not isinstance(exc, ImportError) else "unreadable content"
        raise MeshError(
            f"mesh file '{p}' could not be read as {ext.upper()} ({reason}): "
            "check that it is a valid, complete mesh file"
        ) from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshError(f"mesh file '{p}' holds no triangles: export the part as a surface mesh")
    return loaded, hashlib.sha256(data).hexdigest()


def clean_mesh(mesh: trimesh.Trimesh, source: str) -> tuple[trimesh.Trimesh, trimesh.Trimesh, int]:
    """Validate and tidy a mesh.

    Returns:
        whole: the mesh with duplicate vertices merged and every face kept
            (zero-area slivers are part of a closed surface's topology, so
            watertightness and mass properties are judged on this one);
        clean: the same without degenerate faces (what the pipeline uses);
        n_bad: the number of degenerate faces dropped.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if faces.size == 0:
        raise MeshError(f"{source}: the mesh has no faces: export the part as a surface mesh")
    if not np.all(np.isfinite(vertices)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(vertices), axis=1)))
        raise MeshError(
            f"{source}: {bad} vertices have NaN or infinite coordinates: repair or re-export the mesh"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(f"{source}: faces refer to vertices that do not exist: the file is corrupt")
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    scale = float(np.max(np.ptp(vertices[faces.ravel()], axis=0))) or 1.0
    good = area > (1e-12 * scale * scale)
    n_bad = int(np.count_nonzero(~good))
    if not np.any(good):
        raise MeshError(f"{source}: all {len(faces)} faces are degenerate (zero area): the file is corrupt")
    if n_bad:
        log.info("%s: dropped %d degenerate faces", source, n_bad)
    whole = trimesh.Trimesh(vertices=vertices, faces=faces, process=True, validate=False)
    clean = trimesh.Trimesh(vertices=vertices, faces=faces[good], process=True, validate=False)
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
    """
    if isinstance(path, trimesh.Trimesh):
        raw, digest, source = path, "", "<in-memory mesh>"
    else:
        raw, digest = read_mesh_file(path)
        source = str(path)
    matrix = pose_matrix(units, up, transform)
    whole, mesh, n_bad = clean_mesh(raw, source)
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

    watertight = bool(whole.is_watertight and whole.is_winding_consistent)
    volume = float(whole.volume) if watertight else 0.0
    if watertight and volume < 0:
        whole.invert()
        mesh.invert()
        volume = -volume
    watertight = watertight and volume > 0

    if mass_kg is not None:
        if not (np.isfinite(mass_kg) and mass_kg > 0):
            raise ConfigError(f"--mass must be a positive number of kg, got {mass_kg}")
        mass, mass_source = float(mass_kg), "given"
    elif watertight:
        if not density_g_cm3 > 0:
            raise ConfigError(f"--density must be positive, got {density_g_cm3}")
        mass, mass_source = volume * 1e-3 * density_g_cm3 * 1e-3, "volume"
    else:
        raise ConfigError(
            f"{source}: the mesh is not watertight, so its mass cannot be computed: pass --mass KG"
        )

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
        com_arr, com_source = np.asarray(whole.center_mass, dtype=np.float64), "volume"
    else:
        areas = mesh.area_faces
        com_arr = (mesh.triangles_center * areas[:, None]).sum(axis=0) / areas.sum()
        com_source = "surface"
        warns.append(
            "the mesh is not watertight: COM taken as the area-weighted surface centroid "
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
