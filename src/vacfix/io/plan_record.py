"""stages.npz, the plan's stage record: read back as a StageRecord and the candidates' Seats, checked against plan.json."""

from __future__ import annotations

import hashlib
import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from vacfix.candidates.record import KEPT, STAGES, StageRecord
from vacfix.candidates.seat import Seats
from vacfix.errors import PlanFileError

if TYPE_CHECKING:
    from vacfix.io.plan_types import PlanFile

STAGES_FILE = "stages.npz"


def read_stages(path: Path, plan: PlanFile) -> tuple[StageRecord, Seats]:
    """stages.npz as a StageRecord and the candidates' Seats, checked against the plan."""
    if Path(plan.record_file).name != plan.record_file:
        raise PlanFileError(f"'{plan.path}': stages.record.file must be a file name beside plan.json, got {plan.record_file!r}")
    if not path.is_file():
        raise PlanFileError(f"the plan's stage record '{path}' is missing: keep {STAGES_FILE} beside plan.json, or re-run `vacfix plan`")
    blob = path.read_bytes()
    if hashlib.sha256(blob).hexdigest() != plan.record_sha256:
        raise PlanFileError(f"'{path}' is not the stage record of '{plan.path}' (its SHA-256 differs): re-run `vacfix plan`")
    try:
        z = np.load(io.BytesIO(blob), allow_pickle=False)
        a = {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError) as exc:
        raise PlanFileError(f"'{path}' cannot be read ({exc}): re-run `vacfix plan`") from None
    n = plan.n_points
    need = ("points", "normals", "ray", "hit_order", "face", "facing_down", "inclination_deg", "seal_ratio", "seal_disk_ok", "max_dz",
            "dropped_at", "com", "radius_mm", "seat_normals", "seat_flatness_mm", "seat_points")
    missing = [k for k in need if k not in a]
    if missing:
        raise PlanFileError(f"'{path}' lacks {', '.join(missing)}: re-run `vacfix plan`")
    for k in need[:11]:
        if a[k].shape[0] != n:
            raise PlanFileError(f"'{path}': {k} has {a[k].shape[0]} rows for {n} points: re-run `vacfix plan`")
    record = StageRecord(
        grid=plan.grid, points=a["points"].astype(np.float64), normals=a["normals"].astype(np.float64), ray=a["ray"].astype(np.int64),
        hit_order=a["hit_order"].astype(np.int64), face=a["face"].astype(np.int64), facing_down=a["facing_down"].astype(bool),
        inclination_deg=a["inclination_deg"].astype(np.float64), seal_ratio=a["seal_ratio"].astype(np.float64),
        seal_disk_ok=a["seal_disk_ok"].astype(bool), max_dz=a["max_dz"].astype(np.float64), dropped_at=a["dropped_at"].astype(np.int8),
        com=a["com"].astype(np.float64), radius_mm=float(a["radius_mm"][0]),
    )
    c = int(np.count_nonzero(record.dropped_at == KEPT))
    if a["seat_normals"].shape != (c, 3) or a["seat_flatness_mm"].shape != (c,):
        raise PlanFileError(f"'{path}': the seats do not match the {c} candidates: re-run `vacfix plan`")
    if np.any(record.dropped_at > len(STAGES)) or np.any(record.dropped_at < 0):
        raise PlanFileError(f"'{path}': dropped_at holds unknown stages: re-run `vacfix plan`")
    seats = Seats(a["seat_normals"].astype(np.float64), a["seat_flatness_mm"].astype(np.float64), a["seat_points"].astype(np.int64),
                  np.degrees(np.arccos(np.clip(a["seat_normals"][:, 2], -1, 1))))
    return record, seats
