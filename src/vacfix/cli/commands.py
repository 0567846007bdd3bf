"""The commands. Each reads and checks every input and takes its output folder before any work.

Order in every command: flags (already checked by the parser) -> small input
files (screws, cup, plan.json) -> the output folder's checks and lock -> the
mesh and the size checks -> the work -> one commit. Heavy modules (numpy,
trimesh, the pipeline, matplotlib, MuJoCo) are imported inside the commands,
so a bad flag or file is reported at once.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vacfix import __version__
from vacfix.cli.console import Console
from vacfix.cli.parser import (
    UsageError,
    access_from_args,
    config_from_args,
    density_warning,
    plan_config_from_args,
    sweep_check,
)
from vacfix.errors import MeshError, OutputError, PlanFileError
from vacfix.inputs.files import check_regular
from vacfix.inputs.safeyaml import did_you_mean
from vacfix.io.outdir import MARKER, TMP_TAG, OutputDir, check_interrupted

MESH_FLAG = "the MESH argument"


@dataclass
class Inputs:
    """The small inputs of a run, read and checked before any work."""

    screws: Any = None
    """The ScrewFile, if --screws was given."""
    cup: Any = None
    """The CupModel."""
    paths: list[Path] = field(default_factory=list)
    """Every input file (no output folder may hold one)."""


def read_inputs(args: argparse.Namespace, con: Console, mesh: str | Path | None) -> Inputs:
    """Check the mesh path, read the screw and cup files; warnings go to the console."""
    inp = Inputs()
    if mesh is not None:
        inp.paths.append(check_regular(mesh, "mesh file", MESH_FLAG, MeshError,
                                       missing=f"mesh file '{mesh}' not found: check the path"))
    from vacfix.inputs.cups import load_cup
    from vacfix.inputs.screws import load_screws, mass_warning

    if getattr(args, "screws", None):
        inp.screws = load_screws(args.screws)
        inp.paths.append(Path(args.screws))
        for w in inp.screws.warnings:
            con.warn(w)
    inp.cup = load_cup(getattr(args, "cup", "sgb10"))
    if str(getattr(args, "cup", "sgb10")).lower() != inp.cup.name.lower() or Path(str(args.cup)).is_file():
        inp.paths.append(Path(args.cup))
    for w in (mass_warning(args.mass, "--mass") if getattr(args, "mass", None) else None, density_warning(args)):
        if w:
            con.warn(w)
    return inp


def load_part(args: argparse.Namespace, mesh: str | Path, inp: Inputs, default_mass: float | None, con: Console) -> Any:
    """Load and pose the mesh (the first heavy step); print its warnings."""
    import numpy as np

    from vacfix.inputs.mesh import load_mesh
    from vacfix.inputs.screws import mass_warning

    check_interrupted()  # an interrupt swallowed during the imports
    mass = args.mass
    if mass is None and inp.screws is not None and inp.screws.mass_kg is not None:
        mass = inp.screws.mass_kg
    if mass is None:
        mass = default_mass
    transform = np.array(args.transform, dtype=float).reshape(4, 4) if args.transform else None
    con.progress(f"loading {mesh}")
    part = load_mesh(mesh, units=args.units, up=args.up, transform=transform, mass_kg=mass, com=args.com,
                     density_g_cm3=args.density)
    for w in part.warnings:
        con.warn(w)
    if part.mass_source == "volume":
        implausible = mass_warning(part.mass_kg, f"the mass from the mesh's volume and --density {args.density:g}")
        if implausible:
            con.warn(implausible + " (or check --units)")
    return part


def suggest_out(mesh: str | Path | None) -> str:
    """A name for a new output folder (for messages)."""
    return f"{Path(mesh).stem}-plan" if mesh else "vacfix-out"


def cmd_candidates(args: argparse.Namespace) -> int:
    from vacfix.cli.sizes import check_sizes, check_sizes_early

    con = Console(args.quiet)
    cfg = config_from_args(args)
    inp = read_inputs(args, con, args.mesh)
    check_sizes_early(args.mesh, args, cfg)
    with OutputDir(args.out, force=args.force, inputs=inp.paths, suggest=suggest_out(args.mesh)) as out:
        part = load_part(args, args.mesh, inp, None, con)
        check_sizes(part, cfg, inp.cup, con)
        from vacfix.candidates import find_candidates
        from vacfix.io.stages import candidates_dict, write_json, write_stage_ply

        record = find_candidates(part, cfg, inp.cup, progress=con.progress)
        with out.stage() as tmp:
            data = candidates_dict(record)
            data["mesh"] = {"source": part.source, "sha256": part.sha256, "units": part.units, "up": part.up}
            data["vacfix_version"] = __version__
            data["config"] = cfg.to_dict()
            write_json(tmp / "candidates.json", data)
            write_stage_ply(tmp / "stages.ply", record)
    from vacfix.report.summary import stage_table

    con.out(f"{part.source}: {len(part.mesh.faces):,} faces, mass {part.mass_kg:.3f} kg ({part.mass_source}), "
            f"COM ({', '.join(f'{v:.1f}' for v in part.com)}) mm ({part.com_source})")
    con.out(stage_table(record))
    con.out(f"wrote {Path(args.out) / 'candidates.json'} and stages.ply")
    return 0


def cmd_plan(args: argparse.Namespace, mesh_path: str | Path | None = None, default_mass: float | None = None) -> int:
    from vacfix.cli.sizes import check_sizes, check_sizes_early

    con = Console(args.quiet)
    cfg = plan_config_from_args(args, con.warn)
    mesh = mesh_path if mesh_path is not None else args.mesh
    if not args.screws:
        raise UsageError("vacfix plan needs --screws FILE (YAML, JSON or CSV with the screw positions)")
    inp = read_inputs(args, con, mesh)
    access = access_from_args(args, inp.cup)
    uset = read_uncertainty(args, cfg, inp, con)
    sweep_check(args, len(inp.screws.screws))
    check_sizes_early(mesh, args, cfg)
    with OutputDir(args.out, force=args.force, inputs=inp.paths, suggest=suggest_out(mesh)) as out:
        part = load_part(args, mesh, inp, default_mass, con)
        check_sizes(part, cfg, inp.cup, con)
        result, rob = make_plans(args, part, inp, cfg, access, uset, con)
        with out.stage() as tmp:
            written = write_plan_outputs(tmp, result, args.no_report, con, rob)
    from vacfix.report.summary import plan_summary

    for w in result.warnings[len(part.warnings):]:
        con.warn(w)
    con.out(plan_summary(result, args.out, written, rob))
    if getattr(args, "robust", False):
        return 0 if result.holds_all and rob is not None and rob.is_robust else 1
    return 0 if result.holds_all else 1


def read_uncertainty(args: argparse.Namespace, cfg: Any, inp: Inputs, con: Console) -> Any:
    """The uncertainty set of a plan, checked against the judge before any work (None: the plan is not assessed).

    The default set has its mu range widened to hold ``--mu``. With ``--robust``, ``--uncertainty`` or any uncertainty
    flag a bad set is an error naming the file or flag; without, a set the judge cannot take is a warning.
    """
    from vacfix.cli.parser import uncertainty_from_args, uncertainty_given
    from vacfix.errors import ConfigError
    from vacfix.robust.plan import check_uncertainty, fit_mu_range
    from vacfix.robust.uncertainty import UncertaintySet

    if getattr(args, "robust", False) or uncertainty_given(args):
        uset = uncertainty_from_args(args, fit_mu_range(UncertaintySet(), cfg.mu))  # a file's or --mu-range's range replaces it
        if getattr(args, "uncertainty", None):
            inp.paths.append(Path(args.uncertainty))
        try:
            check_uncertainty(uset, inp.cup, cfg)
        except ConfigError as exc:
            where = f"uncertainty file '{args.uncertainty}'" if getattr(args, "uncertainty", None) else "the uncertainty set"
            raise UsageError(f"{where}: {exc}") from None
        return uset
    uset = fit_mu_range(UncertaintySet(), cfg.mu)
    try:
        check_uncertainty(uset, inp.cup, cfg)
    except ConfigError as exc:
        con.warn(f"the plan is not assessed over the default uncertainty set: {exc}")
        return None
    return uset


def make_plans(args: argparse.Namespace, part: Any, inp: Inputs, cfg: Any, access: Any, uset: Any, con: Console) -> tuple[Any, Any]:
    """The plan (by its worst case with ``--robust``) and its robustness record (None when not assessed)."""
    import dataclasses

    from vacfix.pipeline import plan as make_plan
    from vacfix.robust.plan import assess_plan, plan_robust, robustness_warnings

    if getattr(args, "robust", False):
        return plan_robust(part, inp.screws.screws, uncertainty=uset, config=cfg, cup=inp.cup, access=access, progress=con.progress)
    result = make_plan(part, inp.screws.screws, config=cfg, cup=inp.cup, access=access, progress=con.progress)
    if uset is None:
        return result, None
    rob = assess_plan(result, uset, progress=con.progress)
    result = dataclasses.replace(result, warnings=(*result.warnings, *robustness_warnings(rob.chosen, rob.messages)),
                                 timings={**result.timings, "robust": rob.time_s})
    return result, rob


def write_plan_outputs(folder: Path, result: Any, no_report: bool, con: Console, robustness: Any = None) -> list[str]:
    """plan.json (with its robustness section when given) and stages.npz, Table I, stages.ply and (unless no_report)
    the figures, cell sheet and report.html, all drawn from the plan.json just written, as ``vacfix report`` draws them."""
    import numpy as np

    from vacfix.io.plan_file import read_plan, write_plan_files
    from vacfix.io.stages import write_stage_ply

    con.progress("writing plan.json and Table I")
    write_plan_files(folder, result, robustness=robustness)
    pf = read_plan(folder / "plan.json")
    write_table1(folder, pf)
    write_stage_ply(folder / "stages.ply", result.record)
    written = ["plan.json", pf.record_file, "table1.csv/.md/.tex", "stages.ply"]
    if not no_report:
        from vacfix.report import write_report_files

        con.progress("drawing the figures, the cell sheet and report.html")
        write_report_files(pf, folder, np.asarray(result.part.mesh.vertices), np.asarray(result.part.mesh.faces))
        written += ["figures", "cell_sheet.pdf", "report.html"]
    return written


def write_table1(folder: Path, pf: Any) -> None:
    """table1.csv, table1.md and table1.tex (the point model's forces, the paper's Table I)."""
    from vacfix.report.data import table1_data
    from vacfix.report.tables import table1_csv, table1_latex, table1_markdown

    ids, rows, blocks = table1_data(pf)
    press, f_max = float(pf.config.press_n), float(pf.cup.f_max_n)
    (folder / "table1.csv").write_text(table1_csv(ids, rows, blocks), encoding="utf-8")
    (folder / "table1.md").write_text(table1_markdown(ids, rows, blocks, press, f_max), encoding="utf-8")
    (folder / "table1.tex").write_text(table1_latex(ids, rows, blocks, press), encoding="utf-8")


def cmd_demo(args: argparse.Namespace) -> int:
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS

    args.screws = args.screws or str(CASING_SCREWS)
    return cmd_plan(args, mesh_path=CASING_MESH, default_mass=CASING_MASS_KG)


def cmd_batch(args: argparse.Namespace) -> int:
    """Every part of a catalogue on Dask (vacfix.batch.run_batch); the run's options are every part's defaults."""
    import sys

    from vacfix.batch import ProgressBar, run_batch
    from vacfix.batch.summary import result_text

    con = Console(args.quiet)
    cfg = plan_config_from_args(args, con.warn)
    bar = None if args.quiet else ProgressBar(sys.stderr)
    try:
        result = run_batch(args.catalog, args.out, config=cfg, cup=args.cup, report=not args.no_report, workers=args.workers,
                           scheduler=args.scheduler, force=args.force, progress=bar)
    except BaseException as exc:
        if bar is not None:
            bar.close()
        if not isinstance(exc, Exception):  # Ctrl-C, SIGTERM
            con.warn("batch stopped: every part finished so far is kept (summary.csv lists them); run the same command "
                     "again to continue")
        raise
    for w in result.warnings:
        con.warn(w)
    con.out(result_text(list(result.rows), args.out, result.elapsed_s, result.workers))
    return result.exit_code


# --- commands on a plan -----------------------------------------------------------------


def plan_file_of(arg: str) -> Path:
    """plan.json from a file or folder argument (a regular file of at most 256 MB)."""
    p = Path(arg)
    if p.is_dir():
        p = p / "plan.json"
        if not p.exists():
            raise PlanFileError(f"'{arg}' holds no plan.json: run `vacfix plan` first, or give the plan.json's path")
    return check_regular(p, "plan file", "PLAN", PlanFileError, limit=256 << 20,
                         missing=f"plan file '{p}' not found: run `vacfix plan` first, or check the path")


def read_plan(args: argparse.Namespace) -> tuple[Path, Any]:
    """The plan file and the typed, checked plan (PlanFileError names the damaged field)."""
    plan_file = plan_file_of(args.plan)
    if getattr(args, "mesh", None):
        check_regular(args.mesh, "mesh file", "--mesh", PlanFileError)
    from vacfix.io.plan_file import read_plan as read  # imports the planner: after the cheap checks

    pf = read(plan_file)
    pf.load_record()  # stages.npz checked too (present, the plan's, the right lengths) before any work
    return plan_file, pf


def plan_mesh(pf: Any, args: argparse.Namespace) -> Any:
    from vacfix.report import load_plan_mesh

    check_interrupted()
    return load_plan_mesh(pf, args.mesh)


def copy_plan(pf: Any, folder: Path) -> None:
    """plan.json and its stage record, into a new output folder."""
    shutil.copy2(pf.path, folder / "plan.json")
    shutil.copy2(pf.path.parent / pf.record_file, folder / pf.record_file)


def plan_inputs(args: argparse.Namespace, plan_file: Path, pf: Any) -> list[Path]:
    """The files a command on a plan reads: no output folder may hold them."""
    paths = [plan_file, plan_file.parent / pf.record_file]
    for p in (args.mesh, pf.mesh.source):
        if isinstance(p, str) and p:
            paths.append(Path(p))
    return paths


def target_of(args: argparse.Namespace, plan_file: Path) -> tuple[Path, bool]:
    """The output folder and whether it is the plan's own (then files are added, nothing replaced)."""
    if not args.out:
        return plan_file.parent, True
    out = Path(args.out)
    return out, os.path.realpath(out) == os.path.realpath(plan_file.parent)


