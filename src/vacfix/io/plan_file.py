"""plan.json (schema version 2) and the stage record beside it: the writer and the one typed reader.

plan.json holds what a person or a program reads: the inputs echoed (mesh
hash, parameters, versions), the stage counts, each best configuration with
its placement and the verdicts of all three models per screw, and the plan.
The stage record (every sampled point, its normal and the stage that dropped
it, and the candidates' cup seats) is a compressed numpy file, ``stages.npz``,
that plan.json names with its SHA-256; ``vacfix report`` redraws everything
from the two.

Every consumer (report, simulate, export-mjcf, the CLI, the batch runner)
reads a plan through :func:`read_plan`, which checks the schema, the
version, every field's type and the arrays' lengths against each other
before anything uses them, and names the field that is wrong.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import io
import json
import math
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix import __version__
from vacfix.candidates.raycast import GridSpec
from vacfix.candidates.record import KEPT, STAGES, StageRecord
from vacfix.candidates.seat import Seats
from vacfix.config import Config
from vacfix.errors import ConfigError, CupModelError, PlanFileError, ScrewFileError
from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.results import Configuration, ModelVerdict, Module, Plan, ScrewVerdict
from vacfix.robust.plan import MODES, Robustness
from vacfix.robust.polygon import ComPolygon
from vacfix.robust.uncertainty import GROUPS, uncertainty_from_dict
from vacfix.robust.worst import RobustAssessment, RobustScrew
from vacfix.search.exact import SearchOutcome

SCHEMA = "vacfix.plan"
SCHEMA_VERSION = 2
STAGES_FILE = "stages.npz"


# --- writing -----------------------------------------------------------------------------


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


# --- reading -------------------------------------------------------------------------------


class _Fields:
    """Typed access to a JSON object that names the path of whatever is wrong."""

    def __init__(self, data: Any, path: str, source: str) -> None:
        if not isinstance(data, dict):
            raise PlanFileError(f"'{source}': {path or 'the file'} must be an object, got {type(data).__name__}: the file is damaged or "
                                "not a vacfix plan; re-run `vacfix plan`")
        self.data, self.path, self.source = data, path, source

    def _where(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str, what: str) -> PlanFileError:
        return PlanFileError(f"'{self.source}': field {self._where(key)} {what}: the file is damaged or edited; re-run `vacfix plan`")

    def get(self, key: str) -> Any:
        if key not in self.data:
            raise self.fail(key, "is missing")
        return self.data[key]

    def obj(self, key: str) -> _Fields:
        return _Fields(self.get(key), self._where(key), self.source)

    def opt_obj(self, key: str) -> _Fields | None:
        v = self.get(key)
        return None if v is None else _Fields(v, self._where(key), self.source)

    def str_(self, key: str) -> str:
        v = self.get(key)
        if not isinstance(v, str):
            raise self.fail(key, f"must be text, got {v!r:.60}")
        return v

    def bool_(self, key: str) -> bool:
        v = self.get(key)
        if not isinstance(v, bool):
            raise self.fail(key, f"must be true or false, got {v!r:.60}")
        return v

    def int_(self, key: str, lo: int | None = None) -> int:
        v = self.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or (lo is not None and v < lo):
            raise self.fail(key, f"must be an integer{'' if lo is None else f' >= {lo}'}, got {v!r:.60}")
        return v

    def num(self, key: str, none: float | None = None) -> float:
        """A number; None (JSON null) maps to ``none`` when given (e.g. inf for 'never')."""
        v = self.get(key)
        if v is None and none is not None:
            return none
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(key, f"must be a finite number, got {v!r:.60}")
        return float(v)

    def array(self, key: str, shape: tuple[int | None, ...], none: float | None = None) -> NDArray[np.float64]:
        v = self.get(key)
        try:
            arr = np.array(v, dtype=object)
            missing = np.frompyfunc(lambda x: x is None, 1, 1)(arr).astype(bool)
            arr = np.where(missing, none if none is not None else np.nan, arr).astype(np.float64)
        except (TypeError, ValueError):
            raise self.fail(key, "must be an array of numbers") from None
        if arr.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
            want = " x ".join("n" if s is None else str(s) for s in shape)
            raise self.fail(key, f"must have shape {want}, got {' x '.join(map(str, arr.shape)) or 'a scalar'}")
        if not np.all(np.isfinite(arr) | (np.isinf(arr) & (none is not None))):
            raise self.fail(key, "holds a value that is not a finite number")
        return arr

    def list_(self, key: str) -> list[Any]:
        v = self.get(key)
        if not isinstance(v, list):
            raise self.fail(key, f"must be a list, got {type(v).__name__}")
        return v


@dataclass(frozen=True)
class MeshInfo:
    """The mesh a plan was made from."""

    source: str
    sha256: str
    units: str
    up: str
    transform: NDArray[np.float64]
    """(4, 4) file -> posed frame."""
    n_faces: int
    watertight: bool
    bounds: NDArray[np.float64]
    """(2, 3) posed bounds (mm)."""


@dataclass(frozen=True)
class PlanFile:
    """A plan.json, checked and typed; what every consumer reads."""

    path: Path
    """The plan.json file."""
    created_utc: str
    software: dict[str, str]
    mesh: MeshInfo
    mass_kg: float
    mass_source: str
    com: NDArray[np.float64]
    """(3,) COM (mm)."""
    com_source: str
    screws: tuple[Screw, ...]
    cup: CupModel
    config: Config
    counts: dict[str, int]
    count_table: list[dict[str, Any]]
    grid: GridSpec
    record_file: str
    record_sha256: str
    n_points: int
    judge: str
    configurations: dict[int, Configuration | None]
    sweep: NDArray[np.float64]
    chosen_n: int | None
    holds_all: bool
    proven: bool
    warnings: tuple[str, ...]
    timings: dict[str, float] = field(default_factory=dict)
    access_settings: dict[str, Any] | None = None
    """inputs.access: the module solids, the table and the tool (as written)."""
    access_stage: dict[str, Any] | None = None
    """stages.access: what the per-candidate access checks dropped, and each screw's tool path against the part."""
    robustness: Robustness | None = None
    """The plan over the uncertainty set (None: a plan.json written without it)."""

    @property
    def chosen(self) -> Configuration | None:
        """The configuration to deploy."""
        return None if self.chosen_n is None else self.configurations.get(self.chosen_n)

    def load_record(self) -> tuple[StageRecord, Seats]:
        """The stage record and the candidates' seats from stages.npz, checked against plan.json."""
        return read_stages(self.path.parent / self.record_file, self)


