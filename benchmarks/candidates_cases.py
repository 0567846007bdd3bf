"""Steps 1-3 at scale: candidate finding and mesh loading, against what vacfix did before.

    python benchmarks/candidates_cases.py            # every row; prints a Markdown table
    python benchmarks/candidates_cases.py --quick    # the small rows only
    python benchmarks/candidates_cases.py --json out.json

Every row runs in its own subprocess (so its peak RSS is its own), one after the
other, and reports wall time and peak resident memory. Baselines are measured in
the same run on the same files:

- ``_BucketCaster``: the ray caster vacfix used before scan conversion (faces by
  bounding box for the grid, a uniform bucket grid for the seal ring), kept here
  unchanged as a private reference and passed to ``find_candidates(caster=...)``;
  everything else in the row is today's code, and the stage counts must agree;
- ``_load_before``: the loader before (two ``trimesh.Trimesh(process=True)``, trimesh's
  watertightness and full mass properties); the row checks that the posed
  vertices, faces and COM are bit-identical.

A baseline row runs under a 4 GB address-space limit (the machine is shared): one
that needs more is reported as stopped, with the limit.

For ``benchmarks/run.py``: ``prepare_meshes(folder, quick)`` writes the meshes
(binary STL; the 1.24M-face one needs ../shared/meshes), ``rows(meshes, quick)``
lists the rows, ``run_row(row, meshes)`` measures one (ours, then the baseline),
and ``table(results)`` formats them, targets included; ``CASES`` maps the case
names to the functions a child runs (``--case NAME --kwargs JSON``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.raycast import MERGE_TOL, GridSpec, Hits

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
BASELINE_LIMIT_MB = 4096
"""Address-space limit of a baseline child (MB)."""


# --- meshes (built in code, written as binary STL into a temporary folder) -------------------


def _plate() -> Any:
    import trimesh

    e = np.array([200.0, 150.0, 5.0])
    return trimesh.creation.box(extents=e, transform=trimesh.transformations.translation_matrix(e / 2))


def _subdivided(mesh: Any, n_faces: int) -> Any:
    import trimesh

    v, f = mesh.vertices, mesh.faces
    while len(f) < n_faces:
        v, f = trimesh.remesh.subdivide(v, f)
    return trimesh.Trimesh(v, f, process=False)


def trackpad_like(fan_per_side: int = 37, cell_mm: float = 0.2) -> Any:
    """A CAD-like part: a 200 x 150 x 6 mm plate whose flat underside and top are each a fan
    of long triangles from one corner (as exporters triangulate a planar face; 37 per side
    gives 146 large faces per side),
    side walls, and a 40 x 30 mm patch of 0.2 mm triangles on top (fine detail, 60,000 faces).
    The old bucket grid, sized by the typical (tiny) face, put 148 of the fan faces into more
    than 100k buckets each (one into 4M): 305M face-bucket entries (the trackpad: 199M)."""
    import trimesh

    w, h, t = 200.0, 150.0, 6.0
    s = np.linspace(0, 1, fan_per_side, endpoint=False)
    ring = np.vstack([np.column_stack([s * w, 0 * s]), np.column_stack([w + 0 * s, s * h]),
                      np.column_stack([w - s * w, h + 0 * s]), np.column_stack([0 * s, h - s * h])])
    n = len(ring)
    fan = np.array([[0, k, k + 1] for k in range(1, n - 1)])
    parts = [trimesh.Trimesh(np.column_stack([ring, np.zeros(n)]), fan[:, ::-1], process=False),
             trimesh.Trimesh(np.column_stack([ring, np.full(n, t)]), fan, process=False)]
    k = np.arange(n)
    walls = np.vstack([np.column_stack([k, (k + 1) % n, n + (k + 1) % n]), np.column_stack([k, n + (k + 1) % n, n + k])])
    parts.append(trimesh.Trimesh(np.vstack([np.column_stack([ring, np.zeros(n)]), np.column_stack([ring, np.full(n, t)])]), walls, process=False))
    nx, ny = int(40 / cell_mm), int(30 / cell_mm)
    x, y = np.meshgrid(np.linspace(80, 120, nx + 1), np.linspace(60, 90, ny + 1), indexing="ij")
    z = t + 0.3 + 0.2 * np.sin(3 * x) * np.cos(3 * y)
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    patch = np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    parts.append(trimesh.Trimesh(np.column_stack([x.ravel(), y.ravel(), z.ravel()]), patch, process=False))
    return trimesh.util.concatenate(parts)


def prepare_meshes(folder: Path, quick: bool = False) -> dict[str, Path]:
    """Write the benchmark meshes as binary STL into folder; name -> path."""
    import trimesh

    from vacfix.examples import CASING_MESH

    folder.mkdir(parents=True, exist_ok=True)
    meshes: dict[str, Any] = {
        "box12": _plate(),
        "box_sub": _subdivided(_plate(), 100_000),
        "trackpad20": trackpad_like(fan_per_side=5),
        "trackpad148": trackpad_like(),
    }
    if not quick:
        casing = trimesh.load(CASING_MESH, process=False)
        meshes["casing_x16"] = _subdivided(casing, 700_000)
        if (MESHES / "trackball_bottom_shell.stl").exists():
            trackball = trimesh.load(MESHES / "trackball_bottom_shell.stl", process=False)
            meshes["trackball"] = trackball
            meshes["trackball_x16"] = _subdivided(trackball, 1_000_000)
    out = {}
    for name, mesh in meshes.items():
        path = folder / f"{name}.stl"
        mesh.export(path)
        out[name] = path
    return out


# --- cases (run in a child process) ----------------------------------------------------------


def _peak_mb() -> float:
    """This process's peak RSS (MB): VmHWM, which starts afresh at exec (ru_maxrss would
    carry over the parent's peak, and the parent here built the meshes)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return float(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _reset_peak() -> bool:
    """Reset the kernel's peak-RSS mark (Linux >= 4.0), so a stage's own peak can be read."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def case_candidates(mesh: str, grid: float, caster: str, mass: float = 0.5) -> dict[str, Any]:
    """Load the mesh, then Steps 1-3 (``find_candidates``) with today's caster or the bucket caster."""
    from vacfix.candidates import find_candidates
    from vacfix.candidates.raycast import VerticalRayCaster
    from vacfix.config import Config
    from vacfix.inputs.mesh import load_mesh

    t0 = time.perf_counter()
    part = load_mesh(mesh, mass_kg=mass)
    t_load = time.perf_counter() - t0
    peak_load = _peak_mb()
    separate = _reset_peak()
    marks: list[tuple[str, float]] = []
    t1 = time.perf_counter()
    try:
        ray_caster = (VerticalRayCaster if caster == "scan" else _BucketCaster)(part.mesh.vertices, part.mesh.faces)
        t_caster = time.perf_counter() - t1
        record = find_candidates(part, Config(grid_mm=grid), caster=ray_caster,  # type: ignore[arg-type]
                                 progress=lambda m: marks.append((_stage_name(m), time.perf_counter())))
    except MemoryError:
        return {"status": "out of memory", "faces": len(part.mesh.faces), "load_s": t_load, "peak_mb": max(peak_load, _peak_mb())}
    t_end = time.perf_counter()
    stages = {"caster set-up": t_caster}
    for (name, start), (_, end) in zip(marks, marks[1:] + [("", t_end)]):
        stages[name] = stages.get(name, 0.0) + end - start
    return {
        "status": "ok",
        "faces": int(len(part.mesh.faces)),
        "load_s": t_load,
        "candidates_s": t_end - t1,
        "stages": stages,
        "counts": record.counts(),
        "peak_mb": max(peak_load, _peak_mb()),
        "peak_load_mb": peak_load,
        "peak_candidates_mb": _peak_mb() if separate else float("nan"),
    }


