"""plan.json (versioned) and Table I, written from a :class:`~vacfix.plan.Plan`.

plan.json holds everything needed to redraw every figure without running the
pipeline again: the inputs (mesh hash, parameters, versions), the whole stage
record, and per configuration the contacts, placement and the affine force
coefficients (forces(f) = alpha + f·beta) of every screw.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import platform
from pathlib import Path
from typing import Any

import numpy as np

from vacfix import __version__
from vacfix.errors import PlanFileError
from vacfix.io.stages import write_stage_ply
from vacfix.plan import Configuration, Plan

SCHEMA = "vacfix.plan"
SCHEMA_VERSION = 1
SCHEMA_FILE = Path(__file__).parents[1] / "schema" / "plan.schema.json"


def _r(x: Any, digits: int = 6) -> Any:
    """Round floats (recursively) and map non-finite values to None."""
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

    return {
        "vacfix": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "trimesh": trimesh.__version__,
    }


def configuration_dict(c: Configuration) -> dict[str, Any]:
    """One configuration as plain JSON."""
    return {
        "n": c.n,
        "record_index": c.record_index.tolist(),
        "points": _r(c.points, 4),
        "normals": _r(c.normals, 6),
        "margin_mm": _r(c.margin, 4),
        "holds_all": c.holds_all,
        "worst_threshold_n": _r(c.worst_threshold, 4),
        "search": {
            "configurations": c.search.n_configurations,
            "method": c.search.method,
            "pass_hull": c.search.n_hull,
            "hold_all": c.search.n_hold_all,
            "thinned_to": c.search.thinned_to,
            "thin_step": c.search.thin_step,
        },
        "modules": [
            {
                "id": m.id,
                "x_mm": _r(m.x, 4),
                "y_mm": _r(m.y, 4),
                "contact_z_mm": _r(m.contact_z, 4),
                "normal": _r(m.normal, 6),
                "extension_mm": _r(m.extension_mm, 3),
                "in_stroke": m.in_stroke,
                "candidate": m.candidate,
            }
            for m in c.modules
        ],
        "screws": [
            {
                "id": v.screw.id,
                "forces_n": _r(v.forces, 4),
                "worst_force_n": _r(v.worst_force, 4),
                "threshold_n": _r(v.threshold, 4),
                "holds": v.holds,
                "residual_force_n": _r(v.residual_force, 6),
                "residual_moment_nmm": _r(v.residual_moment, 6),
                "in_equilibrium": v.in_equilibrium,
            }
            for v in c.verdicts
        ],
        "alpha": _r(c.alpha, 8),
        "beta": _r(c.beta, 10),
        "chosen_by": c.chosen_by,
        "area_holds_all": c.area_holds_all,
        "area_worst_capacity_n": _r(c.area_worst_capacity, 4),
        "area": [
            {
                "id": v.screw.id,
                "lp_feasible_at_zero": a.lp.feasible_at_zero,
                "lp_capacity_n": _r(a.lp.capacity, 4),
                "lp_holds": a.lp_holds,
                "compliance_threshold_n": _r(a.compliance.threshold, 4),
                "compliance_first_limit": a.compliance.first_limit,
                "compliance_holds": a.compliance_holds,
                "cup_forces_n": _r(a.cup_forces, 4),
                "displacement_mm": _r(a.displacement_mm, 5),
                "tilt_deg": _r(a.tilt_deg, 5),
                "agree_with_point": bool(a.lp_holds == v.holds),
            }
            for v, a in zip(c.verdicts, c.area)
        ],
    }


def record_dict(plan: Plan) -> dict[str, Any]:
    """The stage record as columns."""
    r = plan.record
    return {
        "x": _r(r.points[:, 0], 4),
        "y": _r(r.points[:, 1], 4),
        "z": _r(r.points[:, 2], 4),
        "nx": _r(r.normals[:, 0], 5),
        "ny": _r(r.normals[:, 1], 5),
        "nz": _r(r.normals[:, 2], 5),
        "ray": r.ray.tolist(),
        "hit_order": r.hit_order.tolist(),
        "facing_down": r.facing_down.astype(int).tolist(),
        "dropped_at": r.dropped_at.astype(int).tolist(),
        "inclination_deg": _r(r.inclination_deg, 3),
        "seal_ratio": _r(r.seal_ratio, 4),
        "max_dz_mm": _r(r.max_dz, 4),
    }


def plan_dict(plan: Plan, created: str | None = None) -> dict[str, Any]:
    """The whole plan as plain JSON (schema version 1)."""
    part = plan.part
    cfg = plan.config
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
            "mesh": {
                "source": part.source,
                "sha256": part.sha256,
                "units": part.units,
                "up": part.up,
                "transform": _r(part.transform, 12),
                "n_faces": int(len(part.mesh.faces)),
                "watertight": part.watertight,
                "bounds_mm": _r(part.bounds, 4),
                "degenerate_faces_dropped": part.n_degenerate_dropped,
            },
            "part": {
                "mass_kg": _r(part.mass_kg, 6),
                "mass_source": part.mass_source,
                "com_mm": _r(part.com, 4),
                "com_source": part.com_source,
            },
            "screws": [s.to_dict() for s in plan.screws],
            "cup": plan.cup.to_dict(),
            "config": {k: v for k, v in cfg.to_dict().items() if k != "extra"},
        },
        "stages": {
            "counts": plan.record.counts(),
            "table": plan.record.count_table(),
            "grid": {
                "x0": plan.record.grid.x0,
                "y0": plan.record.grid.y0,
                "step": plan.record.grid.step,
                "nx": plan.record.grid.nx,
                "ny": plan.record.grid.ny,
            },
        },
        "record": record_dict(plan),
        "table_z_mm": _r(plan.table_z_mm, 4),
        "configurations": {
            str(n): (configuration_dict(c) if c is not None else None) for n, c in plan.by_n.items()
        },
        "searches": {
            str(n): {
                "configurations": s.n_configurations,
                "method": s.method,
                "pass_hull": s.n_hull,
                "hold_all": s.n_hold_all,
                "thinned_to": s.thinned_to,
                "thin_step": s.thin_step,
            }
            for n, s in plan.searches.items()
        },
        "sweep_press_n": _r(sweep, 6),
        "plan": {
            "n": plan.chosen_n,
            "model": cfg.model,
            "disagreements": [
                {"id": v.screw.id, "point_holds": v.holds, "area_holds": a.lp_holds}
                for v, a in zip(chosen.verdicts, chosen.area) if v.holds != a.lp_holds
            ] if chosen is not None else [],
            "holds_all": plan.holds_all,
            "modules": configuration_dict(chosen)["modules"] if chosen is not None else [],
        },
        "warnings": list(plan.warnings),
    }


def dumps(data: dict[str, Any]) -> str:
    """Stable JSON text (insertion order, no NaN)."""
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


def load_plan(path: str | Path) -> dict[str, Any]:
    """Read a plan.json, refusing other schemas and versions with a clear message."""
    p = Path(path)
    if p.is_dir():
        p = p / "plan.json"
    if not p.exists():
        raise PlanFileError(f"plan file '{p}' not found: run `vacfix plan` first, or check the path")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PlanFileError(f"'{p}' is not a readable JSON plan ({str(exc).splitlines()[0]}): re-run `vacfix plan`") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise PlanFileError(f"'{p}' is not a vacfix plan (no \"schema\": \"{SCHEMA}\"): give the plan.json that vacfix wrote")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise PlanFileError(
            f"'{p}' has plan schema version {version!r}, but this vacfix ({__version__}) reads version {SCHEMA_VERSION}: "
            "re-run `vacfix plan` on the part to regenerate it"
        )
    for key in ("inputs", "stages", "record", "configurations", "plan"):
        if key not in data:
            raise PlanFileError(f"'{p}' is missing the '{key}' section: the file is truncated or edited; re-run `vacfix plan`")
    return data


# --- Table I ------------------------------------------------------------------------


def table1_rows(plan: Plan) -> tuple[list[str], list[list[float | None]], list[int]]:
    """Screw ids, force rows [2P balloons..., 3P balloons...], and the n of each block."""
    blocks: list[int] = [n for n in (2, 3) if n in plan.by_n]
    ids = [s.id for s in plan.screws]
    rows: list[list[float | None]] = [[] for _ in ids]
    for n in blocks:
        c = plan.by_n[n]
        f = c.forces(plan.config.press_n) if c is not None else None
        for k in range(len(ids)):
            rows[k].extend([float(v) for v in f[k]] if f is not None else [None] * n)
    return ids, rows, blocks


def _fmt(v: float | None) -> str:
    return "" if v is None else f"{v:.2f}"


def table1_csv(plan: Plan) -> str:
    ids, rows, blocks = table1_rows(plan)
    head = ["screw"] + [f"{n}P_balloon{j + 1}_N" for n in blocks for j in range(n)]
    lines = [",".join(head)] + [",".join([i] + [_fmt(v) for v in r]) for i, r in zip(ids, rows)]
    return "\n".join(lines) + "\n"


def table1_markdown(plan: Plan) -> str:
    ids, rows, blocks = table1_rows(plan)
    head = ["Screw"] + [f"{n}P B{j + 1} [N]" for n in blocks for j in range(n)]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    lines += ["| " + " | ".join([i] + [_fmt(v) for v in r]) + " |" for i, r in zip(ids, rows)]
    note = f"\nForces per balloon at the required press of {plan.config.press_n:g} N (negative = suction; limit -{plan.cup.f_max_n:g} N).\n"
    return "\n".join(lines) + "\n" + note


def table1_latex(plan: Plan) -> str:
    ids, rows, blocks = table1_rows(plan)
    cols = "c|" + "|".join("r" * n for n in blocks)
    groups = " & ".join(
        f"\\multicolumn{{{n}}}{{c{'|' if k < len(blocks) - 1 else ''}}}{{\\textbf{{{n}P Configuration}} [N]}}" for k, n in enumerate(blocks)
    )
    rules, start = [], 2
    for n in blocks:
        rules.append(f"\\cmidrule(lr){{{start}-{start + n - 1}}}")
        start += n
    sub = " & ".join(f"Balloon~{j + 1}" for n in blocks for j in range(n))
    body = "\n".join(f"    {i} & " + " & ".join(_fmt(v) for v in r) + r" \\" for i, r in zip(ids, rows))
    return (
        "\\begin{table}[htbp]\n  \\centering\n"
        f"  \\caption{{Pull/push forces for each screw at {plan.config.press_n:g}\\,N press (negative = suction)}}\n"
        "  \\label{tab:pull_push_forces}\n"
        f"  \\begin{{tabular}}{{{cols}}}\n    \\toprule\n"
        f"    \\multirow{{2}}{{*}}{{Screw}} & {groups} \\\\\n    {''.join(rules)}\n"
        f"      & {sub} \\\\\n    \\midrule\n{body}\n    \\bottomrule\n  \\end{{tabular}}\n\\end{{table}}\n"
    )


def write_plan_folder(folder: Path, plan: Plan, created: str | None = None) -> dict[str, Any]:
    """Write plan.json and Table I (CSV, Markdown, LaTeX) into folder; return the plan dict."""
    data = plan_dict(plan, created)
    (folder / "plan.json").write_text(dumps(data), encoding="utf-8")
    (folder / "table1.csv").write_text(table1_csv(plan), encoding="utf-8")
    (folder / "table1.md").write_text(table1_markdown(plan), encoding="utf-8")
    (folder / "table1.tex").write_text(table1_latex(plan), encoding="utf-8")
    write_stage_ply(folder / "stages.ply", plan.record)
    return data