def _sim_data(folder: Path, con: Console) -> Any:
    path = folder / "sim.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        con.warn(f"ignored '{path}' ({exc}): report.html is drawn without the MuJoCo check")
        return None


def cmd_report(args: argparse.Namespace) -> int:
    con = Console(args.quiet)
    plan_file, pf = read_plan(args)
    out_dir, same = target_of(args, plan_file)
    with OutputDir(out_dir, force=args.force, inputs=plan_inputs(args, plan_file, pf), mode="update" if same else "replace") as out:
        vertices, faces = plan_mesh(pf, args)
        sim = _sim_data(plan_file.parent, con)
        from vacfix.report import write_report_files

        with out.stage() as tmp:
            if not same:
                copy_plan(pf, tmp)
                write_table1(tmp, pf)
            con.progress("drawing the figures, the cell sheet and report.html")
            paths = write_report_files(pf, tmp, vertices, faces, sim)
    con.out(f"wrote {len(paths)} files into {out_dir} (report.html, figures, cell sheet)")
    return 0


def screw_of(pf: Any, wanted: str | None) -> Any:
    """The plan's screw with id ``wanted`` (None: none asked for); a typo names the nearest id."""
    if wanted is None:
        return None
    for s in pf.screws:
        if str(s.id) == wanted:
            return s
    ids = [str(s.id) for s in pf.screws]
    raise UsageError(f"--screw {wanted!r} is not a screw of this plan{did_you_mean(wanted, ids)}: its screws are "
                     f"{', '.join(ids[:12])}{' ...' if len(ids) > 12 else ''}")


