"""vacfix: plan vacuum fixtures of balloon suction cups for robotic disassembly.

The Python API comes first; the ``vacfix`` command is a thin layer on top.
"""

from __future__ import annotations

__version__ = "0.1.0"

from vacfix.candidates import find_candidates
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.record import StageRecord
from vacfix.config import Config
from vacfix.errors import (
    ConfigError,
    CupModelError,
    MeshError,
    NoCandidates,
    OutputError,
    PlanFileError,
    ScrewFileError,
    VacfixError,
)
from vacfix.inputs.cups import SGB10, CupModel, load_cup
from vacfix.inputs.mesh import PosedMesh, load_mesh
from vacfix.inputs.screws import Screw, ScrewFile, load_screws
from vacfix.io.plan_file import load_plan
from vacfix.plan import Configuration, Module, Plan, ScrewVerdict, plan

__all__ = [
    "SGB10",
    "Config",
    "ConfigError",
    "Configuration",
    "CupModel",
    "CupModelError",
    "MeshError",
    "Module",
    "NoCandidates",
    "OutputError",
    "Plan",
    "PlanFileError",
    "PosedMesh",
    "Screw",
    "ScrewFile",
    "ScrewFileError",
    "ScrewVerdict",
    "StageRecord",
    "VacfixError",
    "VerticalRayCaster",
    "__version__",
    "find_candidates",
    "load_cup",
    "load_mesh",
    "load_plan",
    "load_screws",
    "plan",
]
