"""The MuJoCo side of the command line: ``vacfix simulate`` and ``vacfix export-mjcf``."""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from vacfix.cli.console import Console
from vacfix.errors import ConfigError
from vacfix.io.outdir import OutputDir


def sim_params(args: argparse.Namespace, pf: Any) -> Any:
    """The plan's friction and the judge's tolerances, --tol-mm/--tol-deg where given."""
    from dataclasses import replace

    from vacfix.sim import default_params

    p = default_params(pf)
    return replace(p, tol_mm=args.tol_mm if args.tol_mm is not None else p.tol_mm,
                   tol_deg=args.tol_deg if args.tol_deg is not None else p.tol_deg)


def simulate_uncertainty(args: argparse.Namespace, pf: Any) -> Any:
    """The uncertainty set of ``--samples``: the plan's (plan.json's robustness section, else the defaults), then
    ``--uncertainty FILE`` and the tolerance flags over it; checked against the plan's judge (None without --samples).

    Raises:
        UsageError: a bad file or flag (naming it and the fix), or a set without ``--samples``.
    """
    from vacfix.cli.flags import UsageError
    from vacfix.cli.settings import uncertainty_from_args, uncertainty_given
    from vacfix.robust.plan import check_uncertainty, fit_mu_range
    from vacfix.robust.uncertainty import UncertaintySet

    if not getattr(args, "samples", None):
        if uncertainty_given(args):
            raise UsageError("--uncertainty and the tolerance flags set the Monte-Carlo draws of vacfix simulate: add --samples N")
        return None
    base = pf.robustness.uncertainty if pf.robustness is not None else fit_mu_range(UncertaintySet(), pf.config.mu)
    uset = uncertainty_from_args(args, base)
    try:
        check_uncertainty(uset, pf.cup, pf.config)
    except ConfigError as exc:
        where = f"uncertainty file '{args.uncertainty}'" if getattr(args, "uncertainty", None) else "the uncertainty set"
        raise UsageError(f"{where}: {exc}") from None
    if pf.chosen is None:
        raise UsageError("--samples: the plan has no configuration to draw members of the uncertainty set for")
    return uset


def monte_carlo_check(args: argparse.Namespace, pf: Any, mesh: Any, params: Any, uset: Any, con: Console) -> dict[str, Any]:
    """``--samples N``: N draws of the uncertainty set on the plan's configuration in MuJoCo, per screw the hold fraction
    and its one-sided 95 % Wilson lower bound, beside the worst-case verdict over the same set."""
    import math

    from vacfix.robust.worst import assess_robust
    from vacfix.sim.montecarlo import monte_carlo_plan

    n = pf.chosen_n
    c = pf.chosen
    rob = pf.robustness
    if rob is not None and rob.chosen is not None and rob.uncertainty == uset:
        a, source = rob.chosen, "plan.json"
    else:
        con.progress("the worst case over the uncertainty set of the draws")
        a, source = assess_robust(c.points, c.normals, pf.com, pf.mass_kg, pf.screws, pf.cup, pf.config, uset, polygon=False), "computed now"
    con.progress(f"Monte-Carlo: {args.samples} draws of the uncertainty set ({uset.describe()}), every screw pressed in MuJoCo")
    res = monte_carlo_plan(pf, uset, int(args.samples), seed=int(args.seed), mesh=mesh, params=params, progress=con.progress)
    d = res.to_dict()

    def num(v: float) -> float | None:
        return None if not math.isfinite(v) else round(float(v), 4)

    for row, s in zip(d["screws"], a.screws):
        row.update({"worst_holds": s.holds_worst, "worst_threshold_n": num(s.worst_n), "nominal_holds": s.holds_nominal,
                    "nominal_threshold_n": num(s.nominal_n), "driver": s.driver})
    low = [r["id"] for r in d["screws"] if r["worst_holds"] and r["fraction"] < 0.99]
    d.update({"n": n, "uncertainty": uset.to_dict(), "uncertainty_text": uset.describe(), "worst_case_from": source,
              "worst_holds_below_99": low})
    return d