def _screw(f: _Fields, screws_by_id: dict[str, Screw], judge: str, n: int) -> ScrewVerdict:
    sid = f.str_("id")
    if sid not in screws_by_id:
        raise f.fail("id", f"names screw {sid!r}, which is not among inputs.screws")

    def verdict(key: str) -> ModelVerdict:
        v = f.obj(key)
        return ModelVerdict(v.bool_("holds"), v.num("threshold_n", none=math.inf), v.str_("limit"))

    return ScrewVerdict(
        screw=screws_by_id[sid], judge=judge, compliance=verdict("compliance"), lp=verdict("lp"), point=verdict("point"),
        cup_forces=f.array("cup_forces_n", (n,)), point_forces=f.array("point_forces_n", (n,)),
        residual_force=f.num("residual_force_n"), residual_moment=f.num("residual_moment_nmm"), in_equilibrium=f.bool_("in_equilibrium"),
        displacement_mm=f.num("displacement_mm"), tilt_deg=f.num("tilt_deg"),
    )


def _configuration(f: _Fields, key: int, screws: tuple[Screw, ...], judge: str, n_points: int) -> Configuration:
    n = f.int_("n", lo=1)
    if n != key:
        raise f.fail("n", f"is {n} but the entry is configurations.{key}")
    s = len(screws)
    idx = f.array("record_index", (n,))
    if np.any(idx < 0) or np.any(idx >= n_points) or np.any(idx != np.round(idx)):
        raise f.fail("record_index", f"must hold indices into the stage record's {n_points:,} points")
    srch = f.obj("search")
    counts = srch.get("counts")
    if not isinstance(counts, dict) or not all(isinstance(v, int) and not isinstance(v, bool) for v in counts.values()):
        raise srch.fail("counts", "must map names to integers")
    mods = []
    for k, m in enumerate(f.list_("modules")):
        mf = _Fields(m, f"{f.path}.modules[{k}]", f.source)
        normal = mf.array("normal", (3,))
        mods.append(Module(id=mf.int_("id", lo=1), x=mf.num("x_mm"), y=mf.num("y_mm"), contact_z=mf.num("contact_z_mm"),
                           normal=(float(normal[0]), float(normal[1]), float(normal[2])), tilt_deg=mf.num("tilt_deg"),
                           seat_flatness_mm=mf.num("seat_flatness_mm"), extension_mm=mf.num("extension_mm"), candidate=mf.int_("candidate", lo=0)))
    if len(mods) != n:
        raise f.fail("modules", f"has {len(mods)} entries for {n} modules")
    by_id = {x.id: x for x in screws}
    verdicts = tuple(_screw(_Fields(v, f"{f.path}.screws[{k}]", f.source), by_id, judge, n) for k, v in enumerate(f.list_("screws")))
    if [v.screw.id for v in verdicts] != [x.id for x in screws]:
        raise f.fail("screws", f"must list the {s} screws of inputs.screws in order")
    config = idx.astype(np.int64)
    access = f.data.get("access")
    if access is not None and not isinstance(access, dict):
        raise f.fail("access", "must be an object or null")
    return Configuration(
        n=n, record_index=config, points=f.array("points", (n, 3)), normals=f.array("normals", (n, 3)), margin=f.num("margin_mm"),
        table_z_mm=f.num("table_z_mm"), modules=tuple(mods), verdicts=verdicts,
        point_alpha=f.array("point_alpha", (s, n)), point_beta=f.array("point_beta", (s, n)),
        cup_alpha=f.array("cup_alpha", (s, n)), cup_beta=f.array("cup_beta", (s, n)),
        search=SearchOutcome(n=n, config=config, worst=srch.num("worst_n", none=math.inf), margin=srch.num("margin_mm"),
                             bound=srch.num("bound_n", none=math.inf), proven=srch.bool_("proven"), time_s=srch.num("time_s"),
                             counts=dict(counts)),
        access=access,
    )