def _stage_name(message: str) -> str:
    """'step 2: seal ring on 7,346 points' -> 'step 2 seal ring'."""
    for key, name in (("casting", "step 1 ray grid"), ("normals", "step 1 normals + filters"), ("seal", "step 2 seal ring"),
                      ("continuity", "step 3 continuity")):
        if key in message:
            return name
    return message.split(":")[0]


def case_load(mesh: str, loader: str) -> dict[str, Any]:
    """Load (read, merge, judge watertightness, mass properties) with today's loader or the one before."""
    from vacfix.inputs.mesh import load_mesh

    t0 = time.perf_counter()
    if loader == "ours":
        part = load_mesh(mesh, mass_kg=1.0)
        vertices, faces = np.asarray(part.mesh.vertices), np.asarray(part.mesh.faces)
        com, watertight = part.com, part.watertight
    else:
        vertices, faces, com, watertight = _load_before(mesh)
    dt = time.perf_counter() - t0
    digest = hashlib.sha256()
    for a in (vertices, faces, com):
        digest.update(np.ascontiguousarray(a).tobytes())
    return {"status": "ok", "faces": int(len(faces)), "load_s": dt, "watertight": bool(watertight),
            "fingerprint": digest.hexdigest()[:16], "peak_mb": _peak_mb()}


