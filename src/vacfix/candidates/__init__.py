"""Steps 1-3 end to end: from a posed mesh to the stage record of candidates."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.filters import (
    filter_below_com,
    filter_continuity,
    filter_inclination,
    filter_seal,
    filter_visibility,
)
from vacfix.candidates.normals import estimate_normals
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.record import KEPT, STAGES, StageRecord
from vacfix.candidates.sampling import GridSample, cast_grid_rays
from vacfix.config import Config
from vacfix.inputs.cups import SGB10, CupModel
from vacfix.inputs.mesh import PosedMesh

Progress = Callable[[str], None]


def _drop(dropped: NDArray[np.int8], stage: str, alive: NDArray[np.bool_], keep: NDArray[np.bool_]) -> None:
    """Mark the points in ``alive`` that ``keep`` rejects as dropped at ``stage`` (in place)."""
    idx = np.flatnonzero(alive)
    dropped[idx[~keep]] = STAGES.index(stage)


def _grid_normals(sample: GridSample, cfg: Config) -> NDArray[np.float64]:
    """(N, 3) normals of the grid points; with ``normal_neighbors='visible'`` the lowest hits use only each other."""
    pts = sample.points
    normals = estimate_normals(pts, cfg.k_neighbors, cfg.knn_ties)
    if cfg.normal_neighbors == "visible":
        low = sample.hit_order == 0
        normals[low] = estimate_normals(pts[low], cfg.k_neighbors, cfg.knn_ties)
    return normals


def _step1_filters(
    sample: GridSample, normals: NDArray[np.float64], z_com: float, cfg: Config, dropped: NDArray[np.int8]
) -> NDArray[np.float64]:
    """Inclination, visibility and below-COM, marking ``dropped``; returns (N,) inclination (degrees)."""
    n = sample.points.shape[0]
    keep_incl, angle = filter_inclination(normals, cfg.theta_deg)
    _drop(dropped, "inclination", np.ones(n, bool), keep_incl)

    alive = dropped == KEPT
    _drop(dropped, "visibility", alive, filter_visibility(sample.hit_order[alive]))
    alive = dropped == KEPT
    _drop(dropped, "below_com", alive, filter_below_com(sample.points[alive], z_com))
    return angle


def _seal_stage(
    caster: VerticalRayCaster, pts: NDArray[np.float64], cup: CupModel, cfg: Config, dropped: NDArray[np.int8], say: Progress
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Step 2 on the surviving points, marking ``dropped``.

    Returns:
        seal_ratio: (N,) fraction of seal-ring rays that hit (NaN where not evaluated);
        disk_ok: (N,) the stricter disk test passed (True where off or not evaluated).
    """
    n = pts.shape[0]
    alive = dropped == KEPT
    say(f"step 2: seal ring on {int(alive.sum()):,} points")
    seal_ratio = np.full(n, np.nan)
    disk_ok = np.ones(n, dtype=bool)
    keep_seal, ratio, ok = filter_seal(
        caster,
        pts[alive],
        cup.radius_mm,
        cfg.seal_rays,
        cfg.seal_height_mm,
        cfg.seal_ratio,
        cfg.seal_disk_rays if cfg.seal_disk else 0,
    )
    seal_ratio[alive] = ratio
    disk_ok[alive] = ok
    _drop(dropped, "seal", alive, keep_seal)
    return seal_ratio, disk_ok


def _continuity_stage(
    sample: GridSample, cup: CupModel, cfg: Config, dropped: NDArray[np.int8], say: Progress
) -> NDArray[np.float64]:
    """Step 3 on the surviving points, marking ``dropped``; returns (N,) max_dz (mm; NaN where not evaluated)."""
    pts = sample.points
    alive = dropped == KEPT
    say(f"step 3: continuity on {int(alive.sum()):,} points")
    if cfg.continuity_neighbors == "p3":
        neighbours = pts[alive]
    else:
        neighbours = pts[sample.hit_order == 0]
    max_dz = np.full(pts.shape[0], np.nan)
    keep_cont, dz = filter_continuity(pts[alive], neighbours, cup.radius_mm, cfg.continuity_delta_mm)
    max_dz[alive] = dz
    _drop(dropped, "continuity", alive, keep_cont)
    return max_dz


def find_candidates(
    part: PosedMesh,
    config: Config | None = None,
    cup: CupModel = SGB10,
    *,
    caster: VerticalRayCaster | None = None,
    progress: Progress | None = None,
) -> StageRecord:
    """Run the paper's Steps 1-3 and record every point's fate.

    Args:
        part: the posed mesh with its COM.
        config: parameters (paper defaults when None).
        cup: the balloon hand, whose radius sets the seal ring and neighbourhood.
        caster: a prebuilt ray caster for ``part.mesh`` (built when None).
        progress: called with a stage name as each stage starts.

    Returns:
        The stage record; its ``candidate_index`` are P4.
    """
    cfg = config or Config()
    say = progress or (lambda _msg: None)
    mesh = part.mesh
    if caster is None:
        caster = VerticalRayCaster(mesh.vertices, mesh.faces)
    lo, hi = part.bounds

    say("step 1: casting the ray grid")
    sample = cast_grid_rays(caster, lo, hi, cfg.grid_mm, cfg.max_rays)
    pts = sample.points
    n = pts.shape[0]
    dropped = np.full(n, KEPT, dtype=np.int8)

    say(f"step 1: normals from {cfg.k_neighbors}-neighbour SVD of {n:,} points")
    normals = _grid_normals(sample, cfg)
    angle = _step1_filters(sample, normals, float(part.com[2]), cfg, dropped)
    seal_ratio, disk_ok = _seal_stage(caster, pts, cup, cfg, dropped, say)
    max_dz = _continuity_stage(sample, cup, cfg, dropped, say)

    return StageRecord(
        grid=sample.grid,
        points=pts,
        normals=normals,
        ray=sample.ray,
        hit_order=sample.hit_order,
        face=sample.face,
        facing_down=sample.facing_down,
        inclination_deg=angle,
        seal_ratio=seal_ratio,
        seal_disk_ok=disk_ok,
        max_dz=max_dz,
        dropped_at=dropped,
        com=np.asarray(part.com, dtype=np.float64),
        radius_mm=float(cup.radius_mm),
    )