def _typed(kind: type, data: dict[str, Any], f: _Fields, key: str) -> Any:
    try:
        return kind(**data)
    except (TypeError, ConfigError, CupModelError, ScrewFileError) as exc:
        raise f.fail(key, f"is not valid ({str(exc).splitlines()[0][:160]})") from None


def read_plan(path: str | Path) -> PlanFile:
    """Read and check a plan.json (or the folder holding it).

    Raises:
        PlanFileError: missing, unreadable, another schema or version, or a
            damaged field (named, with the fix).
    """
    p = Path(path)
    if p.is_dir():
        p = p / "plan.json"
    if not p.exists():
        raise PlanFileError(f"plan file '{p}' not found: run `vacfix plan` first, or check the path")
    if not p.is_file():
        raise PlanFileError(f"'{p}' is not a regular file: give the plan.json that vacfix wrote")
    if p.stat().st_size > 64 << 20:
        raise PlanFileError(f"'{p}' is {p.stat().st_size:,} bytes, far more than any plan.json: give the plan.json that vacfix wrote")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise PlanFileError(f"'{p}' is not a readable JSON plan ({str(exc).splitlines()[0][:160]}): re-run `vacfix plan`") from None
    src = str(p)
    top = _Fields(data, "", src)
    if data.get("schema") != SCHEMA:
        raise PlanFileError(f"'{p}' is not a vacfix plan (no \"schema\": \"{SCHEMA}\"): give the plan.json that vacfix wrote")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise PlanFileError(f"'{p}' has plan schema version {version!r}, but this vacfix ({__version__}) reads version {SCHEMA_VERSION}: "
                            "re-run `vacfix plan` on the part to regenerate it")
    inputs = top.obj("inputs")
    mesh = inputs.obj("mesh")
    part = inputs.obj("part")
    screws = tuple(_typed(Screw, {"id": sf.str_("id"), "position": sf.array("position", (3,)), "axis": sf.array("axis", (3,)),
                                  "torque": sf.num("torque")}, sf, "")
                   for sf in (_Fields(x, f"inputs.screws[{k}]", src) for k, x in enumerate(inputs.list_("screws"))))
    if not screws:
        raise inputs.fail("screws", "is empty")
    if len({s.id for s in screws}) != len(screws):
        raise inputs.fail("screws", "has two screws with the same id")
    cup = _typed(CupModel, inputs.obj("cup").data, inputs, "cup")
    cfg_data = {k: v for k, v in inputs.obj("config").data.items() if k in {f.name for f in dataclasses.fields(Config)}}
    config = _typed(Config, cfg_data, inputs, "config")
    stages = top.obj("stages")
    rec = stages.obj("record")
    grid = stages.obj("grid")
    n_points = rec.int_("n_points", lo=0)
    counts = stages.get("counts")
    if not isinstance(counts, dict) or not all(isinstance(v, int) and not isinstance(v, bool) for v in counts.values()):
        raise stages.fail("counts", "must map P0 .. P4 to integers")
    if counts.get("P0") != n_points:
        raise stages.fail("counts", f"says P0 = {counts.get('P0')!r} but stages.record.n_points = {n_points}")
    judge = top.str_("judge")
    if judge not in ("compliance", "point"):
        raise top.fail("judge", "must be 'compliance' or 'point'")
    configs: dict[int, Configuration | None] = {}
    cfs = top.obj("configurations")
    for key, value in cfs.data.items():
        if not (isinstance(key, str) and key.isdigit() and 1 <= int(key) <= 4):
            raise cfs.fail(key, "is not a number of modules (1-4)")
        configs[int(key)] = None if value is None else _configuration(_Fields(value, f"configurations.{key}", src), int(key), screws, judge,
                                                                        n_points)
    pl = top.obj("plan")
    chosen = pl.get("n")
    if chosen is not None and (isinstance(chosen, bool) or not isinstance(chosen, int) or configs.get(chosen) is None):
        raise pl.fail("n", f"is {chosen!r}, which names no configuration in the file")
    warnings = top.list_("warnings")
    if not all(isinstance(w, str) for w in warnings):
        raise top.fail("warnings", "must be a list of text")
    timings = top.get("timings_s")
    return PlanFile(
        path=p, created_utc=top.str_("created_utc"), software={k: str(v) for k, v in top.obj("software").data.items()},
        mesh=MeshInfo(source=mesh.str_("source"), sha256=mesh.str_("sha256"), units=mesh.str_("units"), up=mesh.str_("up"),
                      transform=mesh.array("transform", (4, 4)), n_faces=mesh.int_("n_faces", lo=1), watertight=mesh.bool_("watertight"),
                      bounds=mesh.array("bounds_mm", (2, 3))),
        mass_kg=part.num("mass_kg"), mass_source=part.str_("mass_source"), com=part.array("com_mm", (3,)), com_source=part.str_("com_source"),
        screws=screws, cup=cup, config=config, counts=dict(counts), count_table=stages.list_("table"),
        grid=GridSpec(grid.num("x0"), grid.num("y0"), grid.num("step"), grid.int_("nx", lo=1), grid.int_("ny", lo=1)),
        record_file=rec.str_("file"), record_sha256=rec.str_("sha256"), n_points=n_points, judge=judge, configurations=configs,
        sweep=top.array("sweep_press_n", (None,)), chosen_n=chosen, holds_all=pl.bool_("holds_all"), proven=pl.bool_("proven"),
        warnings=tuple(warnings), timings=dict(timings) if isinstance(timings, dict) else {},
        access_settings=_opt_dict(inputs, "access"), access_stage=_opt_dict(stages, "access"),
        robustness=read_robustness(top, screws, configs),
    )


