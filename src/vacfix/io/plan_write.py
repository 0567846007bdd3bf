"""Writing plan.json (schema version 2) and stages.npz from a :class:`vacfix.results.Plan`."""

from __future__ import annotations

import datetime as _dt
import hashlib
import io
import json
import math
import platform
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix import __version__
from vacfix.io.plan_record import STAGES_FILE
from vacfix.io.plan_types import SCHEMA, SCHEMA_VERSION
from vacfix.results import Configuration, ModelVerdict, Plan
from vacfix.robust.plan import Robustness


def _r(x: Any, digits: int = 6) -> Any:
    """Round floats (recursively) and map non-finite values to None (JSON has no inf)."""
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        return [_r(v, digits) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return round(v, digits) if math.isfinite(v) else None
    return x


def _versions() -> dict[str, str]:
    import scipy
    import trimesh

    return {"vacfix": __version__, "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "trimesh": trimesh.__version__}


def _verdict(v: ModelVerdict) -> dict[str, Any]:
    return {"holds": v.holds, "threshold_n": _r(v.threshold, 4), "limit": v.limit}


def configuration_dict(c: Configuration) -> dict[str, Any]:
    """One configuration as plain JSON (thresholds of None mean 'never')."""
    s = c.search
    return {
        "n": c.n,
        "record_index": c.record_index.tolist(),
        "points": _r(c.points, 4),
        "normals": _r(c.normals, 6),
        "margin_mm": _r(c.margin, 4),
        "table_z_mm": _r(c.table_z_mm, 4),
        "holds_all": c.holds_all,
        "worst_threshold_n": _r(c.worst_threshold, 4),
        "search": {"proven": s.proven, "worst_n": _r(s.worst, 4), "bound_n": _r(s.bound, 4), "margin_mm": _r(s.margin, 4),
                   "time_s": round(s.time_s, 3), "counts": dict(s.counts)},
        "modules": [
            {"id": m.id, "x_mm": _r(m.x, 4), "y_mm": _r(m.y, 4), "contact_z_mm": _r(m.contact_z, 4), "normal": _r(m.normal, 6),
             "tilt_deg": _r(m.tilt_deg, 3), "seat_flatness_mm": _r(m.seat_flatness_mm, 4), "extension_mm": _r(m.extension_mm, 3),
             "candidate": m.candidate}
            for m in c.modules
        ],
        "screws": [
            {"id": v.screw.id, "judge": v.judge, "compliance": _verdict(v.compliance), "lp": _verdict(v.lp), "point": _verdict(v.point),
             "cup_forces_n": _r(v.cup_forces, 4), "point_forces_n": _r(v.point_forces, 4), "residual_force_n": _r(v.residual_force, 6),
             "residual_moment_nmm": _r(v.residual_moment, 6), "in_equilibrium": v.in_equilibrium,
             "displacement_mm": _r(v.displacement_mm, 5), "tilt_deg": _r(v.tilt_deg, 5)}
            for v in c.verdicts
        ],
        "point_alpha": _r(c.point_alpha, 8),
        "point_beta": _r(c.point_beta, 10),
        "cup_alpha": _r(c.cup_alpha, 8),
        "cup_beta": _r(c.cup_beta, 10),
        "access": _access(c.access),
    }


def _access(check: Any) -> Any:
    """A fixture check as JSON (None where there is none)."""
    if check is None:
        return None
    return check if isinstance(check, dict) else check.to_dict()


def stage_arrays(plan: Plan) -> dict[str, NDArray[Any]]:
    """The stage record and the candidates' seats as named arrays (what stages.npz holds)."""
    r = plan.record
    g = r.grid
    return {
        "grid": np.array([g.x0, g.y0, g.step, g.nx, g.ny], dtype=np.float64),
        "points": r.points, "normals": r.normals.astype(np.float32), "ray": r.ray, "hit_order": r.hit_order.astype(np.int32),
        "face": r.face, "facing_down": r.facing_down, "inclination_deg": r.inclination_deg.astype(np.float32),
        "seal_ratio": r.seal_ratio.astype(np.float32), "seal_disk_ok": r.seal_disk_ok, "max_dz": r.max_dz.astype(np.float32),
        "dropped_at": r.dropped_at, "com": r.com, "radius_mm": np.array([r.radius_mm]),
        "seat_normals": plan.seats.normals, "seat_flatness_mm": plan.seats.flatness_mm, "seat_points": plan.seats.n_points,
    }


def stages_bytes(plan: Plan) -> bytes:
    """stages.npz's bytes (the same for the same plan: no timestamps inside)."""
    buf = io.BytesIO()
    arrays: dict[str, Any] = dict(stage_arrays(plan))
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def plan_dict(plan: Plan, stages_sha256: str, created: str | None = None, robustness: Robustness | None = None) -> dict[str, Any]:
    """The whole plan as plain JSON (schema version 2); with ``robustness``, its ``robustness`` section
    (:class:`vacfix.robust.plan.Robustness`: optional, so a plan.json without one still reads)."""
    part, cfg = plan.part, plan.config
    chosen = plan.chosen
    sweep = np.round(np.arange(0.0, cfg.press_n + 1e-9, cfg.sweep_step_n), 10)
    if sweep.size == 0 or sweep[-1] < cfg.press_n:
        sweep = np.append(sweep, cfg.press_n)
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "created_utc": created or _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "software": _versions(),
        "inputs": {
            "mesh": {"source": part.source, "sha256": part.sha256, "units": part.units, "up": part.up, "transform": _r(part.transform, 12),
                     "n_faces": int(len(part.mesh.faces)), "watertight": part.watertight, "bounds_mm": _r(part.bounds, 4),
                     "degenerate_faces_dropped": part.n_degenerate_dropped},
            "part": {"mass_kg": _r(part.mass_kg, 6), "mass_source": part.mass_source, "com_mm": _r(part.com, 4), "com_source": part.com_source},
            "screws": [s.to_dict() for s in plan.screws],
            "cup": plan.cup.to_dict(),
            "config": {k: v for k, v in cfg.to_dict().items() if k != "extra"},
            "access": plan.access_settings.to_dict() if plan.access_settings is not None else None,
        },
        "stages": {
            "counts": plan.record.counts(),
            "table": plan.record.count_table(),
            "grid": {"x0": plan.record.grid.x0, "y0": plan.record.grid.y0, "step": plan.record.grid.step,
                     "nx": plan.record.grid.nx, "ny": plan.record.grid.ny},
            "record": {"file": STAGES_FILE, "sha256": stages_sha256, "n_points": plan.record.n_points,
                       "n_candidates": int(plan.record.candidate_index.size)},
            "access": plan.access.to_dict() if plan.access is not None else None,
        },
        "judge": plan.judge,
        "configurations": {str(n): (configuration_dict(c) if c is not None else None) for n, c in plan.by_n.items()},
        "sweep_press_n": _r(sweep, 6),
        "plan": {
            "n": plan.chosen_n,
            "profile": cfg.profile,
            "judge": plan.judge,
            "holds_all": plan.holds_all,
            "proven": plan.proven,
            "worst_threshold_n": _r(chosen.worst_threshold, 4) if chosen is not None else None,
            "failing": [v.screw.id for v in chosen.failing] if chosen is not None else [],
            "table_z_mm": _r(chosen.table_z_mm, 4) if chosen is not None else None,
        },
        "timings_s": {k: round(v, 3) for k, v in plan.timings.items()},
        "warnings": list(plan.warnings),
        **({"robustness": robustness.to_dict()} if robustness is not None else {}),
    }


def dumps(data: dict[str, Any]) -> str:
    """Stable JSON text (insertion order, no NaN)."""
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


def write_plan_files(folder: Path, plan: Plan, created: str | None = None, robustness: Robustness | None = None) -> dict[str, Any]:
    """Write plan.json (with its ``robustness`` section when given) and stages.npz into folder; return the plan.json dict."""
    blob = stages_bytes(plan)
    (folder / STAGES_FILE).write_bytes(blob)
    data = plan_dict(plan, hashlib.sha256(blob).hexdigest(), created, robustness)
    (folder / "plan.json").write_text(dumps(data), encoding="utf-8")
    return data
