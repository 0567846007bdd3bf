"""The small inputs of a run on a mesh (screw file, cup, mesh path), read and checked before any work, and the part.

``vacfix candidates``, ``plan`` and ``demo`` read their inputs here: the screw
and cup files and the mesh's path first (cheap, before the output folder is
taken), the mesh itself (:func:`load_part`, the first heavy step) after.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vacfix.cli.console import Console
from vacfix.cli.settings import density_warning
from vacfix.errors import MeshError
from vacfix.inputs.files import check_regular
from vacfix.io.outdir import check_interrupted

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
