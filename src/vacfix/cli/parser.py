"""Options: the argument parser, every flag checked before any work, and flags -> Config.

Each numeric flag has a type function that refuses NaN, infinities, booleans
in disguise and values out of its range with a message naming the flag, so
that no run starts on a value that would hang, run out of memory or end in an
overflow after minutes of work. Combinations (``--nmin`` above ``--nmax``,
a press sweep of billions of points) are checked by :func:`check_args`; the
sizes that depend on the part (points of the ray grid, seal rays) by
:func:`check_sizes` once the mesh is loaded. This module imports no numpy, so
``vacfix --help`` and option errors come back at once.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
from collections.abc import Callable, Sequence
from typing import Any

from vacfix import __version__
from vacfix.access.geometry import ToolSpec
from vacfix.config import Config
from vacfix.errors import ConfigError
from vacfix.inputs.safeyaml import did_you_mean

MAX_SWEEP_POINTS = 10_000
"""Most points of the press sweep (the force curves)."""
MAX_SWEEP_VALUES = 2_000_000
"""Most sweep points x screws (the curves are held in memory)."""
DENSITY_PLAUSIBLE = (0.05, 25.0)
"""Densities outside this range (g/cm^3) draw a warning."""
UP_AXES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")

FLAG_OF_FIELD = {
    "grid_mm": "--grid", "max_rays": "--max-rays", "k_neighbors": "--k", "theta_deg": "--theta",
    "seal_rays": "--seal-rays", "seal_height_mm": "--seal-height", "seal_ratio": "--seal-ratio",
    "continuity_delta_mm": "--delta", "cell_diagonal_mm": "--cell", "sweep_step_n": "--sweep-step",
    "press_n": "--press", "mu": "--mu", "n_min": "--nmin", "n_max": "--nmax", "footprint_mm": "--footprint",
    "time_limit_s": "--time-limit", "search_budget": "--search-budget", "table_z_mm": "--table-z", "profile": "--profile",
    "hull": "--hull", "spacing": "--spacing", "continuity_neighbors": "--continuity-neighbors",
}
"""Config fields and the flags that set them (messages name the flag)."""


class UsageError(ConfigError):
    """A bad option or option value; the message names the flag and the fix."""


def flagify(message: str) -> str:
    """A Config message with its field names replaced by the flags that set them."""
    for field, flag in sorted(FLAG_OF_FIELD.items(), key=lambda kv: -len(kv[0])):
        message = re.sub(rf"(?<![\w-]){field}(?![\w])", flag, message)
    return message


# --- value types -------------------------------------------------------------------------


def _g(v: float) -> str:
    return f"{int(v):,}" if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


class number:  # noqa: N801 - used like a type, as argparse's int and float are
    """An argparse type: a finite number (or whole number) in [lo, hi], open at lo if ``lo_open``.

    The range is kept on the object (``lo``, ``hi``, ``lo_open``, ``integer``), so tests and
    documentation read the same numbers the parser checks.
    """

    def __init__(self, flag: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
                 integer: bool = False, unit: str = "", fix: str = "") -> None:
        self.__name__ = flag
        self.lo, self.hi, self.lo_open, self.integer = lo, hi, lo_open, integer
        self.unit = f" {unit}" if unit else ""
        self.tail = f": {fix}" if fix else ""

    def __call__(self, text: str) -> float | int:
        t, u, tail = text.strip(), self.unit, self.tail
        try:
            v = float(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a {'whole ' if self.integer else ''}number{u}, got {text!r}{tail}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite number{u}, got {text!r}{tail}")
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            bound = f"{'above' if self.lo_open else 'at least'} {_g(self.lo)}{u}"
            raise argparse.ArgumentTypeError(f"must be {bound}, got {t}{tail}")
        if self.hi is not None and v > self.hi:
            raise argparse.ArgumentTypeError(f"must be at most {_g(self.hi)}{u}, got {t}{tail}")
        if self.integer:
            if not v.is_integer():
                raise argparse.ArgumentTypeError(f"must be a whole number, got {t}{tail}")
            return int(v)
        return v


def numbers(flag: str, n: int, limit: float = 1e6, what: str = "") -> Callable[[str], list[float]]:
    """An argparse type: ``n`` finite numbers separated by commas (or spaces, or semicolons)."""

    def parse(text: str) -> list[float]:
        parts = [v for v in re.split(r"[,;\s]+", text.strip()) if v != ""]
        try:
            values = [float(v) for v in parts]
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {n} comma-separated numbers{what}, got {text!r}") from None
        if len(values) != n:
            raise argparse.ArgumentTypeError(f"must be {n} comma-separated numbers{what}, got {len(values)} in {text!r}")
        if not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"must be {n} finite numbers{what}, got {text!r}")
        if any(abs(v) > limit for v in values):
            raise argparse.ArgumentTypeError(f"values must be within ±{limit:g}, got {text!r}")
        return values

    parse.__name__ = flag
    return parse


def up_axis(text: str) -> str:
    """An argparse type for --up: ±X, ±Y or ±Z (a missing sign means +)."""
    key = text.strip().upper()
    key = key if key[:1] in "+-" else "+" + key
    if key not in UP_AXES:
        raise argparse.ArgumentTypeError(f"must be one of {' '.join(UP_AXES)} (which of the file's axes points up), got {text!r}")
    return key


# --- the parser -----------------------------------------------------------------------------


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (UsageError), not usage text and exit."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        raise UsageError(f"{message}: see '{self.prog} --help'")


def add_part_options(p: argparse.ArgumentParser) -> None:
    """Options that say what the part is and how to pose it."""
    g = p.add_argument_group("part")
    g.add_argument("--screws", metavar="FILE", help="screw file (YAML, JSON or CSV)")
    g.add_argument("--mass", type=number("--mass", 0, 1e4, lo_open=True, unit="kg", fix="give the part's mass in kg"),
                   metavar="KG", help="part mass in kg (required for non-watertight meshes)")
    g.add_argument("--com", type=numbers("--com", 3, what=" X,Y,Z in mm"), metavar="X,Y,Z",
                   help="centre of mass in mm, posed frame (default: from the mesh)")
    g.add_argument("--density", type=number("--density", 0, 100, lo_open=True, unit="g/cm³", fix="e.g. 1.05 for ABS"),
                   default=1.05, metavar="G_CM3", help="density for watertight meshes without --mass [1.05, ABS]")
    g.add_argument("--units", default="mm", choices=["mm", "m", "in", "cm"], help="length unit of the mesh file [mm]")
    g.add_argument("--up", type=up_axis, default="+Z", metavar="AXIS", help="which file axis points up: +X -X +Y -Y +Z -Z [+Z]")
    g.add_argument("--transform", type=numbers("--transform", 16, what=" (a 4x4 matrix, row-major)"), metavar="M",
                   help="extra 4x4 transform (16 numbers, row-major) in the posed mm frame")


def add_pipeline_options(p: argparse.ArgumentParser) -> None:
    """Options of the candidate pipeline (paper defaults)."""
    d = Config()
    g = p.add_argument_group("pipeline (paper defaults in brackets)")
    g.add_argument("--grid", type=number("--grid", 0, 1000, lo_open=True, unit="mm", fix=f"the ray spacing, e.g. {d.grid_mm:g}"),
                   default=d.grid_mm, metavar="MM", help=f"ray grid spacing [{d.grid_mm}]")
    g.add_argument("--max-rays", type=number("--max-rays", 1, 1e9, integer=True), default=d.max_rays, metavar="N",
                   help=f"cap on grid rays [{d.max_rays:,}]")
    g.add_argument("--k", type=number("--k", 3, 10_000, integer=True, fix=f"the neighbourhood size, e.g. {d.k_neighbors}"),
                   default=d.k_neighbors, help=f"neighbours for SVD normals [{d.k_neighbors}]")
    g.add_argument("--theta", type=number("--theta", 0, 90, unit="degrees"), default=d.theta_deg, metavar="DEG",
                   help=f"max inclination [{d.theta_deg}]")
    g.add_argument("--seal-rays", type=number("--seal-rays", 3, 10_000, integer=True, fix=f"e.g. {d.seal_rays}"),
                   default=d.seal_rays, metavar="M", help=f"rays on the seal ring [{d.seal_rays}]")
    g.add_argument("--seal-height", type=number("--seal-height", 0, 1000, lo_open=True, unit="mm"), default=d.seal_height_mm,
                   metavar="MM", help=f"seal hit distance h [{d.seal_height_mm}]")
    g.add_argument("--seal-ratio", type=number("--seal-ratio", 0, 1, lo_open=True, fix="a fraction, e.g. 0.9"),
                   default=d.seal_ratio, metavar="TAU", help=f"seal ring hit fraction [{d.seal_ratio}]")
    g.add_argument("--seal-disk", action="store_true", help="also require every ray over the cup disk to hit (stricter)")
    g.add_argument("--delta", type=number("--delta", 0, 1000, lo_open=True, unit="mm"), default=d.continuity_delta_mm,
                   metavar="MM", help=f"continuity threshold [{d.continuity_delta_mm}]")
    g.add_argument("--continuity-neighbors", choices=["p3", "visible"], default=d.continuity_neighbors,
                   help="neighbours for the continuity filter: P3 (paper) or all points visible from below [p3]")
    g.add_argument("--cup", default="sgb10", metavar="NAME|FILE", help="balloon-hand model: catalogue name or YAML file [sgb10]")


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """Options of Step 4, the statics and the selection."""
    d = Config()
    g = p.add_argument_group("plan (paper defaults in brackets)")
    g.add_argument("--press", type=number("--press", 0, 1e5, unit="N", fix=f"the screwdriver's press force, e.g. {d.press_n:g}"),
                   default=d.press_n, metavar="N", help=f"required press force [{d.press_n}]")
    g.add_argument("--profile", choices=["default", "paper"], default=None,
                   help="default: the physical judge (compliance model); paper: the paper's method [default]")
    g.add_argument("--time-limit", type=number("--time-limit", 0, 1e6, unit="s", fix="seconds, 0 = search to proof"),
                   default=d.time_limit_s, metavar="SECONDS",
                   help=f"search time limit; 0 runs the search to proof [{d.time_limit_s:g}]")
    g.add_argument("--model", choices=["area", "point"], default=None,
                   help="replaced by --profile: point means --profile paper, area --profile default")
    g.add_argument("--mu", type=number("--mu", 0, 10, fix=f"a friction coefficient, e.g. {d.mu:g}"), default=d.mu,
                   help=f"friction coefficient of the balloon on the part (judge, LP bound, MuJoCo) [{d.mu}]")
    g.add_argument("--nmin", type=number("--nmin", 1, 4, integer=True), default=d.n_min, help=f"fewest modules [{d.n_min}]")
    g.add_argument("--nmax", type=number("--nmax", 1, 4, integer=True), default=d.n_max, help=f"most modules (up to 4) [{d.n_max}]")
    g.add_argument("--cell", type=number("--cell", 0, 1e5, lo_open=True, unit="mm"), default=d.cell_diagonal_mm, metavar="MM",
                   help=f"cell diagonal d [{d.cell_diagonal_mm}]")
    g.add_argument("--spacing", choices=["cells", "distance"], default=d.spacing,
                   help="one module per cell (paper) or pairwise distance >= the cup's footprint [cells]")
    g.add_argument("--footprint", type=number("--footprint", 0, 1e5, lo_open=True, unit="mm"), metavar="MM",
                   help="module footprint for --spacing distance [the cup's]")
    g.add_argument("--hull", choices=["disks", "offsets"], default=d.hull,
                   help="support region: hull of the contact disks, or the paper's ±r·n points [disks]")
    g.add_argument("--sweep-step", type=number("--sweep-step", 0, 1e5, lo_open=True, unit="N"), default=d.sweep_step_n,
                   metavar="N", help=f"press sweep step for the curves [{d.sweep_step_n}]")
    g.add_argument("--table-z", type=number("--table-z", -1e6, 1e6, unit="mm"), metavar="MM",
                   help="table height in the posed frame [lowest contact at mid-stroke]")
    g.add_argument("--search-budget", type=number("--search-budget", 1, 1e12, integer=True, fix="e.g. 4000000"),
                   default=None, metavar="N",
                   help="stop each n-module search after N node tuples (the same point on any machine, unlike "
                        "--time-limit; with --time-limit 0 the budget alone stops it) [no budget]")
    g.add_argument("--no-report", action="store_true", help="write plan.json and Table I only (no figures, cell sheet or report.html)")
    t = ToolSpec()
    a = p.add_argument_group("access (the modules' columns and bases, the table, the screwdriver; docs/access.md)")
    a.add_argument("--table", type=numbers("--table", 4, what=" X0,Y0,X1,Y1 in mm (posed frame)"), metavar="X0,Y0,X1,Y1",
                   help="the table's usable rectangle: every base must lie on it [unbounded]")
    a.add_argument("--tool-diameter", type=number("--tool-diameter", 0, 1e4, lo_open=True, unit="mm"), default=t.diameter_mm,
                   metavar="MM", help=f"screwdriver body diameter, kept clear of the modules [{t.diameter_mm:g}]")
    a.add_argument("--tool-length", type=number("--tool-length", 0, 1e5, lo_open=True, unit="mm"), default=t.length_mm,
                   metavar="MM", help=f"screwdriver body length behind the screw [{t.length_mm:g}]")
    a.add_argument("--no-access", action="store_true",
                   help="plan collision-blind (report the collisions, do not avoid them), as the paper profile does")


def add_uncertainty_options(g: Any) -> None:
    """The uncertainty set: a file and the flags of :data:`vacfix.robust.uncertainty.FLAGS` over it (docs/robustness-plans.md)."""
    g.add_argument("--uncertainty", metavar="FILE",
                   help="uncertainty set (YAML or JSON; fields com_mm, com_shape, mass_rel, mu_range, ...) [vacfix's defaults]")
    g.add_argument("--com-tol", type=numbers("--com-tol", 3, 1e4, " X,Y,Z in mm"), metavar="X,Y,Z",
                   help="COM half-widths (box) or semi-axes (ellipsoid) in mm [10,10,5]")
    g.add_argument("--com-shape", choices=["box", "ellipsoid"], default=None, help="shape of the COM region [box]")
    g.add_argument("--mass-tol", type=number("--mass-tol", 0, 0.9, fix="a fraction, e.g. 0.2 for +-20 %"), metavar="FRACTION",
                   help="mass within nominal x (1 +- this) [0.2]")
    g.add_argument("--mu-range", type=numbers("--mu-range", 2, 5, " LO,HI"), metavar="LO,HI", help="friction coefficient range [0.3,0.7]")
    g.add_argument("--stiffness-scale", type=numbers("--stiffness-scale", 2, 1e3, " LO,HI"), metavar="LO,HI",
                   help="factor on both balloon stiffnesses [0.7,1.3]")
    g.add_argument("--stiffness-ratio", type=numbers("--stiffness-ratio", 2, 1e3, " LO,HI"), metavar="LO,HI",
                   help="further factor on k_t alone [0.7,1.3]")
    g.add_argument("--press-tol", type=number("--press-tol", 0, 100, unit="mm"), metavar="MM",
                   help="the tool lands within +- this of the screw, normal to its axis [1]")
    g.add_argument("--press-cone", type=number("--press-cone", 0, 30, unit="degrees"), metavar="DEG",
                   help="the tool pushes within this angle of the screw axis [5]")
    g.add_argument("--placement-tol", type=number("--placement-tol", 0, 100, unit="mm"), metavar="MM",
                   help="each module's base within +- this of its planned x and y [1]")
    g.add_argument("--cone-sides", type=number("--cone-sides", 3, 64, integer=True), metavar="N",
                   help="sides of the polygon around the press cone (load cases; more is tighter) [8]")
    g.add_argument("--placement-samples", type=number("--placement-samples", 1, 4096, integer=True), metavar="N",
                   help="most placement draws per configuration [64]")


def add_robust_options(p: argparse.ArgumentParser) -> None:
    """``--robust`` and the uncertainty set of ``plan`` and ``demo`` (every plan reports whether it is robust)."""
    g = p.add_argument_group("robustness (every plan reports its worst case over the uncertainty set; docs/robustness-plans.md)")
    g.add_argument("--robust", action="store_true",
                   help="choose the plan by its worst case over the uncertainty set (the robust search), not at the nominal point")
    add_uncertainty_options(g)


UNCERTAINTY_FLAGS = ("com_tol", "com_shape", "mass_tol", "mu_range", "stiffness_scale", "stiffness_ratio", "press_tol", "press_cone",
                     "placement_tol", "cone_sides", "placement_samples")
"""The argparse names of the uncertainty flags (see :func:`uncertainty_from_args`)."""


def uncertainty_given(args: argparse.Namespace) -> bool:
    """The invocation names an uncertainty set (a file or any flag)."""
    return bool(getattr(args, "uncertainty", None)) or any(getattr(args, k, None) is not None for k in UNCERTAINTY_FLAGS)


def uncertainty_from_args(args: argparse.Namespace, base: Any = None) -> Any:
    """The uncertainty set of ``--uncertainty FILE`` and the flags over it (over ``base``, else the defaults).

    Raises:
        ConfigError: the file's or a flag's problem, naming the file or the flag and the fix.
    """
    from vacfix.robust.uncertainty import UncertaintySet, load_uncertainty, uncertainty_from_flags

    uset = base if base is not None else UncertaintySet()
    if getattr(args, "uncertainty", None):
        uset = load_uncertainty(args.uncertainty, uset)
    fields = {"com_mm": args.com_tol, "com_shape": args.com_shape, "mass_rel": args.mass_tol, "mu_range": args.mu_range,
              "stiffness_scale": args.stiffness_scale, "stiffness_ratio": args.stiffness_ratio, "press_point_mm": args.press_tol,
              "press_cone_deg": args.press_cone, "placement_mm": args.placement_tol, "cone_sides": args.cone_sides,
              "placement_samples": args.placement_samples}
    try:
        return uncertainty_from_flags(fields, uset)
    except UsageError:
        raise
    except ConfigError as exc:
        raise UsageError(str(exc)) from None


def add_output_options(p: argparse.ArgumentParser, default: str | None) -> None:
    g = p.add_argument_group("output")
    g.add_argument("--out", default=default, required=default is None, metavar="DIR", help="output folder")
    g.add_argument("--force", action="store_true",
                   help="replace an output folder that lacks vacfix's marker but holds only vacfix's files")
    add_common(g)


def add_common(g: Any) -> None:
    g.add_argument("--quiet", action="store_true", help="no progress lines")
    g.add_argument("--debug", action="store_true", help="show full tracebacks")


def build_parser() -> argparse.ArgumentParser:
    """The ``vacfix`` parser; each subcommand's ``func`` is set by :mod:`vacfix.cli.commands`."""
    from vacfix.cli import commands as c

    parser = Parser(prog="vacfix", description="Plan vacuum fixtures (balloon suction cups) for robotic disassembly.")
    parser.add_argument("--version", action="version", version=f"vacfix {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    p = sub.add_parser("candidates", help="Steps 1-3: contact candidates of a mesh and the stage-count table")
    p.add_argument("mesh", help="mesh file (STL, OBJ, PLY, OFF, GLB)")
    add_part_options(p)
    add_pipeline_options(p)
    add_output_options(p, None)
    p.set_defaults(func=c.cmd_candidates)

    p = sub.add_parser("plan", help="plan the fixture: modules, placement, per-screw verdicts, plan.json, Table I")
    p.add_argument("mesh", help="mesh file (STL, OBJ, PLY, OFF, GLB)")
    add_part_options(p)
    add_pipeline_options(p)
    add_plan_options(p)
    add_robust_options(p)
    add_output_options(p, None)
    p.set_defaults(func=c.cmd_plan)

    p = sub.add_parser("report", help="redraw the figures, cell sheet and report.html from a plan.json (no recomputation)")
    p.add_argument("plan", help="plan.json, or the folder that holds it")
    p.add_argument("--mesh", metavar="FILE", help="the mesh, if it has moved since the plan was made")
    p.add_argument("--out", metavar="DIR", help="output folder [the plan's folder: the report's files are added to it]")
    p.add_argument("--force", action="store_true", help="replace an --out folder that lacks vacfix's marker but holds only vacfix's files")
    add_common(p)
    p.set_defaults(func=c.cmd_report)

    p = sub.add_parser("export-mjcf", help="write a MuJoCo scene (MJCF) of a plan's fixture")
    p.add_argument("plan", help="plan.json, or the folder that holds it")
    p.add_argument("--n", type=number("--n", 1, 4, integer=True), help="which configuration (number of modules) [the plan's]")
    p.add_argument("--mesh", metavar="FILE", help="the mesh, if it has moved since the plan was made")
    p.add_argument("--out", metavar="FILE", help="MJCF file [scene.xml beside plan.json]")
    p.add_argument("--force", action="store_true", help="overwrite existing files not written by vacfix")
    add_common(p)
    p.set_defaults(func=c.cmd_export_mjcf)

    p = sub.add_parser("simulate", help="check a plan in MuJoCo: per-screw verdicts, thresholds, agreement (needs vacfix[sim])")
    p.add_argument("plan", help="plan.json, or the folder that holds it")
    p.add_argument("--screw", metavar="ID", help="only this screw")
    p.add_argument("--mesh", metavar="FILE", help="the mesh, if it has moved since the plan was made")
    p.add_argument("--tol-mm", type=number("--tol-mm", 0, 1000, lo_open=True, unit="mm"), default=None,
                   help="displacement tolerance [the plan's, 1 mm]")
    p.add_argument("--tol-deg", type=number("--tol-deg", 0, 180, lo_open=True, unit="degrees"), default=None,
                   help="tilt tolerance [the plan's, 1 deg]")
    p.add_argument("--experiments", action="store_true", help="also simulate the paper's repeatability study and the rigid-clamp comparison")
    p.add_argument("--video", action="store_true", help="render frames of one screw's ramp (--screw, default the first) where OpenGL is available")
    p.add_argument("--cycles", type=number("--cycles", 1, 10_000, integer=True), default=10, help="press-and-turn cycles per screw [10]")
    p.add_argument("--sigma", type=number("--sigma", 0, 100, unit="mm"), default=1.0, metavar="MM", help="tool misalignment sigma [1 mm]")
    p.add_argument("--torque", type=number("--torque", 0, 1e6, unit="N·mm"), default=300.0, metavar="NMM",
                   help="tool torque while loosening/tightening [300 N·mm]")
    p.add_argument("--clamp-force", type=number("--clamp-force", 0, 1e5, unit="N"), default=50.0, metavar="N",
                   help="clamping force of the rigid two-jaw clamp [50 N]")
    p.add_argument("--seed", type=number("--seed", 0, 2**32 - 1, integer=True), default=0,
                   help="seed of the misalignment and of the Monte-Carlo draws [0]")
    p.add_argument("--samples", type=number("--samples", 1, 100_000, integer=True), default=None, metavar="N",
                   help="also run the Monte-Carlo check: N random members of the uncertainty set (the plan's, or --uncertainty's), "
                        "each screw pressed in MuJoCo; per-screw hold fractions beside the worst-case verdict")
    add_uncertainty_options(p.add_argument_group("uncertainty set of --samples (default: the one in plan.json)"))
    p.add_argument("--out", metavar="DIR", help="output folder [the plan's folder: the simulation's files are added to it]")
    p.add_argument("--force", action="store_true", help="replace an --out folder that lacks vacfix's marker but holds only vacfix's files")
    add_common(p)
    p.set_defaults(func=c.cmd_simulate)

    p = sub.add_parser("batch", help="plan a whole catalogue of parts on Dask: a local cluster, or --scheduler (needs vacfix[batch])")
    p.add_argument("catalog", help="YAML or CSV catalogue (one row per part), or a folder of PART.stl + PART.screws.yaml pairs")
    p.add_argument("--workers", type=number("--workers", 1, 1024, integer=True), metavar="N",
                   help="worker processes of the local Dask cluster [one per core]")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask scheduler (tcp://host:8786) instead")
    add_pipeline_options(p)
    add_plan_options(p)
    add_output_options(p, None)
    p.set_defaults(func=c.cmd_batch)

    p = sub.add_parser("demo", help="plan the bundled example casing (writes vacfix-demo/)")
    add_part_options(p)
    add_pipeline_options(p)
    add_plan_options(p)
    add_robust_options(p)
    add_output_options(p, "vacfix-demo")
    p.set_defaults(func=c.cmd_demo)
    return parser


_NEGATIVE = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)


def _value_flags(parser: argparse.ArgumentParser) -> dict[str, set[str]]:
    """Per subcommand, the options that take one value."""
    out: dict[str, set[str]] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out[name] = {s for a in sub._actions if a.option_strings and a.nargs is None and a.const is None
                             and not isinstance(a, (argparse._StoreTrueAction, argparse._HelpAction))
                             for s in a.option_strings}
    return out


def join_negative_values(argv: list[str], parser: argparse.ArgumentParser) -> list[str]:
    """Let ``--com -10,0,0``, ``--table-z -1e3`` and ``--up -Z`` work: argparse reads such values as options."""
    flags = _value_flags(parser)
    command = next((a for a in argv if a in flags), None)
    takes = flags.get(command or "", set())
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in takes and i + 1 < len(argv):
            v = argv[i + 1]
            if _NEGATIVE.match(v) or (a == "--up" and v.upper() in ("-X", "-Y", "-Z")):
                out.append(f"{a}={v}")
                i += 2
                continue
        out.append(a)
        i += 1
    return out


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """Parse and check the command line (UsageError naming the flag on any problem)."""
    parser = build_parser()
    args, extra = parser.parse_known_args(join_negative_values(list(argv), parser))
    if extra:
        flags = _value_flags(parser).get(args.command or "", set())
        word = extra[0].split("=", 1)[0]
        near = did_you_mean(word, sorted(flags | {"--quiet", "--debug", "--force", "--seal-disk", "--no-report",
                                                  "--experiments", "--video", "--robust"})) if word.startswith("-") else ""
        where = f"vacfix {args.command}" if args.command else "vacfix"
        raise UsageError(f"unknown option or extra argument {extra[0]!r}{near}: see '{where} --help'")
    if getattr(args, "func", None):
        check_args(args)
    return args


# --- combinations -------------------------------------------------------------------------------


def check_args(args: argparse.Namespace) -> None:
    """Checks across flags (each flag's own range was checked when it was parsed)."""
    if hasattr(args, "nmin") and args.nmin > args.nmax:
        raise UsageError(f"--nmin {args.nmin} is more than --nmax {args.nmax}: the fewest modules must not exceed the most")
    if hasattr(args, "press"):
        points = math.floor(args.press / args.sweep_step) + 1
        if points > MAX_SWEEP_POINTS:
            raise UsageError(
                f"--press {args.press:g} N in --sweep-step {args.sweep_step:g} N steps makes {points:,} points of the force "
                f"curves (at most {MAX_SWEEP_POINTS:,}): use --sweep-step {max(args.press / 1000, 1e-3):g} or larger"
            )


def sweep_check(args: argparse.Namespace, n_screws: int) -> None:
    """The force curves hold sweep points x screws values per configuration."""
    points = math.floor(args.press / args.sweep_step) + 1
    if points * n_screws > MAX_SWEEP_VALUES:
        raise UsageError(f"--press {args.press:g} N in --sweep-step {args.sweep_step:g} N steps for {n_screws:,} screws makes "
                         f"{points * n_screws:,} curve points (at most {MAX_SWEEP_VALUES:,}): use a larger --sweep-step")


def config_from_args(args: argparse.Namespace, **overrides: Any) -> Config:
    """The Config an invocation asks for (a Config complaint comes back naming the flag)."""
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
    try:
        return Config(**fields)
    except ConfigError as exc:
        raise UsageError(flagify(str(exc))) from None


def plan_config_from_args(args: argparse.Namespace, warn: Callable[[str], None] | None = None) -> Config:
    """The Config of ``vacfix plan``/``demo`` (``--model``, on its way out, picks the profile when --profile is not given)."""
    profile = args.profile
    if args.model is not None:
        implied = "paper" if args.model == "point" else "default"
        if profile is None:
            profile = implied
        if warn is not None:
            warn(f"--model is replaced by --profile: --model {args.model} is --profile {implied}")
    return config_from_args(
        args,
        press_n=args.press,
        mu=args.mu,
        n_min=args.nmin,
        n_max=args.nmax,
        cell_diagonal_mm=args.cell,
        spacing=args.spacing,
        footprint_mm=args.footprint,
        hull=args.hull,
        sweep_step_n=args.sweep_step,
        table_z_mm=args.table_z,
        profile=profile or "default",
        time_limit_s=float(args.time_limit),
        search_budget=getattr(args, "search_budget", None),
    )


def access_from_args(args: argparse.Namespace, cup: Any) -> Any:
    """The access settings of ``--table``, ``--tool-*`` and ``--no-access``, the module from the cup file."""
    from vacfix.access import AccessSettings, Table, module_for_cup

    table = Table(*args.table) if getattr(args, "table", None) else Table()
    tool = dataclasses.replace(ToolSpec(), diameter_mm=float(args.tool_diameter), length_mm=float(args.tool_length))
    where = f"cup file '{args.cup}'" if str(getattr(args, "cup", "")).lower() != cup.name.lower() else f"cup {cup.name!r}"
    module = module_for_cup(cup, cup.module, f"{where}, module")
    return AccessSettings(module=module, table=table, tool=tool, constrain=not args.no_access)


def density_warning(args: argparse.Namespace) -> str | None:
    """A warning for an implausible --density, else None."""
    lo, hi = DENSITY_PLAUSIBLE
    d = getattr(args, "density", None)
    if d is not None and args.mass is None and not lo <= d <= hi:
        return f"--density {d:g} g/cm³ is implausible for a solid part ({lo:g}-{hi:g} g/cm³): is it in g/cm³?"
    return None
