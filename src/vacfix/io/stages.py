"""Writers for candidate files: JSON and a PLY point cloud with the stage as a field."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from vacfix.candidates.record import SET_NAMES, STAGES, StageRecord


def _round(values: np.ndarray, digits: int = 4) -> list[Any]:
    out: list[Any] = np.round(np.asarray(values, dtype=np.float64), digits).tolist()
    return out


def candidates_dict(record: StageRecord) -> dict[str, Any]:
    """Stage counts and the final candidates (P4) as plain JSON."""
    idx = record.candidate_index
    return {
        "counts": record.counts(),
        "stages": record.count_table(),
        "grid": {
            "x0": record.grid.x0,
            "y0": record.grid.y0,
            "step": record.grid.step,
            "nx": record.grid.nx,
            "ny": record.grid.ny,
        },
        "com": _round(record.com),
        "candidates": {
            "index": idx.tolist(),
            "points": _round(record.points[idx]),
            "normals": _round(record.normals[idx], 6),
        },
    }


def write_json(path: Path, data: Any) -> None:
    """Write JSON in insertion order with a trailing newline (stable bytes for the same data)."""
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")


def write_stage_ply(path: Path, record: StageRecord) -> None:
    """Every P0 point as a binary PLY: x y z nx ny nz, stage (uchar), hit_order.

    ``stage`` is the index of the filter that dropped the point (0
    inclination, 1 visibility, 2 below_com, 3 seal, 4 continuity) or 5 for
    a final candidate; the header's comments say so.
    """
    n = record.n_points
    dtype = np.dtype(
        [
            ("x", "<f8"), ("y", "<f8"), ("z", "<f8"),
            ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
            ("stage", "u1"), ("hit_order", "<i4"),
        ]
    )
    data = np.zeros(n, dtype=dtype)
    for k, name in enumerate(("x", "y", "z")):
        data[name] = record.points[:, k]
        data["n" + name] = record.normals[:, k]
    data["stage"] = record.dropped_at
    data["hit_order"] = record.hit_order
    legend = ", ".join(f"{k}={s}" for k, s in enumerate(STAGES)) + f", {len(STAGES)}=kept ({SET_NAMES[-1]})"
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment vacfix stage record: stage = filter that dropped the point\n"
        f"comment stage {legend}\n"
        f"element vertex {n}\n"
        "property double x\nproperty double y\nproperty double z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property uchar stage\nproperty int hit_order\nend_header\n"
    )
    path.write_bytes(header.encode("ascii") + data.tobytes())