def run_simulation(args: argparse.Namespace, con: Console, pf: Any, mesh: Any, screw: Any, out: OutputDir, copy: bool,
                   uset: Any = None) -> str:
    """Simulate (with ``uset``, the Monte-Carlo check of ``--samples`` too), then write sim.json, sim.md (frames,
    report.html) in one commit; return the Markdown."""
    from vacfix.cli.plan_files import copy_plan, write_table1
    from vacfix.report.summary import sim_markdown
    from vacfix.sim import experiments, simulate_plan

    params = sim_params(args, pf)
    con.progress("simulating every screw of every configuration in MuJoCo")
    t0 = time.perf_counter()
    result = simulate_plan(pf, params, [str(screw.id)] if screw is not None else None, mesh)
    result["run_time_s"] = round(time.perf_counter() - t0, 2)
    result["note"] = "simulated in MuJoCo (a physics engine), not hardware measurements"
    exp = None
    if args.experiments:
        con.progress(f"repeatability: {args.cycles} press-and-turn cycles per screw at 18 and 25 N, balloons vs a two-jaw clamp")
        t1 = time.perf_counter()
        exp = experiments(pf, mesh, cycles=args.cycles, sigma_mm=args.sigma, torque_nmm=args.torque,
                          clamp_force=args.clamp_force, seed=args.seed, params=params)
        exp["run_time_s"] = round(time.perf_counter() - t1, 2)
    mc = None
    if getattr(args, "samples", None):
        mc = monte_carlo_check(args, pf, mesh, params, uset, con)
    text = sim_markdown(result, exp, mc)
    sim = {"simulation": result, "experiments": exp, **({"monte_carlo": mc} if mc is not None else {})}
    with out.stage() as tmp:
        if copy:
            copy_plan(pf, tmp)
            write_table1(tmp, pf)
        (tmp / "sim.json").write_text(json.dumps(sim, indent=1) + "\n", encoding="utf-8")
        (tmp / "sim.md").write_text(text, encoding="utf-8")
        if args.video:
            _frames(pf, mesh, params, screw if screw is not None else pf.screws[0], tmp, con)
        if (pf.path.parent / "report.html").exists():
            from vacfix.report import write_report_files

            con.progress("adding the MuJoCo check to report.html")
            write_report_files(pf, tmp, mesh[0], mesh[1], sim)
    return str(text)


def _frames(pf: Any, mesh: Any, params: Any, screw: Any, folder: Path, con: Console) -> None:
    import trimesh

    from vacfix.cli.plan_files import safe_name
    from vacfix.sim import Simulator, render_frames
    from vacfix.sim.scene import scene_from_plan

    with tempfile.TemporaryDirectory(prefix="vacfix-frames-") as scratch:
        stl = Path(scratch) / "part.stl"
        trimesh.Trimesh(np.asarray(mesh[0]) * 1e-3, mesh[1], process=False).export(stl)
        try:
            frames = render_frames(Simulator(scene_from_plan(pf, None, mesh, mesh_file=str(stl)), params),
                                   np.asarray(screw.position, float), np.asarray(screw.axis, float),
                                   float(pf.config.press_n), folder / f"frames_screw{safe_name(str(screw.id))}")
            con.progress(f"rendered {len(frames)} frames of screw {screw.id}")
        except ConfigError as exc:
            con.warn(f"skipped the video: {exc}")


def write_scene(pf: Any, n: int | None, mesh: Any, xml_path: Path, mesh_name: str) -> bool:
    """Write the MJCF scene and its mesh side by side; check it loads in MuJoCo if installed (returns whether it was)."""
    import trimesh

    from vacfix.sim import default_params
    from vacfix.sim.scene import require_mujoco, scene_from_plan, scene_xml

    vertices, faces = mesh
    scene = scene_from_plan(pf, n, (vertices, faces), mesh_file=mesh_name)
    xml = scene_xml(scene, default_params(pf))
    trimesh.Trimesh(np.asarray(vertices) * 1e-3, faces, process=False).export(xml_path.with_name(mesh_name), file_type="stl")
    xml_path.write_text(xml, encoding="utf-8")
    try:
        mujoco = require_mujoco()
    except ConfigError:
        return False
    try:
        mujoco.MjModel.from_xml_path(str(xml_path))
    except Exception as exc:
        raise ConfigError(f"the exported scene does not load in MuJoCo: {str(exc).splitlines()[0][:200]}") from None
    return True
