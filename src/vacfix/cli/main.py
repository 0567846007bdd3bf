"""The ``vacfix`` command line: a thin layer over the Python API.

Exit codes: 0 success (a plan holds every screw), 1 the best plan still
fails some screw, 2 bad input (one message, no traceback), 3 an unexpected
error (short message; the traceback is written to a file), 130 interrupted.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vacfix import __version__
from vacfix.config import Config
from vacfix.errors import ConfigError, VacfixError

log = logging.getLogger("vacfix")


class Console:
    """Progress lines on stderr and results on stdout, unless quiet."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def progress(self, message: str) -> None:
        if not self.quiet:
            print(f"  [{time.perf_counter() - self.t0:6.2f} s] {message}", file=sys.stderr, flush=True)

    def out(self, text: str = "") -> None:
        print(text, flush=True)

    def warn(self, text: str) -> None:
        print(f"warning: {text}", file=sys.stderr, flush=True)


def _floats(text: str, n: int, what: str) -> list[float]:
    try:
        values = [float(v) for v in text.replace(";", ",").replace(" ", ",").split(",") if v != ""]
    except ValueError:
        raise ConfigError(f"{what} must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n or not all(np.isfinite(values)):
        raise ConfigError(f"{what} must be {n} comma-separated finite numbers, got {text!r}")
    return values


def add_part_options(p: argparse.ArgumentParser) -> None:
    """Options that say what the part is and how to pose it."""
    g = p.add_argument_group("part")
    g.add_argument("--screws", metavar="FILE", help="screw file (YAML, JSON or CSV)")
    g.add_argument("--mass", type=float, metavar="KG", help="part mass in kg (required for non-watertight meshes)")
    g.add_argument("--com", metavar="X,Y,Z", help="centre of mass in mm, posed frame (default: from the mesh)")
    g.add_argument("--density", type=float, default=1.05, metavar="G_CM3", help="density for watertight meshes without --mass [1.05, ABS]")
    g.add_argument("--units", default="mm", choices=["mm", "m", "in", "cm"], help="length unit of the mesh file [mm]")
    g.add_argument("--up", default="+Z", metavar="AXIS", help="which file axis points up: +X -X +Y -Y +Z -Z [+Z]")
    g.add_argument("--transform", metavar="M", help="extra 4x4 transform (16 numbers, row-major) in the posed mm frame")


def add_pipeline_options(p: argparse.ArgumentParser) -> None:
    """Options of the candidate pipeline (paper defaults)."""
    d = Config()
    g = p.add_argument_group("pipeline (paper defaults in brackets)")
    g.add_argument("--grid", type=float, default=d.grid_mm, metavar="MM", help=f"ray grid spacing [{d.grid_mm}]")
    g.add_argument("--max-rays", type=int, default=d.max_rays, metavar="N", help=f"cap on grid rays [{d.max_rays:,}]")
    g.add_argument("--k", type=int, default=d.k_neighbors, help=f"neighbours for SVD normals [{d.k_neighbors}]")
    g.add_argument("--theta", type=float, default=d.theta_deg, metavar="DEG", help=f"max inclination [{d.theta_deg}]")
    g.add_argument("--seal-rays", type=int, default=d.seal_rays, metavar="M", help=f"rays on the seal ring [{d.seal_rays}]")
    g.add_argument("--seal-height", type=float, default=d.seal_height_mm, metavar="MM", help=f"seal hit distance h [{d.seal_height_mm}]")
    g.add_argument("--seal-ratio", type=float, default=d.seal_ratio, metavar="TAU", help=f"seal ring hit fraction [{d.seal_ratio}]")
    g.add_argument("--seal-disk", action="store_true", help="also require every ray over the cup disk to hit (stricter)")
    g.add_argument("--delta", type=float, default=d.continuity_delta_mm, metavar="MM", help=f"continuity threshold [{d.continuity_delta_mm}]")
    g.add_argument(
        "--continuity-neighbors",
        choices=["p3", "visible"],
        default=d.continuity_neighbors,
        help="neighbours for the continuity filter: P3 (paper) or all points visible from below [p3]",
    )
    g.add_argument("--cup", default="sgb10", metavar="NAME|FILE", help="balloon-hand model: catalogue name or YAML file [sgb10]")


def add_output_options(p: argparse.ArgumentParser, default: str | None) -> None:
    g = p.add_argument_group("output")
    g.add_argument("--out", default=default, required=default is None, metavar="DIR", help="output folder")
    g.add_argument("--force", action="store_true", help="replace an existing output folder not written by vacfix")
    g.add_argument("--quiet", action="store_true", help="no progress lines")
    g.add_argument("--debug", action="store_true", help="show full tracebacks")


def config_from_args(args: argparse.Namespace, **overrides: Any) -> Config:
    """The Config an invocation asks for."""
    fields: dict[str, Any] = dict(
        grid_mm=args.grid,
        max_rays=args.max_rays,
        k_neighbors=args.k,
        theta_deg=args.theta,
        seal_rays=args.seal_rays,
        seal_height_mm=args.seal_height,
        seal_ratio=args.seal_ratio,
        seal_disk=args.seal_disk,
        continuity_delta_mm=args.delta,
        continuity_neighbors=args.continuity_neighbors,
    )
    fields.update(overrides)
    return Config(**fields)


def load_part_from_args(args: argparse.Namespace, mesh_path: str | Path, default_mass: float | None = None) -> Any:
    """Load the mesh and screws an invocation names."""
    from vacfix.inputs.mesh import load_mesh
    from vacfix.inputs.screws import load_screws

    screws = load_screws(args.screws) if args.screws else None
    mass = args.mass
    if mass is None and screws is not None and screws.mass_kg is not None:
        mass = screws.mass_kg
    if mass is None:
        mass = default_mass
    com = _floats(args.com, 3, "--com") if args.com else None
    transform = np.array(_floats(args.transform, 16, "--transform")).reshape(4, 4) if args.transform else None
    part = load_mesh(mesh_path, units=args.units, up=args.up, transform=transform, mass_kg=mass, com=com, density_g_cm3=args.density)
    return part, screws


def format_table(rows: list[list[str]], header: list[str], align: str | None = None) -> str:
    """A plain-text table; ``align`` has one of 'l'/'r' per column."""
    align = align or "l" * len(header)
    cells = [header] + rows
    widths = [max(len(r[c]) for r in cells) for c in range(len(header))]

    def line(r: list[str]) -> str:
        return "  ".join(v.ljust(w) if a == "l" else v.rjust(w) for v, w, a in zip(r, widths, align)).rstrip()

    return "\n".join([line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows])


def stage_table(record: Any) -> str:
    """The stage-count table (P0 .. P4 and what each stage removed)."""
    rows = [[r["set"], f"{r['count']:,}", f"{r['removed']:,}" if r["removed"] else "", r["by"]] for r in record.count_table()]
    return format_table(rows, ["set", "points", "removed", "stage"], "lrrl")


def cmd_candidates(args: argparse.Namespace, mesh_path: str | Path | None = None, default_mass: float | None = None) -> int:
    from vacfix.candidates import find_candidates
    from vacfix.inputs.cups import load_cup
    from vacfix.io.outdir import atomic_output_dir, preflight
    from vacfix.io.stages import candidates_dict, write_json, write_stage_ply

    con = Console(args.quiet)
    cfg = config_from_args(args)
    cup = load_cup(args.cup)
    preflight(args.out, args.force)
    mesh_path = mesh_path if mesh_path is not None else args.mesh
    con.progress(f"loading {mesh_path}")
    part, _ = load_part_from_args(args, mesh_path, default_mass)
    for w in part.warnings:
        con.warn(w)
    record = find_candidates(part, cfg, cup, progress=con.progress)
    with atomic_output_dir(args.out, args.force) as tmp:
        data = candidates_dict(record)
        data["mesh"] = {"source": part.source, "sha256": part.sha256, "units": part.units, "up": part.up}
        data["vacfix_version"] = __version__
        data["config"] = cfg.to_dict()
        write_json(tmp / "candidates.json", data)
        write_stage_ply(tmp / "stages.ply", record)
    con.out(f"{part.source}: {len(part.mesh.faces):,} faces, mass {part.mass_kg:.3f} kg ({part.mass_source}), "
            f"COM ({', '.join(f'{v:.1f}' for v in part.com)}) mm ({part.com_source})")
    con.out(stage_table(record))
    con.out(f"wrote {Path(args.out) / 'candidates.json'} and stages.ply")
    return 0


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """Options of Step 4, the statics and the selection."""
    d = Config()
    g = p.add_argument_group("plan (paper defaults in brackets)")
    g.add_argument("--press", type=float, default=d.press_n, metavar="N", help=f"required press force [{d.press_n}]")
    g.add_argument("--model", choices=["area", "point"], default=d.model,
                   help="statics model that chooses the plan: area (ring contacts, friction, vacuum preload; LP) or point (the paper's) [area]")
    g.add_argument("--mu", type=float, default=d.mu, help=f"friction coefficient for the area model [{d.mu}]")
    g.add_argument("--nmin", type=int, default=d.n_min, help=f"fewest modules [{d.n_min}]")
    g.add_argument("--nmax", type=int, default=d.n_max, help=f"most modules (up to 4) [{d.n_max}]")
    g.add_argument("--cell", type=float, default=d.cell_diagonal_mm, metavar="MM", help=f"cell diagonal d [{d.cell_diagonal_mm}]")
    g.add_argument("--spacing", choices=["cells", "distance"], default=d.spacing,
                   help="one module per cell (paper) or pairwise distance >= the cup's footprint [cells]")
    g.add_argument("--footprint", type=float, metavar="MM", help="module footprint for --spacing distance [the cup's]")
    g.add_argument("--hull", choices=["disks", "offsets"], default=d.hull, help="support region: hull of the contact disks, or the paper's ±r·n points [disks]")
    g.add_argument("--sweep-step", type=float, default=d.sweep_step_n, metavar="N", help=f"press sweep step for the curves [{d.sweep_step_n}]")
    g.add_argument("--table-z", type=float, metavar="MM", help="table height in the posed frame [lowest contact at mid-stroke]")
    g.add_argument("--search-budget", type=int, default=4_000_000, metavar="N",
                   help="work per n before candidates are thinned: candidate pairs walked by the exact 3-module "
                        "search (25x as many pairs for 2 modules), configurations scored by numpy for 4 [4,000,000]")
    g.add_argument("--no-report", action="store_true", help="write plan.json and Table I only (no figures, cell sheet or report.html)")


def plan_config_from_args(args: argparse.Namespace) -> Config:
    return config_from_args(
        args,
        press_n=args.press,
        model=args.model,
        mu=args.mu,
        n_min=args.nmin,
        n_max=args.nmax,
        cell_diagonal_mm=args.cell,
        spacing=args.spacing,
        footprint_mm=args.footprint,
        hull=args.hull,
        sweep_step_n=args.sweep_step,
        table_z_mm=args.table_z,
    )


def _thr(v: float) -> str:
    return "never" if not np.isfinite(v) else f"{v:.2f}"


def _search_line(n: int, s: Any) -> str:
    if s.n_hull is None:  # the exact branch and bound does not count what it prunes
        return f"{n}P {s.n_configurations:,} searched exactly by branch and bound ({s.n_evaluated or 0:,} evaluated)"
    return f"{n}P {s.n_configurations:,} searched, {s.n_hull:,} pass the hull test, {s.n_hold_all:,} hold every screw"


def summary(plan: Any, out: str | Path, no_report: bool = False) -> str:
    """The one-screen summary of a plan."""
    part, cfg = plan.part, plan.config
    lines = [
        f"{part.source}: {len(part.mesh.faces):,} faces; mass {part.mass_kg:.3f} kg ({part.mass_source}); "
        f"COM ({', '.join(f'{v:.1f}' for v in part.com)}) mm ({part.com_source})",
        "candidates: " + "  ".join(f"{k} {v:,}" for k, v in plan.record.counts().items()),
        "configurations: " + "  ".join(_search_line(n, s) for n, s in plan.searches.items()),
    ]
    c = plan.chosen
    if c is None:
        lines.append("no configuration found")
        return "\n".join(lines)
    holds = c.holds_all_by(cfg.model)
    verdict = "holds every screw" if holds else "does NOT hold every screw"
    model_name = "area model (ring contacts, friction, vacuum preload)" if cfg.model == "area" else "point model (paper)"
    lines += [
        "",
        f"PLAN: {c.n} balloon hands ({plan.cup.name}), chosen by the {model_name}: {verdict} at {cfg.press_n:g} N; "
        f"COM margin {c.margin:.1f} mm; table at z = {plan.table_z_mm:.1f} mm",
    ]
    rows = [
        [str(m.id), f"{m.x:.1f}", f"{m.y:.1f}", f"{m.contact_z:.1f}", f"{np.degrees(np.arccos(min(1.0, m.normal[2]))):.1f}",
         f"{m.extension_mm:.1f}" + ("" if m.in_stroke else " (!)")]
        for m in c.modules
    ]
    lines.append(format_table(rows, ["module", "x mm", "y mm", "contact z mm", "tilt deg", "extension mm"], "rrrrrr"))
    lines.append("")
    rows = []
    disagree = []
    for v, a in zip(c.verdicts, c.area):
        eq = "yes" if v.in_equilibrium else f"no ({v.residual_moment:.0f} N·mm)"
        cap = a.lp.capacity if a.lp.feasible_at_zero else 0.0
        flag = "" if v.holds == a.lp_holds else "  <- models disagree"
        if flag:
            disagree.append(v.screw.id)
        rows.append([v.screw.id, "holds" if v.holds else "FAILS", f"{v.worst_force:.2f}", _thr(v.threshold), eq,
                     "holds" if a.lp_holds else "FAILS", _thr(cap),
                     ("ok" if a.compliance_holds else "NO") + f" ({_thr(a.compliance.threshold)} N{', ' + a.compliance.first_limit if a.compliance.first_limit else ''})" + flag])
    lines.append(format_table(
        rows,
        ["screw", "point", "worst force N", "threshold N", "equilibrium", "area LP", "capacity N", "compliance (first limit)"],
        "llrrllrl",
    ))
    if disagree:
        lines.append(f"the point and area models disagree on screw(s) {', '.join(disagree)}: the point model's least squares "
                     "is not an equilibrium there (see the 'equilibrium' column)")
    others = [n for n, k in plan.by_n.items() if k is not None and n != c.n]
    for n in others:
        k = plan.by_n[n]
        failing = [v.screw.id for v in k.verdicts if not v.holds]
        afail = [v.screw.id for v, a in zip(k.verdicts, k.area) if not a.lp_holds]
        lines.append(
            f"best {n}P: point model "
            + (f"fails screws {', '.join(failing)}" if failing else "holds every screw")
            + f" (worst threshold {_thr(k.worst_threshold)} N); area model "
            + (f"fails screws {', '.join(afail)}" if afail else "holds every screw")
            + f" (worst capacity {_thr(k.area_worst_capacity)} N); margin {k.margin:.1f} mm"
        )
    lines.append(f"wrote {Path(out) / 'plan.json'}, table1.csv/.md/.tex, stages.ply" + ("" if no_report else ", figures, cell_sheet.pdf, report.html"))
    return "\n".join(lines)


def cmd_plan(args: argparse.Namespace, mesh_path: str | Path | None = None, default_mass: float | None = None) -> int:
    from vacfix.io.outdir import atomic_output_dir, preflight
    from vacfix.io.plan_file import write_plan_folder
    from vacfix.plan import plan as make_plan

    con = Console(args.quiet)
    cfg = plan_config_from_args(args)
    preflight(args.out, args.force)
    mesh_path = mesh_path if mesh_path is not None else args.mesh
    if not args.screws:
        raise ConfigError("vacfix plan needs --screws FILE (YAML, JSON or CSV with the screw positions)")
    part, screw_file = load_part_from_args(args, mesh_path, default_mass)
    assert screw_file is not None
    for w in part.warnings:
        con.warn(w)
    result = make_plan(part, screw_file.screws, config=cfg, cup=args.cup, search_budget=args.search_budget, progress=con.progress)
    with atomic_output_dir(args.out, args.force) as tmp:
        con.progress("writing plan.json and Table I")
        data = write_plan_folder(tmp, result)
        if not args.no_report:
            from vacfix.report import write_report_files

            con.progress("drawing the figures, the cell sheet and report.html")
            write_report_files(data, tmp, np.asarray(result.part.mesh.vertices), np.asarray(result.part.mesh.faces))
    for w in result.warnings[len(part.warnings):]:
        con.warn(w)
    con.out(summary(result, args.out, args.no_report))
    return 0 if result.holds_all else 1


def cmd_report(args: argparse.Namespace) -> int:
    import json
    import shutil

    from vacfix.io.outdir import atomic_output_dir
    from vacfix.io.plan_file import load_plan
    from vacfix.report import load_plan_mesh, write_report_files

    con = Console(args.quiet)
    plan_path = Path(args.plan)
    data = load_plan(plan_path)
    plan_file = plan_path / "plan.json" if plan_path.is_dir() else plan_path
    vertices, faces = load_plan_mesh(data, args.mesh)
    out = Path(args.out) if args.out else plan_file.parent
    from vacfix.io.outdir import preflight

    preflight(out, args.force)
    with atomic_output_dir(out, args.force) as tmp:
        if out.resolve() == plan_file.parent.resolve():
            for f in plan_file.parent.iterdir():  # keep the plan's own files
                if f.is_file() and f.name != ".vacfix-output":
                    shutil.copy2(f, tmp / f.name)
        else:
            shutil.copy2(plan_file, tmp / "plan.json")
        con.progress("drawing the figures, the cell sheet and report.html")
        sim_file = plan_file.parent / "sim.json"
        sim = json.loads(sim_file.read_text()) if sim_file.exists() else None
        paths = write_report_files(data, tmp, vertices, faces, sim)
    con.out(f"wrote {len(paths)} files into {out} (report.html, figures, cell sheet)")
    return 0


def _plan_and_mesh(args: argparse.Namespace) -> tuple[dict[str, Any], Path, Any]:
    from vacfix.io.plan_file import load_plan
    from vacfix.report import load_plan_mesh

    plan_path = Path(args.plan)
    data = load_plan(plan_path)
    plan_file = plan_path / "plan.json" if plan_path.is_dir() else plan_path
    return data, plan_file, load_plan_mesh(data, args.mesh)


def cmd_export_mjcf(args: argparse.Namespace) -> int:
    import trimesh

    from vacfix.sim.scene import SimParams, require_mujoco, scene_from_plan, scene_xml

    data, plan_file, (vertices, faces) = _plan_and_mesh(args)
    out = Path(args.out) if args.out else plan_file.parent / "scene.xml"
    if out.exists() and not args.force:
        raise ConfigError(f"'{out}' exists: pass --force to overwrite it, or choose another --out")
    mesh_name = out.with_suffix(".part.stl").name
    scene = scene_from_plan(data, args.n, (vertices, faces), mesh_file=mesh_name)
    xml = scene_xml(scene, SimParams(mu=float(data["inputs"]["config"].get("mu", 0.5))))
    tmp_xml, tmp_mesh = out.with_name(out.name + ".tmp"), out.with_name(mesh_name + ".tmp")
    mesh = trimesh.Trimesh(np.asarray(vertices) * 1e-3, faces, process=False)
    mesh.export(tmp_mesh, file_type="stl")
    tmp_xml.write_text(xml, encoding="utf-8")
    mujoco = None
    try:
        mujoco = require_mujoco()
    except ConfigError:
        pass
    if mujoco is not None:
        try:
            import os

            os.replace(tmp_mesh, out.with_name(mesh_name))
            mujoco.MjModel.from_xml_path(str(tmp_xml))
        except Exception as exc:
            tmp_xml.unlink(missing_ok=True)
            raise ConfigError(f"the exported scene does not load in MuJoCo: {exc}") from None
    else:
        tmp_mesh.replace(out.with_name(mesh_name))
    tmp_xml.replace(out)
    Console(args.quiet).out(f"wrote {out} and {mesh_name}" + ("" if mujoco else " (MuJoCo is not installed: pip install 'vacfix[sim]' to run it)")
                            + f"; view it with: python -m mujoco.viewer --mjcf={out}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    import json
    import shutil

    from vacfix.io.outdir import atomic_output_dir, preflight
    from vacfix.sim.scene import SimParams, experiments, require_mujoco, simulate_plan

    require_mujoco()
    con = Console(args.quiet)
    data, plan_file, mesh = _plan_and_mesh(args)
    out = Path(args.out) if args.out else plan_file.parent
    preflight(out, args.force)
    params = SimParams(mu=float(data["inputs"]["config"].get("mu", 0.5)), tol_mm=args.tol_mm, tol_deg=args.tol_deg)
    con.progress("simulating every screw of every configuration in MuJoCo")
    import time as _time

    t0 = _time.perf_counter()
    result = simulate_plan(data, params, [args.screw] if args.screw else None, mesh)
    result["run_time_s"] = round(_time.perf_counter() - t0, 2)
    result["note"] = "simulated in MuJoCo (a physics engine), not hardware measurements"
    exp = None
    if args.experiments:
        con.progress(f"repeatability: {args.cycles} press-and-turn cycles per screw at 18 and 25 N, balloons vs a two-jaw clamp")
        t1 = _time.perf_counter()
        exp = experiments(data, mesh, cycles=args.cycles, sigma_mm=args.sigma, torque_nmm=args.torque, clamp_force=args.clamp_force, seed=args.seed, params=params)
        exp["run_time_s"] = round(_time.perf_counter() - t1, 2)
    with atomic_output_dir(out, args.force) as tmp:
        if out.resolve() == plan_file.parent.resolve():
            for f in plan_file.parent.iterdir():
                if f.is_file() and f.name != ".vacfix-output":
                    shutil.copy2(f, tmp / f.name)
        else:
            shutil.copy2(plan_file, tmp / "plan.json")
        (tmp / "sim.json").write_text(json.dumps({"simulation": result, "experiments": exp}, indent=1) + "\n", encoding="utf-8")
        (tmp / "sim.md").write_text(sim_markdown(result, exp), encoding="utf-8")
        if args.video:
            from vacfix.sim.scene import Simulator, render_frames, scene_from_plan

            s = next((x for x in data["inputs"]["screws"] if x["id"] == args.screw), data["inputs"]["screws"][0])
            import tempfile as _tf

            import trimesh

            stl = Path(_tf.mkdtemp()) / "part.stl"
            trimesh.Trimesh(np.asarray(mesh[0]) * 1e-3, mesh[1], process=False).export(stl)
            try:
                frames = render_frames(Simulator(scene_from_plan(data, None, mesh, mesh_file=str(stl)), params), np.array(s["position"], float),
                                       np.array(s["axis"], float), float(data["inputs"]["config"]["press_n"]), tmp / f"frames_screw{s['id']}")
                con.progress(f"rendered {len(frames)} frames of screw {s['id']}")
            except ConfigError as exc:
                con.warn(f"skipped the video: {exc}")
        if (plan_file.parent / "report.html").exists():
            from vacfix.report import write_report_files

            con.progress("adding the MuJoCo check to report.html")
            write_report_files(data, tmp, mesh[0], mesh[1], {"simulation": result, "experiments": exp})
    con.out(sim_markdown(result, exp))
    con.out(f"wrote {out / 'sim.json'} and sim.md")
    return 0


def sim_markdown(result: dict[str, Any], exp: dict[str, Any] | None) -> str:
    """The MuJoCo verdicts (and experiments) as Markdown tables."""
    lines: list[str] = []
    if any(result.get("configurations", {}).values()):
        lines = ["MuJoCo check (simulation, not hardware): per configuration and screw", "",
                 "| n | screw | MuJoCo | moved mm | tilt deg | MuJoCo threshold N | point | point threshold N | area LP | LP capacity N |",
                 "|---|---|---|---:|---:|---:|---|---:|---|---:|"]

    def thr(v: Any) -> str:
        return "never" if v is None else f"{float(v):.1f}"

    for n, rows in result["configurations"].items():
        for r in rows:
            lines.append(f"| {n} | {r['id']} | {'holds' if r['mujoco_holds'] else 'fails'} | {r['max_displacement_mm']:.3g} | {r['max_tilt_deg']:.3g} | "
                         f"{thr(r['mujoco_threshold_n'])} | {'holds' if r['point_holds'] else 'fails'} | {thr(r['point_threshold_n'])} | "
                         f"{'holds' if r['area_holds'] else 'fails'} | {thr(r['area_capacity_n'])} |")
    a = result.get("agreement", {"pairs": 0})
    if a["pairs"]:
        lines += ["", f"Agreement with MuJoCo: point model {a['point']}/{a['pairs']} ({100 * a['point'] / a['pairs']:.0f}%), "
                      f"area model {a['area']}/{a['pairs']} ({100 * a['area'] / a['pairs']:.0f}%). Run time {result.get('run_time_s', 0)} s."]
    if exp:
        presses = exp["presses_n"]
        head = " | ".join(f"balloons {p:g} N | clamp {p:g} N" for p in presses)
        lines += ["", f"Simulated repeatability ({exp['cycles']} press-and-turn cycles, torque {exp['torque_nmm']:g} N·mm, tool jitter "
                      f"sigma {exp['sigma_mm']:g} mm, clamp {exp['clamp_force_n']:g} N; {exp['note']}; run time {exp.get('run_time_s', 0)} s)", "",
                  f"| screw | {head} |", "|---|" + "---:|" * (2 * len(presses))]
        for r in exp["rows"]:
            vals = " | ".join(f"{100 * r[f'balloons_{p:g}N']:.0f}% | {100 * r[f'clamp_{p:g}N']:.0f}%" for p in presses)
            lines.append(f"| {r['id']} | {vals} |")
    return "\n".join(lines) + "\n"


def cmd_demo(args: argparse.Namespace) -> int:
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS

    args.screws = args.screws or str(CASING_SCREWS)
    return cmd_plan(args, mesh_path=CASING_MESH, default_mass=CASING_MASS_KG)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vacfix", description="Plan vacuum fixtures (balloon suction cups) for robotic disassembly.")
    parser.add_argument("--version", action="version", version=f"vacfix {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("candidates", help="Steps 1-3: contact candidates of a mesh and the stage-count table")
    p.add_argument("mesh", help="mesh file (STL, OBJ, PLY, OFF, GLB)")
    add_part_options(p)
    add_pipeline_options(p)
    add_output_options(p, None)
    p.set_defaults(func=cmd_candidates)

    p = sub.add_parser("plan", help="plan the fixture: modules, placement, per-screw verdicts, plan.json, Table I")
    p.add_argument("mesh", help="mesh file (STL, OBJ, PLY, OFF, GLB)")
    add_part_options(p)
    add_pipeline_options(p)
    add_plan_options(p)
    add_output_options(p, None)
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("report", help="redraw the figures, cell sheet and report.html from a plan.json (no recomputation)")
    p.add_argument("plan", help="plan.json, or the folder that holds it")
    p.add_argument("--mesh", metavar="FILE", help="the mesh, if it has moved since the plan was made")
    p.add_argument("--out", metavar="DIR", help="output folder [the plan's folder]")
    p.add_argument("--force", action="store_true", help="replace an existing output folder not written by vacfix")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--debug", action="store_true", help="show full tracebacks")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("export-mjcf", help="write a MuJoCo scene (MJCF) of a plan's fixture")
    p.add_argument("plan", help="plan.json, or the folder that holds it")
    p.add_argument("--n", type=int, help="which configuration (number of modules) [the plan's]")
    p.add_argument("--mesh", metavar="FILE", help="the mesh, if it has moved since the plan was made")
    p.add_argument("--out", metavar="FILE", help="MJCF file [scene.xml beside plan.json]")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--debug", action="store_true")
    p.set_defaults(func=cmd_export_mjcf)

    p = sub.add_parser("simulate", help="check a plan in MuJoCo: per-screw verdicts, thresholds, agreement (needs vacfix[sim])")
    p.add_argument("plan", help="plan.json, or the folder that holds it")
    p.add_argument("--screw", metavar="ID", help="only this screw")
    p.add_argument("--mesh", metavar="FILE", help="the mesh, if it has moved since the plan was made")
    p.add_argument("--tol-mm", type=float, default=1.0, help="displacement tolerance [1 mm]")
    p.add_argument("--tol-deg", type=float, default=1.0, help="tilt tolerance [1 deg]")
    p.add_argument("--experiments", action="store_true", help="also simulate the paper's repeatability study and the rigid-clamp comparison")
    p.add_argument("--video", action="store_true", help="render frames of one screw's ramp (--screw, default the first) where OpenGL is available")
    p.add_argument("--cycles", type=int, default=10, help="press-and-turn cycles per screw [10]")
    p.add_argument("--sigma", type=float, default=1.0, metavar="MM", help="tool misalignment sigma [1 mm]")
    p.add_argument("--torque", type=float, default=300.0, metavar="NMM", help="tool torque while loosening/tightening [300 N·mm]")
    p.add_argument("--clamp-force", type=float, default=50.0, metavar="N", help="clamping force of the rigid two-jaw clamp [50 N]")
    p.add_argument("--seed", type=int, default=0, help="seed of the misalignment [0]")
    p.add_argument("--out", metavar="DIR", help="output folder [the plan's folder]")
    p.add_argument("--force", action="store_true")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--debug", action="store_true")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("demo", help="plan the bundled example casing (writes vacfix-demo/)")
    add_part_options(p)
    add_pipeline_options(p)
    add_plan_options(p)
    add_output_options(p, "vacfix-demo")
    p.set_defaults(func=cmd_demo)
    return parser


def _join_signed_values(argv: list[str]) -> list[str]:
    """Let ``--up -Z`` work: argparse would read ``-Z`` as an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] == "--up" and i + 1 < len(argv) and argv[i + 1][:1] == "-" and argv[i + 1][1:].upper() in ("X", "Y", "Z"):
            out.append(f"--up={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    args = parser.parse_args(_join_signed_values(list(sys.argv[1:] if argv is None else argv)))
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    logging.basicConfig(level=logging.WARNING if not getattr(args, "debug", False) else logging.INFO, format="%(message)s")
    logging.getLogger("trimesh").setLevel(logging.ERROR)
    func: Callable[[argparse.Namespace], int] = args.func
    from vacfix.io.outdir import Terminated, raise_on_sigterm, terminated_in

    try:
        old_term = signal.signal(signal.SIGTERM, raise_on_sigterm)
    except ValueError:  # not in the main thread (e.g. called from a worker)
        old_term = None
    try:
        return func(args)
    except Terminated:
        print("vacfix: terminated; nothing was written", file=sys.stderr)
        return 143
    except VacfixError as exc:
        if getattr(args, "debug", False):
            raise
        print(f"vacfix: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vacfix: interrupted; nothing was written", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`
        return 0
    except Exception as exc:
        if terminated_in(exc):
            print("vacfix: terminated; nothing was written", file=sys.stderr)
            return 143
        if terminated_in(exc, KeyboardInterrupt):
            print("vacfix: interrupted; nothing was written", file=sys.stderr)
            return 130
        if getattr(args, "debug", False):
            raise
        with tempfile.NamedTemporaryFile("w", prefix="vacfix-traceback-", suffix=".txt", delete=False) as fh:
            traceback.print_exc(file=fh)
        print(
            f"vacfix: unexpected error ({sys.exc_info()[1]!r}); this is a bug. "
            f"The traceback is in {fh.name}; rerun with --debug to see it",
            file=sys.stderr,
        )
        return 3
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


if __name__ == "__main__":
    sys.exit(main())
