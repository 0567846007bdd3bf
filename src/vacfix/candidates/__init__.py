"""Steps 1-3 end to end: from a posed mesh to the stage record of candidates."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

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
from vacfix.candidates.sampling import cast_grid_rays
from vacfix.config import Config
from vacfix.inputs.cups import SGB10, CupModel
from vacfix.inputs.mesh import PosedMesh

Progress = Callable[[str], None]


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

    def drop(stage: str, alive: np.ndarray, keep: np.ndarray) -> None:
        """Mark the points in ``alive`` that ``keep`` rejects as dropped at ``stage``."""
        idx = np.flatnonzero(alive)
        dropped[idx[~keep]] = STAGES.index(stage)

    say(f"step 1: normals from {cfg.k_neighbors}-neighbour SVD of {n:,} points")
    normals = estimate_normals(pts, cfg.k_neighbors, cfg.knn_ties)
    if cfg.normal_neighbors == "visible":
        low = sample.hit_order == 0
        normals[low] = estimate_normals(pts[low], cfg.k_neighbors, cfg.knn_ties)
    keep_incl, angle = filter_inclination(normals, cfg.theta_deg)
    drop("inclination", np.ones(n, bool), keep_incl)

    alive = dropped == KEPT
    drop("visibility", alive, filter_visibility(sample.hit_order[alive]))
    alive = dropped == KEPT
    drop("below_com", alive, filter_below_com(pts[alive], float(part.com[2])))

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
    drop("seal", alive, keep_seal)

    alive = dropped == KEPT
    say(f"step 3: continuity on {int(alive.sum()):,} points")
    if cfg.continuity_neighbors == "p3":
        neighbours = pts[alive]
    else:
        neighbours = pts[sample.hit_order == 0]
    max_dz = np.full(n, np.nan)
    keep_cont, dz = filter_continuity(pts[alive], neighbours, cup.radius_mm, cfg.continuity_delta_mm)
    max_dz[alive] = dz
    drop("continuity", alive, keep_cont)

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
