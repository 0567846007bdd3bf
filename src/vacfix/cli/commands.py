"""The commands. Each reads and checks every input and takes its output folder before any work.

Order in every command: flags (already checked by the parser) -> small input
files (screws, cup, plan.json) -> the output folder's checks and lock -> the
mesh and the size checks -> the work -> one commit. Heavy modules (numpy,
trimesh, the pipeline, matplotlib, MuJoCo) are imported inside the commands,
so a bad flag or file is reported at once.

One function per command; the steps they share are in :mod:`vacfix.cli.part_inputs`
(a run on a mesh), :mod:`vacfix.cli.planning` (the plan and its files) and
:mod:`vacfix.cli.plan_files` (a run on a plan.json), whose names are importable
from here too. This module imports nothing of :mod:`vacfix.cli.parser`, which
imports it for the commands' functions.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from vacfix import __version__
from vacfix.cli.console import Console
from vacfix.cli.flags import UsageError
from vacfix.cli.part_inputs import MESH_FLAG, Inputs, load_part, read_inputs, suggest_out
from vacfix.cli.plan_files import (
    configuration_n,
    copy_plan,
    plan_file_of,
    plan_inputs,
    plan_mesh,
    read_plan,
    safe_name,
    screw_of,
    sim_data,
    target_of,
    write_beside,
    write_table1,
)
from vacfix.cli.planning import make_plans, read_uncertainty, write_plan_outputs
from vacfix.cli.settings import access_from_args, config_from_args, plan_config_from_args, sweep_check
from vacfix.errors import OutputError
from vacfix.io.outdir import MARKER, OutputDir

__all__ = [
    "MESH_FLAG",
    "Inputs",
    "cmd_batch",
    "cmd_candidates",
    "cmd_demo",
    "cmd_export_mjcf",
    "cmd_plan",
    "cmd_report",
    "cmd_simulate",
    "configuration_n",
    "copy_plan",
    "load_part",
    "make_plans",
    "plan_file_of",
    "plan_inputs",
    "plan_mesh",
    "read_inputs",
    "read_plan",
    "read_uncertainty",
    "safe_name",
    "screw_of",
    "suggest_out",
    "target_of",
    "write_plan_outputs",
    "write_table1",
]


# --- commands on a mesh -------------------------------------------------------------------


def cmd_candidates(args: argparse.Namespace) -> int:
    """``vacfix candidates``: Steps 1-3 on a mesh; candidates.json, stages.ply and the stage-count table."""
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


def _start_warmup(con: Console) -> None:
    """On a first run, start compiling the search's kernels on the second core (vacfix._warmup): as early
    as the command knows it will plan (the inputs and the uncertainty set take about 0.7 s to read). A
    run that then stops on bad input ends the child with it."""
    from vacfix import _warmup, _warmup_child

    if _warmup.enabled() and not _warmup_child.cache_is_warm() and _warmup.start():
        con.progress("first run since vacfix was installed or changed: compiling its kernels on both cores "
                     "(under a minute, once; later runs load them)")


def cmd_plan(args: argparse.Namespace, mesh_path: str | Path | None = None, default_mass: float | None = None) -> int:
    """``vacfix plan``: the fixture of a mesh; exit 1 when the plan (with --robust: its worst case) fails a screw."""
    from vacfix.cli.sizes import check_sizes, check_sizes_early

    con = Console(args.quiet)
    cfg = plan_config_from_args(args, con.warn)
    mesh = mesh_path if mesh_path is not None else args.mesh
    if not args.screws:
        raise UsageError("vacfix plan needs --screws FILE (YAML, JSON or CSV with the screw positions)")
    _start_warmup(con)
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


def cmd_demo(args: argparse.Namespace) -> int:
    """``vacfix demo``: ``vacfix plan`` on the bundled example casing."""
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


def cmd_report(args: argparse.Namespace) -> int:
    """``vacfix report``: the figures, cell sheet and report.html redrawn from a plan.json."""
    con = Console(args.quiet)
    plan_file, pf = read_plan(args)
    out_dir, same = target_of(args, plan_file)
    with OutputDir(out_dir, force=args.force, inputs=plan_inputs(args, plan_file, pf), mode="update" if same else "replace") as out:
        vertices, faces = plan_mesh(pf, args)
        sim = sim_data(plan_file.parent, con)
        from vacfix.report import write_report_files

        with out.stage() as tmp:
            if not same:
                copy_plan(pf, tmp)
                write_table1(tmp, pf)
            con.progress("drawing the figures, the cell sheet and report.html")
            paths = write_report_files(pf, tmp, vertices, faces, sim)
    con.out(f"wrote {len(paths)} files into {out_dir} (report.html, figures, cell sheet)")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """``vacfix simulate``: the plan checked in MuJoCo; sim.json and sim.md beside it (or in --out)."""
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


def cmd_export_mjcf(args: argparse.Namespace) -> int:
    """``vacfix export-mjcf``: a MuJoCo scene of the plan's fixture and the part's mesh beside it."""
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
        loads = write_beside(folder, out.name, lambda tmp: write_scene(pf, n, mesh, tmp / out.name, mesh_name), [out.name, mesh_name])
    con.out(f"wrote {out} and {mesh_name}" + ("" if loads else " (MuJoCo is not installed: pip install 'vacfix[sim]' to run it)")
            + f"; view it with: python -m mujoco.viewer --mjcf={out}")
    return 0
