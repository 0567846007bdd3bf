"""The option groups of the subcommands, with the paper's defaults in their help.

Each ``add_*`` function adds one group of flags to a sub-parser; the value types
come from :mod:`vacfix.cli.flags`. This module imports no numpy, so ``vacfix --help``
comes back at once.
"""

from __future__ import annotations

import argparse
from typing import Any

from vacfix.access.geometry import ToolSpec
from vacfix.cli.flags import number, numbers, up_axis
from vacfix.config import Config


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


def add_output_options(p: argparse.ArgumentParser, default: str | None) -> None:
    """``--out`` (required unless there is a ``default``), ``--force``, ``--quiet`` and ``--debug``."""
    g = p.add_argument_group("output")
    g.add_argument("--out", default=default, required=default is None, metavar="DIR", help="output folder")
    g.add_argument("--force", action="store_true",
                   help="replace an output folder that lacks vacfix's marker but holds only vacfix's files")
    add_common(g)


def add_common(g: Any) -> None:
    """``--quiet`` and ``--debug``, which every subcommand takes."""
    g.add_argument("--quiet", action="store_true", help="no progress lines")
    g.add_argument("--debug", action="store_true", help="show full tracebacks")
