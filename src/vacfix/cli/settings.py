"""What the flags ask for: checks across flags, and flags -> Config, AccessSettings and UncertaintySet.

Each flag's own range is checked when it is parsed (:mod:`vacfix.cli.flags`);
combinations (``--nmin`` above ``--nmax``, a press sweep of billions of points)
by :func:`check_args`; the sizes that depend on the part (points of the ray
grid, seal rays) by :func:`vacfix.cli.sizes.check_sizes` once the mesh is
loaded. A Config complaint comes back as a UsageError naming the flag. This
module imports no numpy.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable
from typing import Any

from vacfix.access.geometry import ToolSpec
from vacfix.cli.flags import UsageError, flagify
from vacfix.config import Config
from vacfix.errors import ConfigError

MAX_SWEEP_POINTS = 10_000
"""Most points of the press sweep (the force curves)."""
MAX_SWEEP_VALUES = 2_000_000
"""Most sweep points x screws (the curves are held in memory)."""
DENSITY_PLAUSIBLE = (0.05, 25.0)
"""Densities outside this range (g/cm^3) draw a warning."""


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


# --- the uncertainty set ---------------------------------------------------------------------------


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