# --- the robustness section ----------------------------------------------------------------


def _press(f: _Fields, key: str) -> float:
    """A press (N) that may be null ('never')."""
    v = f.get(key)
    if v is None:
        return math.inf
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise f.fail(key, f"must be a press >= 0 in N or null ('never'), got {v!r:.60}")
    return float(v)


def _polygon(f: _Fields | None) -> ComPolygon | None:
    if f is None:
        return None
    dirs = f.array("directions", (None, 2))
    radius = f.array("radius_mm", (dirs.shape[0],), none=math.inf)
    if np.any(radius < 0):
        raise f.fail("radius_mm", "must hold distances >= 0")
    others = f.str_("others")
    if others not in ("worst", "nominal"):
        raise f.fail("others", "must be 'worst' or 'nominal'")
    return ComPolygon(com_xy=f.array("com_xy_mm", (2,)), directions=dirs, radius_mm=radius, com_scale=_press(f, "com_scale"),
                      others=others, tol_mm=f.num("tol_mm"))


def _assessment(f: _Fields, screws: tuple[Screw, ...]) -> RobustAssessment:
    try:
        uset = uncertainty_from_dict(f.obj("uncertainty").data, "uncertainty")
    except ConfigError as exc:
        raise f.fail("uncertainty", f"is not valid ({str(exc)[:160]})") from None
    kind = f.str_("judge")
    if kind not in ("compliance", "point"):
        raise f.fail("judge", "must be 'compliance' or 'point'")
    press = f.num("press_n")
    rows = []
    for k, x in enumerate(f.list_("screws")):
        sf = _Fields(x, f"{f.path}.screws[{k}]", f.source)
        by = sf.obj("by_group_n")
        if any(g not in GROUPS for g in by.data):
            raise sf.fail("by_group_n", f"names a group outside {', '.join(GROUPS)}")
        rows.append(RobustScrew(id=sf.str_("id"), nominal_n=_press(sf, "nominal_threshold_n"), nominal_limit=sf.str_("nominal_limit"),
                                worst_n=_press(sf, "worst_threshold_n"), worst_limit=sf.str_("worst_limit"), upper_n=_press(sf, "worst_found_n"),
                                driver=sf.str_("driver"), by_group={g: _press(by, g) for g in by.data}, worst_case=dict(sf.obj("worst_case").data),
                                press_n=press))
    if [r.id for r in rows] != [s.id for s in screws]:
        raise f.fail("screws", f"must list the {len(screws)} screws of inputs.screws in order")
    notes = f.list_("notes")
    if not all(isinstance(t, str) for t in notes):
        raise f.fail("notes", "must be a list of text")
    return RobustAssessment(kind=kind, press_n=press, uncertainty=uset, screws=tuple(rows), samples=dict(f.obj("samples").data),
                            polygon=_polygon(f.opt_obj("polygon")), polygon_nominal=_polygon(f.opt_obj("polygon_nominal")),
                            time_s=f.num("time_s"), notes=tuple(notes))