def _load_before(path: str) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64], bool]:
    """What ``load_mesh(path, mass_kg=...)`` did before (mm, +Z up): the posed vertices, faces, COM, watertight."""
    import trimesh

    raw: Any = trimesh.load(path, file_type=Path(path).suffix.lstrip("."), force="mesh", process=False)
    vertices, faces = np.asarray(raw.vertices, dtype=np.float64), np.asarray(raw.faces, dtype=np.int64)
    tri = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    scale = float(np.max(np.ptp(vertices[faces.ravel()], axis=0))) or 1.0
    good = area > 1e-12 * scale * scale
    whole = trimesh.Trimesh(vertices=vertices, faces=faces, process=True, validate=False)
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces[good], process=True, validate=False)
    watertight = bool(whole.is_watertight and whole.is_winding_consistent)
    volume = float(whole.volume) if watertight else 0.0
    if watertight and volume < 0:
        whole.invert()
        mesh.invert()
    if watertight and volume != 0:
        com = np.asarray(whole.center_mass, dtype=np.float64)
    else:
        areas = mesh.area_faces
        com = (mesh.triangles_center * areas[:, None]).sum(axis=0) / areas.sum()
    return np.asarray(mesh.vertices), np.asarray(mesh.faces), com, watertight


CASES: dict[str, Callable[..., dict[str, Any]]] = {"candidates": case_candidates, "load": case_load}


# --- the bucket caster vacfix used before (reference only) ------------------------------------

_PAIR_CHUNK = 4_000_000


def _chunks_by_count(count: NDArray[np.int64], budget: int) -> list[NDArray[np.int64]]:
    """Split indices 0..len(count)-1 into consecutive runs whose counts sum to about budget."""
    n = count.shape[0]
    if n == 0:
        return []
    total = np.cumsum(count)
    out = []
    begin = 0
    while begin < n:
        base = total[begin - 1] if begin else 0
        end = int(np.searchsorted(total, base + budget, side="right"))
        end = max(end, begin + 1)
        out.append(np.arange(begin, min(end, n)))
        begin = end
    return out


