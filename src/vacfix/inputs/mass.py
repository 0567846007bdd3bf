"""A part's mass and centre of mass: given, from its closed volume, or from its surface.

A watertight mesh (closed, consistently wound, enclosing a positive volume)
gives its volume and volume centroid; one with negative volume was inside out
and is flipped. The mass is the given one, or volume x density; the COM the
given one, the volume centroid, or (for an open thin-shell casing) the
area-weighted surface centroid, with a warning.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.errors import ConfigError, MeshError
from vacfix.inputs.topology import EdgeTopology, edge_topology

DEFAULT_DENSITY_G_CM3 = 1.05
"""ABS, used when the mass comes from a watertight mesh's volume."""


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


@dataclass(frozen=True)
class VolumeEstimate:
    """What a posed mesh's topology allows to say about its volume."""

    topology: EdgeTopology
    """How the edges of the mesh (with its slivers) pair up."""
    watertight: bool
    """Closed, consistently wound and enclosing a positive volume."""
    volume: float
    """Enclosed volume (mm^3; 0 when not closed and consistently wound)."""
    centroid: NDArray[np.float64]
    """(3,) volume centroid, mm, posed frame (zeros when not closed and consistently wound)."""
    why_not: str
    """Why the mesh is not a volume, for messages ('encloses no volume' when its topology is fine)."""


def measure_volume(whole: trimesh.Trimesh, mesh: trimesh.Trimesh) -> VolumeEstimate:
    """The volume of ``whole`` (every face kept); flips both meshes in place when it is inside out.

    Args:
        whole: the posed mesh with its zero-area faces, on which topology and volume are judged.
        mesh: the same without them (what the pipeline uses), flipped together with ``whole``.
    """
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
    return VolumeEstimate(topology=topology, watertight=watertight, volume=volume, centroid=centroid, why_not=why_not)


def part_mass(
    source: str, estimate: VolumeEstimate, mass_kg: float | None, density_g_cm3: float
) -> tuple[float, Literal["given", "volume"]]:
    """The part's mass (kg) and where it came from: given, or the watertight volume x density.

    Raises:
        ConfigError: a bad mass or density, or an open mesh without a mass.
        MeshError: a closed but inconsistently wound mesh without a mass.
    """
    if mass_kg is not None:
        if not (np.isfinite(mass_kg) and mass_kg > 0):
            raise ConfigError(f"--mass must be a positive number of kg, got {mass_kg}")
        return float(mass_kg), "given"
    if estimate.watertight:
        if not density_g_cm3 > 0:
            raise ConfigError(f"--density must be positive, got {density_g_cm3}")
        return estimate.volume * 1e-3 * density_g_cm3 * 1e-3, "volume"
    if estimate.topology.closed and estimate.topology.n_misoriented:
        raise MeshError(
            f"{source}: the mesh {estimate.why_not}, so its volume and mass cannot be computed: orient its faces "
            "consistently (trimesh.repair.fix_winding, or MeshLab's Re-Orient all faces coherently) or pass --mass KG"
        )
    raise ConfigError(f"{source}: the mesh {estimate.why_not}, so its mass cannot be computed: pass --mass KG")


def part_com(
    mesh: trimesh.Trimesh, estimate: VolumeEstimate, com: NDArray[np.float64] | list[float] | None
) -> tuple[NDArray[np.float64], Literal["given", "volume", "surface"], str | None]:
    """The part's COM (3,) in the posed frame (mm), where it came from, and a warning (or None).

    Raises:
        ConfigError: a given COM that is not three finite numbers.
    """
    if com is not None:
        lo, hi = np.asarray(mesh.bounds)
        c = np.asarray(com, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ConfigError("--com must be three finite numbers X,Y,Z in mm (posed frame)")
        warning = None
        if np.any(c < lo - 1e-6) or np.any(c > hi + 1e-6):
            warning = (
                f"the given COM {np.round(c, 2).tolist()} lies outside the part's bounding box "
                f"{np.round(lo, 1).tolist()}..{np.round(hi, 1).tolist()}: check --com is in the posed frame"
            )
        return c, "given", warning
    if estimate.watertight:
        return estimate.centroid, "volume", None
    areas = mesh.area_faces
    surface = (mesh.triangles_center * areas[:, None]).sum(axis=0) / areas.sum()
    return surface, "surface", (
        f"the mesh {estimate.why_not}: COM taken as the area-weighted surface centroid "
        "(a thin-shell casing); pass --com X,Y,Z if you know it"
    )
