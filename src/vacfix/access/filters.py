"""The access checks that depend on one candidate only, as one keep-mask with a reason per drop.

Run after Steps 1-3 and before the search, so the search never sees a candidate
whose module would collide whatever the others do. In order (the first failing
check is the reason):

1. ``cup``: the part dips into the cup below what the balloon conforms to;
2. ``column``: the part enters the actuator column's prism (a rib, a low rim);
3. ``off_table``: the base's rectangle is not on the table;
4. ``no_table_height``: no table height within the stroke keeps the base (and the
   table plane) clear of the part;
5. ``blocks_tool``: the module would block the tool of a screw the tool can reach
   (its cup or column is in the tool's way, or its base is at every admissible
   table height).

What remains for the configuration is pairwise (bases may not overlap:
:func:`vacfix.access.fixture.bases_overlap`) and the table interval
(``table_lo``/``table_hi``: a configuration's table must lie in every module's).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access.fixture import ModuleClearances, module_clearances
from vacfix.access.geometry import ModuleGeometry, Table, ToolSpec
from vacfix.access.solids import TriangleSoup
from vacfix.access.tool import InsideTest, ToolAccess, ToolBlockers, part_access, tool_blockers
from vacfix.inputs.screws import Screw

REASONS: tuple[str, ...] = ("kept", "cup", "column", "off_table", "no_table_height", "blocks_tool")
"""Codes of :attr:`CandidateAccess.reason`; 0 = kept."""

REASON_TITLES = {
    "cup": "the part dips into the cup",
    "column": "the actuator column hits the part",
    "off_table": "the base hangs off the table",
    "no_table_height": "no table height clears the base",
    "blocks_tool": "the module blocks a screw's tool",
}


@dataclass(frozen=True)
class CandidateAccess:
    """Which candidates a module can stand under, and why the others cannot."""

    points: NDArray[np.float64]
    """(C, 3) the candidates checked (mm)."""
    keep: NDArray[np.bool_]
    """(C,) the candidate passes every per-candidate access check."""
    reason: NDArray[np.int8]
    """(C,) index into REASONS of the first check that failed (0 = kept)."""
    clearances: ModuleClearances
    """The module against the part and the table, per candidate."""
    table_lo: NDArray[np.float64]
    """(C,) lowest admissible table z (full extension)."""
    table_hi: NDArray[np.float64]
    """(C,) highest admissible table z: reach, base under the part, table plane, bases clear of the tools."""
    tools: tuple[ToolAccess, ...]
    """Per screw: the tool against the part (reachable or not)."""
    blockers: ToolBlockers
    """Per candidate and screw: the module blocks that screw's tool."""
    stroke_mm: float = 0.0
    """The stroke the table intervals were built with (mm)."""

    def __post_init__(self) -> None:
        c = self.points.shape[0]
        for name in ("keep", "reason", "table_lo", "table_hi"):
            if getattr(self, name).shape != (c,):
                raise ValueError(f"CandidateAccess: {name} must have shape ({c},)")

    @property
    def n_candidates(self) -> int:
        return int(self.points.shape[0])

    @property
    def capped(self) -> NDArray[np.bool_]:
        """(C,) kept candidates whose table interval is narrower than the reach alone (a base over which the part
        or a tool comes low, or the table plane): for them the search's z-spread rule is not the whole reach rule."""
        return np.asarray(self.keep & (self.table_hi < self.table_lo + self.stroke_mm - 1e-9))

    def counts(self) -> dict[str, int]:
        """Candidates kept and dropped per reason."""
        return {name: int(np.count_nonzero(self.reason == k)) for k, name in enumerate(REASONS)}

    def why(self, i: int) -> str:
        """Plain words for candidate i's fate."""
        p = self.points[i]
        head = f"candidate {i} at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm"
        code = REASONS[int(self.reason[i])]
        cl = self.clearances
        if code == "kept":
            return f"{head}: kept (table heights {self.table_lo[i]:.1f} .. {self.table_hi[i]:.1f} mm)"
        detail = {
            "cup": f"the part comes {-cl.cup_gap[i]:.1f} mm below what the balloon conforms to",
            "column": f"the part reaches {-cl.column_gap[i]:.1f} mm into the column",
            "off_table": "its base is not on the table's rectangle",
            "no_table_height": f"the base would need the table below {self.table_hi[i]:.1f} mm but the stroke ends at {self.table_lo[i]:.1f} mm",
            "blocks_tool": "it is in the way of the tool of screw(s) "
            + ", ".join(s.screw_id for s, b in zip(self.tools, self._blocked_screws(i)) if b),
        }[code]
        return f"{head}: dropped: {REASON_TITLES[code]} ({detail})"

    def _blocked_screws(self, i: int) -> NDArray[np.bool_]:
        b = self.blockers
        return np.asarray(b.blocks[i] | (b.base_cap[i] < self.table_lo[i]))

    def to_dict(self) -> dict[str, Any]:
        """plan.json's ``stages.access``: counts per reason, the screws' tool access against the part."""
        return {"counts": self.counts(), "reasons": {k: REASON_TITLES[k] for k in REASONS[1:]},
                "tool_access_part": [t.to_dict() for t in self.tools]}


def candidate_filters(points: NDArray[np.float64], part: Any, screws: Sequence[Screw], module: ModuleGeometry,
                      table: Table | None = None, tool: ToolSpec | None = None, *, inside: InsideTest | None = None,
                      check_tools: bool = True) -> CandidateAccess:
    """Every per-candidate access check (see the module docstring).

    Args:
        points: (C, 3) contact candidates (mm), e.g. ``record.points[record.candidate_index]``.
        part: the part: a :class:`TriangleSoup`, ``PosedMesh``, trimesh or (vertices, faces).
        screws: the screws.
        module: the modules' solids.
        table: the table's rectangle (unbounded when None).
        tool: the screwdriver (the default 30 x 150 mm cylinder when None).
        inside: a point-in-part test for closed meshes (catches a tool inside the material).
        check_tools: also drop candidates whose module blocks a reachable screw's tool.

    Returns:
        The keep-mask, a reason per dropped candidate, and the measurements behind them.
    """
    table = table or Table()
    tool = tool or ToolSpec()
    soup = TriangleSoup.of(part)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cl = module_clearances(p, soup, module, table)
    tools = part_access(soup, screws, tool, inside)
    active = [t.reachable for t in tools] if check_tools else [False] * len(tools)
    blockers = tool_blockers(p, screws, tool, module, active)
    hi_tools = np.minimum(cl.table_hi, blockers.base_cap.min(axis=1)) if len(screws) else cl.table_hi
    reason = np.zeros(p.shape[0], dtype=np.int8)
    tests = [
        ("cup", cl.cup_gap < 0),
        ("column", cl.column_gap < 0),
        ("off_table", ~cl.on_table),
        ("no_table_height", cl.table_lo > cl.table_hi + 1e-9),
        ("blocks_tool", blockers.blocks.any(axis=1) | (cl.table_lo > hi_tools + 1e-9)),
    ]
    for name, bad in tests:
        reason[(reason == 0) & bad] = REASONS.index(name)
    return CandidateAccess(points=p, keep=reason == 0, reason=reason, clearances=cl, table_lo=cl.table_lo, table_hi=hi_tools,
                           tools=tools, blockers=blockers, stroke_mm=module.stroke_mm)