class _BucketCaster:
    """The ray caster vacfix used before scan conversion (a private reference, unchanged):
    the grid by each face's bounding box, other rays through a uniform bucket grid.

    Args:
        vertices: (V, 3) float mm.
        faces: (F, 3) int indices into vertices.
    """

    def __init__(self, vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> None:
        tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces, dtype=np.int64)]  # (F, 3, 3)
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        keep = area2 != 0.0
        self.n_faces_total = int(tri.shape[0])
        self.face_index: NDArray[np.int64] = np.flatnonzero(keep)
        """(F',) original index of each face that has a non-zero XY projection."""
        tri = tri[keep]
        area2 = area2[keep]
        # Orient every projection counter-clockwise; remember the 3D facing.
        self.facing_down: NDArray[np.bool_] = area2 < 0
        ccw = tri.copy()
        ccw[self.facing_down, 1], ccw[self.facing_down, 2] = tri[self.facing_down, 2], tri[self.facing_down, 1]
        # Directed edges u->v, opposite vertex order (a, b, c): bc, ca, ab.
        u = ccw[:, [1, 2, 0], :2]  # (F', 3, 2)
        v = ccw[:, [2, 0, 1], :2]
        swap = (u[..., 0] > v[..., 0]) | ((u[..., 0] == v[..., 0]) & (u[..., 1] > v[..., 1]))
        start = np.where(swap[..., None], v, u)  # canonical start (F', 3, 2)
        end = np.where(swap[..., None], u, v)  # canonical end
        # Per edge column e: start point, canonical direction, orientation sign, ownership.
        self._px = np.ascontiguousarray(start[..., 0].T)  # (3, F')
        self._py = np.ascontiguousarray(start[..., 1].T)
        self._dx = np.ascontiguousarray((end[..., 0] - start[..., 0]).T)
        self._dy = np.ascontiguousarray((end[..., 1] - start[..., 1]).T)
        self._sign = np.ascontiguousarray(np.where(swap, -1.0, 1.0).T)
        self._z = np.ascontiguousarray(ccw[:, :, 2].T)  # (3, F') z of a, b, c
        self._zmin = tri[:, :, 2].min(axis=1)  # (F',)
        self.lo = tri[:, :, :2].min(axis=1)  # (F', 2)
        self.hi = tri[:, :, :2].max(axis=1)
        self._buckets: tuple[float, NDArray[np.float64], int, int, NDArray[np.int64], NDArray[np.int64]] | None = None

    @property
    def n_faces(self) -> int:
        """Faces with a non-zero XY projection (the only ones a ray can hit)."""
        return int(self.face_index.shape[0])

    def _test(
        self, f: NDArray[np.int64], px: NDArray[np.float64], py: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Pairs (face f[k], point k) that hit (closed triangles), and their heights.

        Edges are tested one at a time on the survivors of the previous one,
        since most pairs from a bucket fail the first or second edge.

        Returns:
            hit: (H,) indices k of the hitting pairs; z: (H,) hit heights.
        """
        k = np.arange(f.shape[0])
        e_all: list[NDArray[np.float64]] = []
        for col in range(3):
            fk = f[k]
            # Canonical-order edge function: bit-identical (up to sign) for both
            # triangles sharing the edge, and exactly zero at its endpoints.
            e = (self._dx[col, fk] * (py[k] - self._py[col, fk]) - self._dy[col, fk] * (px[k] - self._px[col, fk]))
            e *= self._sign[col, fk]
            ok = e >= 0
            k = k[ok]
            e_all = [x[ok] for x in e_all] + [e[ok]]
        fk = f[k]
        e_bc, e_ca, e_ab = e_all
        z = (e_bc * self._z[0, fk] + e_ca * self._z[1, fk] + e_ab * self._z[2, fk]) / (e_bc + e_ca + e_ab)
        return k, z

    def _collect(
        self,
        pair_face: NDArray[np.int64],
        pair_ray: NDArray[np.int64],
        px: NDArray[np.float64],
        py: NDArray[np.float64],
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]:
        k, z = self._test(pair_face, px, py)
        return pair_ray[k], z, pair_face[k]

    def _finish(self, parts: list[tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.int64]]]) -> Hits:
        """Sort hits by ray then z and merge coincident ones (see the tie rule)."""
        if parts:
            ray = np.concatenate([x[0] for x in parts])
            z = np.concatenate([x[1] for x in parts])
            f = np.concatenate([x[2] for x in parts])
        else:
            ray, z, f = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
        face = self.face_index[f]
        down = self.facing_down[f]
        order = np.lexsort((face, z, ray))
        ray, z, face, down = ray[order], z[order], face[order], down[order]
        if ray.size:
            new_group = np.r_[True, (ray[1:] != ray[:-1]) | (np.diff(z) > MERGE_TOL)]
            group = np.cumsum(new_group) - 1
            first = np.flatnonzero(new_group)
            # A merged hit faces down if any of its faces does, so the flag
            # does not depend on the order of the mesh's faces.
            down_any = np.zeros(first.size, dtype=bool)
            np.logical_or.at(down_any, group, down)
            ray, z, face, down = ray[first], z[first], face[first], down_any
        return Hits(ray=ray, z=z, face=face, facing_down=down)

    def cast_grid(self, grid: GridSpec) -> Hits:
        """Every hit of every grid ray; ``Hits.ray`` is the flat index i * ny + j."""
        eps = 1e-7
        i0 = np.maximum(np.ceil((self.lo[:, 0] - grid.x0) / grid.step - eps), 0).astype(np.int64)
        i1 = np.minimum(np.floor((self.hi[:, 0] - grid.x0) / grid.step + eps), grid.nx - 1).astype(np.int64)
        j0 = np.maximum(np.ceil((self.lo[:, 1] - grid.y0) / grid.step - eps), 0).astype(np.int64)
        j1 = np.minimum(np.floor((self.hi[:, 1] - grid.y0) / grid.step + eps), grid.ny - 1).astype(np.int64)
        ni = np.maximum(i1 - i0 + 1, 0)
        nj = np.maximum(j1 - j0 + 1, 0)
        count = ni * nj
        parts = []
        for faces in _chunks_by_count(count, _PAIR_CHUNK):
            c = count[faces]
            pair_face = np.repeat(faces, c)
            local = np.arange(pair_face.shape[0]) - np.repeat(np.cumsum(c) - c, c)
            di, dj = np.divmod(local, nj[pair_face])
            gi = i0[pair_face] + di
            gj = j0[pair_face] + dj
            px = grid.x0 + gi * grid.step
            py = grid.y0 + gj * grid.step
            parts.append(self._collect(pair_face, gi * grid.ny + gj, px, py))
        return self._finish(parts)

    def _bucket_index(self) -> tuple[float, NDArray[np.float64], int, int, NDArray[np.int64], NDArray[np.int64]]:
        """A uniform 2D bucket grid over the faces' projections (CSR)."""
        if self._buckets is None:
            lo = self.lo.min(axis=0) if self.n_faces else np.zeros(2)
            hi = self.hi.max(axis=0) if self.n_faces else np.ones(2)
            ext = np.maximum(hi - lo, 1e-9)
            # Buckets of about a third of a typical face: each face registers in
            # ~16 buckets, each query meets few faces beyond those it is in.
            typical = float(np.median(np.max(self.hi - self.lo, axis=1))) if self.n_faces else 1.0
            size = max(typical / 3.0, 1e-6)
            size = max(size, float(np.sqrt(ext[0] * ext[1] / 4e6)))  # at most ~4M buckets
            nbx = int(ext[0] // size) + 1
            nby = int(ext[1] // size) + 1
            b0 = np.floor((self.lo - lo) / size).astype(np.int64)
            b1 = np.floor((self.hi - lo) / size).astype(np.int64)
            nbi = b1[:, 0] - b0[:, 0] + 1
            nbj = b1[:, 1] - b0[:, 1] + 1
            count = nbi * nbj
            face = np.repeat(np.arange(self.n_faces), count)
            local = np.arange(face.shape[0]) - np.repeat(np.cumsum(count) - count, count)
            di, dj = np.divmod(local, nbj[face])
            bucket = (b0[face, 0] + di) * nby + (b0[face, 1] + dj)
            order = np.argsort(bucket, kind="stable")
            start = np.searchsorted(bucket[order], np.arange(nbx * nby + 1))
            self._buckets = (size, lo, nbx, nby, start.astype(np.int64), face[order])
        return self._buckets

    def cast_points(self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None = None) -> Hits:
        """Every hit of a +Z ray at each (x, y); ``Hits.ray`` indexes ``xy``.

        With ``z_max`` (one per ray), faces lying wholly above it are skipped:
        every hit at or below z_max is still found.
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if self.n_faces == 0 or xy.shape[0] == 0:
            return self._finish([])
        size, lo, nbx, nby, start, face_sorted = self._bucket_index()
        bxy = np.floor((xy - lo) / size).astype(np.int64)
        valid = (bxy[:, 0] >= 0) & (bxy[:, 0] < nbx) & (bxy[:, 1] >= 0) & (bxy[:, 1] < nby)
        bucket = np.where(valid, bxy[:, 0] * nby + bxy[:, 1], 0)
        count = np.where(valid, start[bucket + 1] - start[bucket], 0)
        parts = []
        for rays in _chunks_by_count(count, _PAIR_CHUNK):
            c = count[rays]
            pair_ray = np.repeat(rays, c)
            local = np.arange(pair_ray.shape[0]) - np.repeat(np.cumsum(c) - c, c)
            pair_face = face_sorted[start[bucket[pair_ray]] + local]
            if z_max is not None:
                low = self._zmin[pair_face] <= z_max[pair_ray]
                pair_face, pair_ray = pair_face[low], pair_ray[low]
            parts.append(self._collect(pair_face, pair_ray, xy[pair_ray, 0], xy[pair_ray, 1]))
        return self._finish(parts)

    def first_hit_z(self, xy: NDArray[np.float64], z_max: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """(M,) height of the lowest hit of a +Z ray at each (x, y); +inf for a miss.

        With ``z_max``, a ray whose lowest hit is above its z_max may report
        +inf or any hit above z_max (callers only ask whether it is below).
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        hits = self.cast_points(xy, z_max)
        out = np.full(xy.shape[0], np.inf)
        np.minimum.at(out, hits.ray, hits.z)
        return out


# --- rows, runner, table ---------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    """One benchmark row: a case on a mesh, ours and the baseline."""

    label: str
    """What the row measures, for the table."""
    case: str
    """``candidates`` or ``load``."""
    mesh: str
    """Key into the prepared meshes."""
    grid: float = 2.0
    """Step-1 grid (mm), for ``candidates``."""
    kwargs: dict[str, Any] = field(default_factory=dict)


def rows(meshes: dict[str, Path], quick: bool = False) -> list[Row]:
    """The rows for the prepared meshes (the ones whose mesh is missing are left out)."""
    out = [
        Row("box 200 x 150 x 5, 12 triangles, 2 mm", "candidates", "box12"),
        Row("same box subdivided, 2 mm", "candidates", "box_sub"),
        Row("trackpad-like, 36 fan faces (49M old bucket entries), 2 mm", "candidates", "trackpad20"),
        Row("trackpad-like, 292 fan faces (305M old bucket entries), 2 mm", "candidates", "trackpad148"),
        Row("trackball (shared mesh), 2 mm", "candidates", "trackball"),
        Row("casing x16, 1 mm", "candidates", "casing_x16", 1.0),
        Row("trackball x16, 1 mm", "candidates", "trackball_x16", 1.0),
        Row("load: casing x16 STL", "load", "casing_x16"),
        Row("load: trackball x16 STL", "load", "trackball_x16"),
    ]
    return [r for r in out if r.mesh in meshes]


def run_case(name: str, kwargs: dict[str, Any], limit_mb: int | None = None) -> dict[str, Any]:
    """Run one case in a fresh subprocess; adds the wall time of the whole child."""
    def limit() -> None:
        if limit_mb is not None:
            resource.setrlimit(resource.RLIMIT_AS, (limit_mb << 20, limit_mb << 20))

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO / "src"), os.environ.get("PYTHONPATH", "")]))
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, __file__, "--case", name, "--kwargs", json.dumps(kwargs)],
                          capture_output=True, text=True, cwd=REPO, env=env, preexec_fn=limit)
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        stopped = "MemoryError" in proc.stderr or proc.returncode < 0
        if limit_mb is not None and stopped:
            return {"status": f"stopped at {limit_mb:,} MB", "child_s": wall}
        raise RuntimeError(f"case {name} {kwargs} failed:\n{proc.stderr[-2000:]}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    if result.get("status") == "out of memory" and limit_mb is not None:
        result["status"] = f"stopped at {limit_mb:,} MB"
    result["child_s"] = wall
    return result


def run_row(row: Row, meshes: dict[str, Path]) -> dict[str, Any]:
    """Ours, then the baseline (under BASELINE_LIMIT_MB), on the row's mesh."""
    path = str(meshes[row.mesh])
    if row.case == "candidates":
        ours = run_case("candidates", dict(mesh=path, grid=row.grid, caster="scan", **row.kwargs))
        base = run_case("candidates", dict(mesh=path, grid=row.grid, caster="buckets", **row.kwargs), BASELINE_LIMIT_MB)
        same = base.get("status") == "ok" and base["counts"] == ours["counts"]
    else:
        ours = run_case("load", dict(mesh=path, loader="ours"))
        base = run_case("load", dict(mesh=path, loader="before"), BASELINE_LIMIT_MB)
        same = base.get("status") == "ok" and base["fingerprint"] == ours["fingerprint"]
    return {"row": asdict(row), "ours": ours, "baseline": base, "same": same}


def _seconds(r: dict[str, Any], key: str) -> str:
    return f"{r[key]:.2f}" if r.get("status") == "ok" else r.get("status", "?")


STAGES = ("caster set-up", "step 1 ray grid", "step 1 normals + filters", "step 2 seal ring", "step 3 continuity")


def table(results: list[dict[str, Any]]) -> list[str]:
    """Markdown: one line per row, ours against the baseline measured in the same run, then
    the stage split and the targets."""
    lines = [
        "| row | faces | ours [s] | before [s] | ours peak [MB] | before peak [MB] | same result |",
        "|---|---:|---:|---:|---:|---:|:---:|",
    ]
    for res in results:
        row, ours, base = res["row"], res["ours"], res["baseline"]
        key = "candidates_s" if row["case"] == "candidates" else "load_s"
        peak = "peak_candidates_mb" if row["case"] == "candidates" else "peak_mb"
        base_peak = f"{base[peak]:,.0f}" if base.get("status") == "ok" else "-"
        same = "n/a" if base.get("status") != "ok" else ("yes" if res["same"] else "**no**")
        lines.append(f"| {row['label']} | {ours['faces']:,} | {_seconds(ours, key)} | {_seconds(base, key)} | "
                     f"{ours[peak]:,.0f} | {base_peak} | {same} |")
    lines += ["", "Candidates: seconds from the posed mesh to the stage record (ray caster set-up + Steps 1-3) and the "
              "process's peak RSS meanwhile; the mesh load is not included. Load: read, merge, watertightness, mass "
              "properties; same result = bit-identical posed vertices, faces and COM. Same result for candidates = "
              "identical stage counts P0..P4.", "",
              "| row | " + " | ".join(STAGES) + " | mesh load | peak incl. load [MB] |",
              "|---|" + "---:|" * (len(STAGES) + 2)]
    for res in results:
        if res["row"]["case"] != "candidates":
            continue
        ours, base = res["ours"], res["baseline"]
        cells = [f"{ours['stages'].get(st, 0.0):.2f} / " + (f"{base['stages'].get(st, 0.0):.2f}" if base.get("status") == "ok" else "-")
                 for st in STAGES]
        lines.append(f"| {res['row']['label']} | " + " | ".join(cells) + f" | {ours['load_s']:.2f} | {ours['peak_mb']:,.0f} |")
    lines += ["", "(ours / before, seconds)", ""] + _targets(results)
    return lines


def _targets(results: list[dict[str, Any]]) -> list[str]:
    """The targets of issue "part 12" with the measured numbers."""
    by = {r["row"]["mesh"] + ":" + r["row"]["case"]: r for r in results}
    lines = ["| target | measured | met |", "|---|---|:---:|"]

    def add(name: str, measured: str, ok: bool) -> None:
        lines.append(f"| {name} | {measured} | {'yes' if ok else '**no**'} |")

    for mesh in ("box12", "box_sub"):
        r = by.get(mesh + ":candidates")
        if r:
            o = r["ours"]
            add(f"{r['row']['label']}: candidates <= 1 s, <= 500 MB", f"{o['candidates_s']:.2f} s, {o['peak_candidates_mb']:,.0f} MB",
                o["candidates_s"] <= 1.0 and o["peak_candidates_mb"] <= 500)
    if "box12:candidates" in by and "box_sub:candidates" in by:
        a, b = by["box12:candidates"]["ours"]["counts"], by["box_sub:candidates"]["ours"]["counts"]
        add("12-triangle and subdivided box: identical stage counts", " ".join(f"{k} {v:,}" for k, v in b.items()), a == b)
    r = by.get("trackball_x16:candidates")
    if r:
        o = r["ours"]
        add(f"{o['faces']:,} faces at 1 mm: candidates <= 5 s, <= 2 GB",
            f"{o['candidates_s']:.2f} s, {o['peak_candidates_mb']:,.0f} MB ({o['peak_mb']:,.0f} MB with the load)",
            o["candidates_s"] <= 5.0 and o["peak_candidates_mb"] <= 2048)
    r = by.get("casing_x16:load")
    if r:
        o = r["ours"]
        add(f"{o['faces']:,}-face STL loads in <= 3 s", f"{o['load_s']:.2f} s", o["load_s"] <= 3.0)
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case")
    parser.add_argument("--kwargs", default="{}")
    parser.add_argument("--quick", action="store_true", help="the small rows only")
    parser.add_argument("--json", type=Path, help="also write the results here")
    args = parser.parse_args()
    if args.case:
        print(json.dumps(CASES[args.case](**json.loads(args.kwargs))))
        return 0
    with tempfile.TemporaryDirectory(prefix="vacfix-bench-") as tmp:
        print("writing the meshes ...", flush=True)
        meshes = prepare_meshes(Path(tmp), args.quick)
        results = []
        for row in rows(meshes, args.quick):
            print(f"  {row.label} ...", flush=True)
            results.append(run_row(row, meshes))
    lines = table(results)
    print("\n".join(lines))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