def cmd_simulate(args: argparse.Namespace) -> int:
    from vacfix.cli.simulate import run_simulation

    con = Console(args.quiet)
    plan_file, pf = read_plan(args)
    screw = screw_of(pf, args.screw)
    from vacfix.cli.simulate import simulate_uncertainty

    uset = simulate_uncertainty(args, pf)
    from vacfix.sim.scene import require_mujoco

    require_mujoco()
    out_dir, same = target_of(args, plan_file)
    inputs = plan_inputs(args, plan_file, pf) + ([Path(args.uncertainty)] if getattr(args, "uncertainty", None) else [])
    with OutputDir(out_dir, force=args.force, inputs=inputs, mode="update" if same else "replace") as out:
        mesh = plan_mesh(pf, args)
        text = run_simulation(args, con, pf, mesh, screw, out, copy=not same, uset=uset)
    con.out(text)
    con.out(f"wrote {out_dir / 'sim.json'} and sim.md")
    return 0


def configuration_n(pf: Any, n: int | None) -> int | None:
    """--n checked against the plan's configurations."""
    have = sorted(int(k) for k, v in pf.configurations.items() if v is not None)
    if n is not None and n not in have:
        raise UsageError(f"--n {n}: this plan has no {n}-module configuration; it has "
                         f"{', '.join(map(str, have)) or 'none'}: pass one of those, or leave --n out")
    return n


