"""Load a part's mesh, bring it into the resting pose, and find its mass and COM.

The posed frame is the world frame: millimetres, +Z up, gravity along -Z.
Posing applies, in order: the unit scale (``units``), the fixed rotation that
turns the file's ``up`` axis into +Z (the convention of
``shared/meshes/cases.yaml``), then an optional 4x4 ``transform`` given in the
posed millimetre frame (:mod:`vacfix.inputs.pose`).

Reading. Only a regular file is opened (a pipe, a device or a link to one is
refused after ``os.stat``, before anything could block), at most
``max_mesh_bytes()`` of it (``VACFIX_MAX_MESH_MB``, default 1024). Compressed
files, images and truncated binary STLs get a message saying what they are.
Binary STL is read straight into arrays; every other format through trimesh
(:mod:`vacfix.inputs.mesh_read`).

What loading does to the mesh, and nothing more (:mod:`vacfix.inputs.mesh_clean`,
:mod:`vacfix.inputs.mass`):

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

The names of those modules that callers use (``pose_matrix``,
``read_mesh_file``, ``clean_mesh``, ``edge_topology``, ``volume_and_centroid``,
...) are importable from here too.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.errors import ConfigError, MeshError
from vacfix.inputs.mass import DEFAULT_DENSITY_G_CM3, measure_volume, part_com, part_mass, volume_and_centroid
from vacfix.inputs.mesh_clean import clean_arrays, clean_mesh
from vacfix.inputs.mesh_read import MAX_MESH_MB, max_mesh_bytes, read_mesh_arrays, read_mesh_file
from vacfix.inputs.pose import UNIT_SCALE, UP_ROTATIONS, pose_matrix
from vacfix.inputs.topology import EdgeTopology, edge_topology

log = logging.getLogger(__name__)

__all__ = [
    "DEFAULT_DENSITY_G_CM3",
    "MAX_MESH_MB",
    "UNIT_SCALE",
    "UP_ROTATIONS",
    "EdgeTopology",
    "PosedMesh",
    "clean_mesh",
    "edge_topology",
    "load_mesh",
    "max_mesh_bytes",
    "pose_matrix",
    "read_mesh_file",
    "volume_and_centroid",
]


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


def _source_arrays(path: str | Path | trimesh.Trimesh) -> tuple[NDArray[np.float64], NDArray[np.int64], str, str]:
    """Vertices, faces, SHA-256 ('' in memory) and a description of a mesh file or an in-memory mesh."""
    if isinstance(path, trimesh.Trimesh):
        vertices, faces = np.asarray(path.vertices, dtype=np.float64), np.asarray(path.faces, dtype=np.int64)
        return vertices, faces, "", "<in-memory mesh>"
    vertices, faces, digest = read_mesh_arrays(path)
    return vertices, faces, digest, str(path)


def _extent_warning(mesh: trimesh.Trimesh, units: str) -> str | None:
    """A warning when the posed part's largest side is implausible for an appliance (a unit mix-up?)."""
    extent = float(np.max(mesh.extents))
    if extent < 2.0 or extent > 5000.0:
        return (
            f"the posed part's largest side is {extent:.4g} mm, which is implausible for an appliance: "
            f"is the file in another unit? pass --units m or --units in (now --units {units})"
        )
    return None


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
    vertices, faces, digest, source = _source_arrays(path)
    matrix = pose_matrix(units, up, transform)
    whole, mesh, n_bad = clean_arrays(vertices, faces, source)
    del vertices, faces
    mesh.apply_transform(matrix)
    whole.apply_transform(matrix)
    warns: list[str] = []
    if n_bad:
        warns.append(f"dropped {n_bad} degenerate (zero-area) faces")
    extent_warning = _extent_warning(mesh, units)
    if extent_warning is not None:
        warns.append(extent_warning)

    estimate = measure_volume(whole, mesh)
    mass, mass_source = part_mass(source, estimate, mass_kg, density_g_cm3)
    com_arr, com_source, com_warning = part_com(mesh, estimate, com)
    if com_warning is not None:
        warns.append(com_warning)
    for w in warns:
        log.info("%s: %s", source, w)
    return PosedMesh(
        mesh=mesh,
        source=source,
        sha256=digest,
        mass_kg=mass,
        com=np.asarray(com_arr, dtype=np.float64),
        mass_source=mass_source,
        com_source=com_source,
        watertight=estimate.watertight,
        units=units,
        up=up,
        transform=matrix,
        n_degenerate_dropped=n_bad,
        warnings=tuple(warns),
    )
