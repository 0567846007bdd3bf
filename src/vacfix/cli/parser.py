"""Options: the argument parser, every flag checked before any work, and flags -> Config.

The parser and its reading of the command line live here; the value types in
:mod:`vacfix.cli.flags`, the option groups in :mod:`vacfix.cli.options` and the
checks across flags and flags -> Config in :mod:`vacfix.cli.settings` (their
names are importable from here too). Each subcommand's ``func`` is its function
in :mod:`vacfix.cli.commands`, which imports nothing of this module. This module
imports no numpy, so ``vacfix --help`` and option errors come back at once.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from typing import Any

from vacfix import __version__
from vacfix.cli.flags import FLAG_OF_FIELD, UP_AXES, UsageError, flagify, number, numbers, up_axis
from vacfix.cli.options import (
    add_common,
    add_output_options,
    add_part_options,
    add_pipeline_options,
    add_plan_options,
    add_robust_options,
    add_uncertainty_options,
)
from vacfix.cli.settings import (
    DENSITY_PLAUSIBLE,
    MAX_SWEEP_POINTS,
    MAX_SWEEP_VALUES,
    UNCERTAINTY_FLAGS,
    access_from_args,
    check_args,
    config_from_args,
    density_warning,
    plan_config_from_args,
    sweep_check,
    uncertainty_from_args,
    uncertainty_given,
)
from vacfix.inputs.safeyaml import did_you_mean

__all__ = [
    "DENSITY_PLAUSIBLE",
    "FLAG_OF_FIELD",
    "MAX_SWEEP_POINTS",
    "MAX_SWEEP_VALUES",
    "UNCERTAINTY_FLAGS",
    "UP_AXES",
    "Parser",
    "UsageError",
    "access_from_args",
    "add_common",
    "add_output_options",
    "add_part_options",
    "add_pipeline_options",
    "add_plan_options",
    "add_robust_options",
    "add_uncertainty_options",
    "build_parser",
    "check_args",
    "config_from_args",
    "density_warning",
    "flagify",
    "join_negative_values",
    "number",
    "numbers",
    "parse_args",
    "plan_config_from_args",
    "sweep_check",
    "uncertainty_from_args",
    "uncertainty_given",
    "up_axis",
]

MESH_HELP = "mesh file (STL, OBJ, PLY, OFF, GLB)"
PLAN_HELP = "plan.json, or the folder that holds it"
MOVED_MESH_HELP = "the mesh, if it has moved since the plan was made"
REPLACE_HELP = "replace an --out folder that lacks vacfix's marker but holds only vacfix's files"


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (UsageError), not usage text and exit."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        raise UsageError(f"{message}: see '{self.prog} --help'")


def build_parser() -> argparse.ArgumentParser:
    """The ``vacfix`` parser; each subcommand's ``func`` is set by :mod:`vacfix.cli.commands`."""
    import vacfix.cli.commands as c

    parser = Parser(prog="vacfix", description="Plan vacuum fixtures (balloon suction cups) for robotic disassembly.")
    parser.add_argument("--version", action="version", version=f"vacfix {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    _candidates_parser(sub).set_defaults(func=c.cmd_candidates)
    _plan_parser(sub).set_defaults(func=c.cmd_plan)
    _report_parser(sub).set_defaults(func=c.cmd_report)
    _export_mjcf_parser(sub).set_defaults(func=c.cmd_export_mjcf)
    _simulate_parser(sub).set_defaults(func=c.cmd_simulate)
    _batch_parser(sub).set_defaults(func=c.cmd_batch)
    _demo_parser(sub).set_defaults(func=c.cmd_demo)
    return parser


# --- the subcommands --------------------------------------------------------------------------


def _candidates_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix candidates MESH``: Steps 1-3."""
    p: argparse.ArgumentParser = sub.add_parser("candidates", help="Steps 1-3: contact candidates of a mesh and the stage-count table")
    p.add_argument("mesh", help=MESH_HELP)
    add_part_options(p)
    add_pipeline_options(p)
    add_output_options(p, None)
    return p


def _plan_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix plan MESH``: the whole fixture."""
    p: argparse.ArgumentParser = sub.add_parser(
        "plan", help="plan the fixture: modules, placement, per-screw verdicts, plan.json, Table I")
    p.add_argument("mesh", help=MESH_HELP)
    add_part_options(p)
    add_pipeline_options(p)
    add_plan_options(p)
    add_robust_options(p)
    add_output_options(p, None)
    return p


def _report_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix report PLAN``: the report's files redrawn from a plan.json."""
    p: argparse.ArgumentParser = sub.add_parser(
        "report", help="redraw the figures, cell sheet and report.html from a plan.json (no recomputation)")
    p.add_argument("plan", help=PLAN_HELP)
    p.add_argument("--mesh", metavar="FILE", help=MOVED_MESH_HELP)
    p.add_argument("--out", metavar="DIR", help="output folder [the plan's folder: the report's files are added to it]")
    p.add_argument("--force", action="store_true", help=REPLACE_HELP)
    add_common(p)
    return p


def _export_mjcf_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix export-mjcf PLAN``: a MuJoCo scene of the fixture."""
    p: argparse.ArgumentParser = sub.add_parser("export-mjcf", help="write a MuJoCo scene (MJCF) of a plan's fixture")
    p.add_argument("plan", help=PLAN_HELP)
    p.add_argument("--n", type=number("--n", 1, 4, integer=True), help="which configuration (number of modules) [the plan's]")
    p.add_argument("--mesh", metavar="FILE", help=MOVED_MESH_HELP)
    p.add_argument("--out", metavar="FILE", help="MJCF file [scene.xml beside plan.json]")
    p.add_argument("--force", action="store_true", help="overwrite existing files not written by vacfix")
    add_common(p)
    return p


def _simulate_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix simulate PLAN``: the plan checked in MuJoCo."""
    p: argparse.ArgumentParser = sub.add_parser(
        "simulate", help="check a plan in MuJoCo: per-screw verdicts, thresholds, agreement (needs vacfix[sim])")
    p.add_argument("plan", help=PLAN_HELP)
    p.add_argument("--screw", metavar="ID", help="only this screw")
    p.add_argument("--mesh", metavar="FILE", help=MOVED_MESH_HELP)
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
    p.add_argument("--force", action="store_true", help=REPLACE_HELP)
    add_common(p)
    return p


def _batch_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix batch CATALOG``: a catalogue of parts on Dask."""
    p: argparse.ArgumentParser = sub.add_parser(
        "batch", help="plan a whole catalogue of parts on Dask: a local cluster, or --scheduler (needs vacfix[batch])")
    p.add_argument("catalog", help="YAML or CSV catalogue (one row per part), or a folder of PART.stl + PART.screws.yaml pairs")
    p.add_argument("--workers", type=number("--workers", 1, 1024, integer=True), metavar="N",
                   help="worker processes of the local Dask cluster [one per core]")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask scheduler (tcp://host:8786) instead")
    add_pipeline_options(p)
    add_plan_options(p)
    add_output_options(p, None)
    return p


def _demo_parser(sub: Any) -> argparse.ArgumentParser:
    """``vacfix demo``: the bundled example casing."""
    p: argparse.ArgumentParser = sub.add_parser("demo", help="plan the bundled example casing (writes vacfix-demo/)")
    add_part_options(p)
    add_pipeline_options(p)
    add_plan_options(p)
    add_robust_options(p)
    add_output_options(p, "vacfix-demo")
    return p


# --- reading the command line ---------------------------------------------------------------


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
