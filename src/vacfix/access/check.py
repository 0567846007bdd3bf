"""One configuration at its table height: every module and every screw's tool, for the plan and the pictures."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access.fixture import ModuleCheck, check_modules
from vacfix.access.geometry import ModuleGeometry, Table, ToolSpec
from vacfix.access.solids import TriangleSoup
from vacfix.access.tool import InsideTest, ToolAccess, tool_access
from vacfix.inputs.screws import Screw


@dataclass(frozen=True)
class FixtureCheck:
    """A configuration's modules against the part, the table and each other, and each screw's tool."""

    table_z_mm: float
    """The table height checked (mm)."""
    modules: tuple[ModuleCheck, ...]
    """One per module, in configuration order."""
    table_gap_mm: float
    """The part's lowest point over the table minus (table_z + clearance) (mm; negative: the part reaches the table)."""
    tools: tuple[ToolAccess, ...]
    """One per screw, with the modules and the table as obstacles."""

    @property
    def collides(self) -> bool:
        """Any module collides, or the part reaches into the table."""
        return any(m.collides for m in self.modules) or self.table_gap_mm < 0

    @property
    def unreachable(self) -> tuple[str, ...]:
        """Ids of the screws the tool cannot reach because of the part."""
        return tuple(t.screw_id for t in self.tools if not t.reachable)

    @property
    def blocked_by_fixture(self) -> tuple[str, ...]:
        """Ids of reachable screws whose tool the fixture (a module or the table) blocks."""
        return tuple(t.screw_id for t in self.tools if t.reachable and not t.clear)

    def to_dict(self) -> dict[str, Any]:
        """plan.json's per-configuration ``access`` object."""
        return {
            "table_z_mm": self.table_z_mm,
            "table_gap_mm": self.table_gap_mm if math.isfinite(self.table_gap_mm) else None,
            "collides": self.collides,
            "modules": [m.to_dict() for m in self.modules],
            "tool_access": [t.to_dict() for t in self.tools],
            "unreachable_screws": list(self.unreachable),
            "blocked_by_fixture": list(self.blocked_by_fixture),
        }


def check_configuration(points: NDArray[np.float64], table_z: float, part: Any, screws: Sequence[Screw], module: ModuleGeometry,
                        table: Table | None = None, tool: ToolSpec | None = None, inside: InsideTest | None = None,
                        part_results: Sequence[ToolAccess] | None = None) -> FixtureCheck:
    """Check one configuration with its contacts at points (n, 3) and the table at table_z.

    Args:
        points: (n, 3) the contacts (mm).
        table_z: the table height (mm).
        part: the part (TriangleSoup, PosedMesh, trimesh or (vertices, faces)).
        screws: the screws.
        module: the modules' solids.
        table: the table's rectangle (unbounded when None).
        tool: the screwdriver (default when None).
        inside: point-in-part test for closed meshes.
        part_results: each screw's tool against the part alone, when known (``CandidateAccess.tools``).
    """
    table = table or Table()
    tool = tool or ToolSpec()
    soup = TriangleSoup.of(part)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    tools = tool_access(soup, screws, tool, points=p, table_z=table_z, module=module, table=table, inside=inside,
                        part_results=part_results)
    blocks: list[tuple[str, ...]] = [tuple(t.screw_id for t in tools if i + 1 in t.blocking_modules and t.reachable) for i in range(p.shape[0])]
    modules, table_gap = check_modules(p, table_z, soup, module, table, blocks)
    return FixtureCheck(float(table_z), modules, table_gap, tools)
