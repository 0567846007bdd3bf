"""vacfix: plan vacuum fixtures of balloon suction cups for robotic disassembly.

The Python API comes first; the ``vacfix`` command is a thin layer on top.

Importing the package is cheap: each public name is imported from its module
on first use (``vacfix.plan``, ``vacfix.load_mesh``, ...), so the command line
answers ``--help`` and bad options without loading numpy, scipy, trimesh,
matplotlib or numba. Only the error classes are imported at once (the CLI
answers a Ctrl-C with one line from the moment ``vacfix.cli`` starts loading,
so the package's own start-up is kept to those).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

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

if TYPE_CHECKING:
    from vacfix.candidates import find_candidates
    from vacfix.candidates.raycast import VerticalRayCaster
    from vacfix.candidates.record import StageRecord
    from vacfix.config import Config
    from vacfix.inputs.cups import SGB10, CupModel, load_cup
    from vacfix.inputs.mesh import PosedMesh, load_mesh
    from vacfix.inputs.screws import Screw, ScrewFile, load_screws
    from vacfix.io.folder import save_plan
    from vacfix.io.plan_file import PlanFile, read_plan
    from vacfix.pipeline import plan
    from vacfix.results import Configuration, Module, Plan, ScrewVerdict

_LAZY = {
    "Config": "vacfix.config",
    "find_candidates": "vacfix.candidates",
    "VerticalRayCaster": "vacfix.candidates.raycast",
    "StageRecord": "vacfix.candidates.record",
    "SGB10": "vacfix.inputs.cups",
    "CupModel": "vacfix.inputs.cups",
    "load_cup": "vacfix.inputs.cups",
    "PosedMesh": "vacfix.inputs.mesh",
    "load_mesh": "vacfix.inputs.mesh",
    "Screw": "vacfix.inputs.screws",
    "ScrewFile": "vacfix.inputs.screws",
    "load_screws": "vacfix.inputs.screws",
    "read_plan": "vacfix.io.plan_file",
    "PlanFile": "vacfix.io.plan_file",
    "save_plan": "vacfix.io.folder",
    "Configuration": "vacfix.results",
    "Module": "vacfix.results",
    "Plan": "vacfix.results",
    "ScrewVerdict": "vacfix.results",
    "plan": "vacfix.pipeline",
}
"""Public name -> the module it is imported from on first use."""


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'vacfix' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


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
    "PlanFile",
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
    "load_screws",
    "plan",
    "read_plan",
    "save_plan",
]
