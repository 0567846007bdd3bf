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
