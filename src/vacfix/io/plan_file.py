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
import json
from pathlib import Path
from typing import Any

from vacfix import __version__
from vacfix.candidates.raycast import GridSpec
from vacfix.config import Config
from vacfix.errors import PlanFileError
from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.io.plan_configs import _configuration
from vacfix.io.plan_fields import _Fields, _opt_dict, _typed
from vacfix.io.plan_record import STAGES_FILE, read_stages
from vacfix.io.plan_robust import read_robustness
from vacfix.io.plan_types import SCHEMA, SCHEMA_VERSION, MeshInfo, PlanFile
from vacfix.io.plan_write import configuration_dict, dumps, plan_dict, stage_arrays, stages_bytes, write_plan_files
from vacfix.results import Configuration

__all__ = [
    "SCHEMA", "SCHEMA_VERSION", "STAGES_FILE", "MeshInfo", "PlanFile",
    "configuration_dict", "dumps", "plan_dict", "read_plan", "read_robustness", "read_stages", "stage_arrays",
    "stages_bytes", "write_plan_files",
]


def _load(p: Path) -> Any:
    """plan.json's parsed JSON, after the checks that it is a plan-sized regular file."""
    if not p.exists():
        raise PlanFileError(f"plan file '{p}' not found: run `vacfix plan` first, or check the path")
    if not p.is_file():
        raise PlanFileError(f"'{p}' is not a regular file: give the plan.json that vacfix wrote")
    if p.stat().st_size > 64 << 20:
        raise PlanFileError(f"'{p}' is {p.stat().st_size:,} bytes, far more than any plan.json: give the plan.json that vacfix wrote")
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise PlanFileError(f"'{p}' is not a readable JSON plan ({str(exc).splitlines()[0][:160]}): re-run `vacfix plan`") from None


def _top(p: Path, data: Any) -> _Fields:
    """The file's top object, once its schema and version are this vacfix's."""
    top = _Fields(data, "", str(p))
    if data.get("schema") != SCHEMA:
        raise PlanFileError(f"'{p}' is not a vacfix plan (no \"schema\": \"{SCHEMA}\"): give the plan.json that vacfix wrote")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise PlanFileError(f"'{p}' has plan schema version {version!r}, but this vacfix ({__version__}) reads version {SCHEMA_VERSION}: "
                            "re-run `vacfix plan` on the part to regenerate it")
    return top


def _screws(inputs: _Fields) -> tuple[Screw, ...]:
    """inputs.screws: at least one, ids unique."""
    src = inputs.source
    screws = tuple(_typed(Screw, {"id": sf.str_("id"), "position": sf.array("position", (3,)), "axis": sf.array("axis", (3,)),
                                  "torque": sf.num("torque")}, sf, "")
                   for sf in (_Fields(x, f"inputs.screws[{k}]", src) for k, x in enumerate(inputs.list_("screws"))))
    if not screws:
        raise inputs.fail("screws", "is empty")
    if len({s.id for s in screws}) != len(screws):
        raise inputs.fail("screws", "has two screws with the same id")
    return screws


def _counts(stages: _Fields, n_points: int) -> dict[str, Any]:
    """stages.counts: integers per stage, P0 being the stage record's number of points."""
    counts = stages.get("counts")
    if not isinstance(counts, dict) or not all(isinstance(v, int) and not isinstance(v, bool) for v in counts.values()):
        raise stages.fail("counts", "must map P0 .. P4 to integers")
    if counts.get("P0") != n_points:
        raise stages.fail("counts", f"says P0 = {counts.get('P0')!r} but stages.record.n_points = {n_points}")
    return counts


def _configurations(top: _Fields, screws: tuple[Screw, ...], judge: str, n_points: int) -> dict[int, Configuration | None]:
    """configurations: one entry (or null) per number of modules, 1-4."""
    configs: dict[int, Configuration | None] = {}
    cfs = top.obj("configurations")
    for key, value in cfs.data.items():
        if not (isinstance(key, str) and key.isdigit() and 1 <= int(key) <= 4):
            raise cfs.fail(key, "is not a number of modules (1-4)")
        configs[int(key)] = None if value is None else _configuration(_Fields(value, f"configurations.{key}", top.source), int(key), screws,
                                                                        judge, n_points)
    return configs


def _mesh(mesh: _Fields) -> MeshInfo:
    """inputs.mesh as a MeshInfo."""
    return MeshInfo(source=mesh.str_("source"), sha256=mesh.str_("sha256"), units=mesh.str_("units"), up=mesh.str_("up"),
                    transform=mesh.array("transform", (4, 4)), n_faces=mesh.int_("n_faces", lo=1), watertight=mesh.bool_("watertight"),
                    bounds=mesh.array("bounds_mm", (2, 3)))


def read_plan(path: str | Path) -> PlanFile:
    """Read and check a plan.json (or the folder holding it).

    Raises:
        PlanFileError: missing, unreadable, another schema or version, or a
            damaged field (named, with the fix).
    """
    p = Path(path)
    if p.is_dir():
        p = p / "plan.json"
    top = _top(p, _load(p))
    inputs = top.obj("inputs")
    mesh = inputs.obj("mesh")
    part = inputs.obj("part")
    screws = _screws(inputs)
    cup = _typed(CupModel, inputs.obj("cup").data, inputs, "cup")
    cfg_data = {k: v for k, v in inputs.obj("config").data.items() if k in {f.name for f in dataclasses.fields(Config)}}
    config = _typed(Config, cfg_data, inputs, "config")
    stages = top.obj("stages")
    rec = stages.obj("record")
    grid = stages.obj("grid")
    n_points = rec.int_("n_points", lo=0)
    counts = _counts(stages, n_points)
    judge = top.str_("judge")
    if judge not in ("compliance", "point"):
        raise top.fail("judge", "must be 'compliance' or 'point'")
    configs = _configurations(top, screws, judge, n_points)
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
        mesh=_mesh(mesh),
        mass_kg=part.num("mass_kg"), mass_source=part.str_("mass_source"), com=part.array("com_mm", (3,)), com_source=part.str_("com_source"),
        screws=screws, cup=cup, config=config, counts=dict(counts), count_table=stages.list_("table"),
        grid=GridSpec(grid.num("x0"), grid.num("y0"), grid.num("step"), grid.int_("nx", lo=1), grid.int_("ny", lo=1)),
        record_file=rec.str_("file"), record_sha256=rec.str_("sha256"), n_points=n_points, judge=judge, configurations=configs,
        sweep=top.array("sweep_press_n", (None,)), chosen_n=chosen, holds_all=pl.bool_("holds_all"), proven=pl.bool_("proven"),
        warnings=tuple(warnings), timings=dict(timings) if isinstance(timings, dict) else {},
        access_settings=_opt_dict(inputs, "access"), access_stage=_opt_dict(stages, "access"),
        robustness=read_robustness(top, screws, configs),
    )
