"""Can the robot reach the screw, and do the modules fit: fixture collisions and tool access.

The pieces, in the order a plan uses them:

- :class:`ModuleGeometry` (cup, column, base, stroke, clearance; SGB-10 defaults are
  assumptions), :class:`Table` (``--table X0,Y0,X1,Y1``), :class:`ToolSpec` (the
  screwdriver, 30 x 150 mm by default);
- :func:`candidate_filters`: the per-candidate keep-mask with a reason per drop
  (column/cup against the part, base on the table, a table height that clears the
  base, the module out of every reachable screw's tool path);
- :func:`bases_overlap` / :func:`bases_overlap_matrix` / :func:`node_bases_must_overlap`:
  the pairwise rule the search applies;
- :func:`tool_access`: per screw, whether the tool reaches it, its clearance, what it
  meets first (the part alone, or with a configuration's modules and the table);
- :func:`check_configuration`: one configuration at its table height, for plan.json
  and the pictures (:mod:`vacfix.access.draw`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from vacfix.access.check import FixtureCheck, check_configuration
    from vacfix.access.collide import BACKENDS, CollisionBackendMissing, fcl_available, fcl_part_access
    from vacfix.access.filters import REASON_TITLES, REASONS, CandidateAccess, candidate_filters
    from vacfix.access.fixture import (
        ModuleCheck,
        bases_overlap,
        bases_overlap_matrix,
        centred_table_z,
        module_clearances,
        node_bases_must_overlap,
        table_range,
    )
    from vacfix.access.geometry import (
        SGB10_MODULE,
        AccessSettings,
        ModuleGeometry,
        ModuleGeometryError,
        Table,
        ToolSpec,
        load_module,
        module_for_cup,
        parse_table,
    )
    from vacfix.access.solids import TriangleSoup
    from vacfix.access.tool import ToolAccess, inside_by_parity, part_access, tool_access, tool_blockers


_LAZY: dict[str, str] = {
    "AccessSettings": "vacfix.access.geometry",
    "BACKENDS": "vacfix.access.collide",
    "CandidateAccess": "vacfix.access.filters",
    "CollisionBackendMissing": "vacfix.access.collide",
    "FixtureCheck": "vacfix.access.check",
    "ModuleCheck": "vacfix.access.fixture",
    "ModuleGeometry": "vacfix.access.geometry",
    "ModuleGeometryError": "vacfix.access.geometry",
    "REASONS": "vacfix.access.filters",
    "REASON_TITLES": "vacfix.access.filters",
    "SGB10_MODULE": "vacfix.access.geometry",
    "Table": "vacfix.access.geometry",
    "ToolAccess": "vacfix.access.tool",
    "ToolSpec": "vacfix.access.geometry",
    "TriangleSoup": "vacfix.access.solids",
    "bases_overlap": "vacfix.access.fixture",
    "bases_overlap_matrix": "vacfix.access.fixture",
    "candidate_filters": "vacfix.access.filters",
    "centred_table_z": "vacfix.access.fixture",
    "check_configuration": "vacfix.access.check",
    "fcl_available": "vacfix.access.collide",
    "fcl_part_access": "vacfix.access.collide",
    "inside_by_parity": "vacfix.access.tool",
    "load_module": "vacfix.access.geometry",
    "module_clearances": "vacfix.access.fixture",
    "module_for_cup": "vacfix.access.geometry",
    "node_bases_must_overlap": "vacfix.access.fixture",
    "parse_table": "vacfix.access.geometry",
    "part_access": "vacfix.access.tool",
    "table_range": "vacfix.access.fixture",
    "tool_access": "vacfix.access.tool",
    "tool_blockers": "vacfix.access.tool",
}
"""Where each public name lives: the compiled collision kernels load on first use, so the command
line's parser (which reads the tool's defaults) starts without numba."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vacfix.access' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "BACKENDS",
    "REASONS",
    "REASON_TITLES",
    "SGB10_MODULE",
    "AccessSettings",
    "CandidateAccess",
    "CollisionBackendMissing",
    "FixtureCheck",
    "ModuleCheck",
    "ModuleGeometry",
    "ModuleGeometryError",
    "Table",
    "ToolAccess",
    "ToolSpec",
    "TriangleSoup",
    "bases_overlap",
    "bases_overlap_matrix",
    "candidate_filters",
    "centred_table_z",
    "check_configuration",
    "fcl_available",
    "fcl_part_access",
    "inside_by_parity",
    "load_module",
    "module_clearances",
    "module_for_cup",
    "node_bases_must_overlap",
    "parse_table",
    "part_access",
    "table_range",
    "tool_access",
    "tool_blockers",
]