def cmd_export_mjcf(args: argparse.Namespace) -> int:
    con = Console(args.quiet)
    plan_file, pf = read_plan(args)
    n = configuration_n(pf, args.n)
    out = Path(args.out) if args.out else plan_file.parent / "scene.xml"
    folder = out.parent
    if not folder.is_dir():
        raise OutputError(f"--out '{out}': the folder '{folder}' does not exist: create it first, or choose another --out")
    if out.is_dir():
        raise OutputError(f"--out '{out}' is a folder: give the MJCF file's name, e.g. {out / 'scene.xml'}")
    mesh_name = out.with_suffix(".part.stl").name
    owned = (folder / MARKER).is_file()
    if not owned and not args.force:
        taken = [p.name for p in (out, folder / mesh_name) if os.path.lexists(p)]
        if taken:
            raise OutputError(f"'{folder}' already holds {', '.join(taken)}: pass --force to overwrite, or choose another --out")
    mesh = plan_mesh(pf, args)
    from vacfix.cli.simulate import write_scene

    if owned:
        with OutputDir(folder, mode="update", inputs=[plan_file]) as od, od.stage() as tmp:
            loads = write_scene(pf, n, mesh, tmp / out.name, mesh_name)
    else:
        loads = _write_beside(folder, out.name, lambda tmp: write_scene(pf, n, mesh, tmp / out.name, mesh_name), [out.name, mesh_name])
    con.out(f"wrote {out} and {mesh_name}" + ("" if loads else " (MuJoCo is not installed: pip install 'vacfix[sim]' to run it)")
            + f"; view it with: python -m mujoco.viewer --mjcf={out}")
    return 0


def _write_beside(folder: Path, name: str, write: Any, names: list[str]) -> Any:
    """Write files into a temporary folder beside them, then rename each into place."""
    for p in folder.glob(f".{name}{TMP_TAG}*"):  # left by a killed run
        if (p / MARKER).is_file():
            shutil.rmtree(p, ignore_errors=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}{TMP_TAG}", dir=folder))
    try:
        (tmp / MARKER).write_text("temporary folder of vacfix export-mjcf\n", encoding="utf-8")
        result = write(tmp)
        check_interrupted()
        for n in reversed(names):  # the mesh first, so the scene never names a missing mesh
            os.replace(tmp / n, folder / n)
        return result
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def safe_name(text: str) -> str:
    """A file-name-safe form of a screw id."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text)[:60] or "_"