def _n_key(f: _Fields, key: str) -> int:
    if not (isinstance(key, str) and key.isdigit() and 1 <= int(key) <= 4):
        raise f.fail(key, "is not a number of modules (1-4)")
    return int(key)


def _opt_n(f: _Fields, key: str) -> int | None:
    v = f.get(key)
    if v is not None and (isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4):
        raise f.fail(key, f"must be a number of modules (1-4) or null, got {v!r:.60}")
    return v


def read_robustness(top: _Fields, screws: tuple[Screw, ...], configs: dict[int, Configuration | None]) -> Robustness | None:
    """plan.json's optional ``robustness`` section, checked (None when the file has none)."""
    if top.data.get("robustness") is None:
        return None
    f = top.obj("robustness")
    mode = f.str_("mode")
    if mode not in MODES:
        raise f.fail("mode", f"must be one of {', '.join(MODES)}")
    try:
        uset = uncertainty_from_dict(f.obj("uncertainty").data, "uncertainty")
    except ConfigError as exc:
        raise f.fail("uncertainty", f"is not valid ({str(exc)[:160]})") from None
    cf = f.obj("configurations")
    assessments: dict[int, RobustAssessment | None] = {}
    for key, value in cf.data.items():
        n = _n_key(cf, key)
        if n not in configs:
            raise cf.fail(key, "names a configuration the plan does not have")
        assessments[n] = None if value is None else _assessment(_Fields(value, f"{cf.path}.{key}", cf.source), screws)
    chosen_n = _opt_n(f, "chosen_n")
    nominal = None
    points = None
    nf = f.opt_obj("nominal")
    if nf is not None:
        nominal = _assessment(nf, screws)
        if nf.get("points") is not None:
            points = nf.array("points", (None, 3))
    searches = f.obj("searches")
    for key in searches.data:
        _n_key(searches, key)
        searches.obj(key)
    messages = f.list_("messages")
    if not all(isinstance(t, str) for t in messages):
        raise f.fail("messages", "must be a list of text")
    return Robustness(uncertainty=uset, mode=mode, assessments=assessments, chosen_n=chosen_n, robust_n=_opt_n(f, "robust_n"),
                      nominal_n=_opt_n(f, "nominal_n"), nominal=nominal, nominal_points=points, messages=tuple(messages),
                      searches={int(k): dict(v) for k, v in searches.data.items()}, time_s=f.num("time_s"))


def _opt_dict(f: _Fields, key: str) -> dict[str, Any] | None:
    v = f.data.get(key)
    if v is not None and not isinstance(v, dict):
        raise f.fail(key, "must be an object or null")
    return v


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
