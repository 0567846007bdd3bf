"""Fixture collisions: each module against the part and the table, and the bases against each other.

Per candidate contact p (its module stands under it), exactly:

- **cup**: inside the cup's radius the part may not come lower than
  z_p - cup_compliance (what the balloon's face can conform to);
- **column**: inside the column's footprint grown by the clearance c, the part
  may not come lower than the column's top + c (the column rises from the table
  to the cup, whatever the extension: this is independent of the table height);
- **base on the table**: the base's rectangle lies inside the table's;
- **base under the part**: the base's top is table_z + base height, so the part
  over the base's footprint (grown by c) caps the table height; with the reach
  (extension in [0, stroke]) each candidate gets an interval of admissible table
  heights [table_lo, table_hi]. A candidate whose interval is empty cannot be used
  at any table height. Within a configuration the table must lie in every
  module's interval: ``max(table_lo) <= min(table_hi)`` generalises the search's
  z-spread <= stroke rule (they are the same while no base is under the part).

Pairwise: two bases overlap iff |dx| < base_x + gap and |dy| < base_y + gap
(:func:`bases_overlap`); the column and cup lie inside the base's footprint
(checked by :class:`ModuleGeometry`), so this one rule keeps modules apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access.geometry import ModuleGeometry, Table
from vacfix.access.solids import TriangleSoup

OVERLAP_TOL = 1e-9
"""Bases closer than their pitch by more than this overlap (mm); the search kernel uses the same."""


# --- pairwise: the bases -------------------------------------------------------------------------


def bases_overlap(xy_a: NDArray[np.float64], xy_b: NDArray[np.float64], module: ModuleGeometry) -> bool:
    """Whether the magnetic bases of modules under contacts a and b (XY, mm) overlap (touching is fine)."""
    px, py = module.base_pitch
    return bool(abs(float(xy_a[0]) - float(xy_b[0])) < px - OVERLAP_TOL and abs(float(xy_a[1]) - float(xy_b[1])) < py - OVERLAP_TOL)


def bases_overlap_matrix(xy: NDArray[np.float64], module: ModuleGeometry) -> NDArray[np.bool_]:
    """(C, C) pairs of candidates whose bases overlap; the diagonal is False."""
    px, py = module.base_pitch
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    dx = np.abs(xy[:, None, 0] - xy[None, :, 0])
    dy = np.abs(xy[:, None, 1] - xy[None, :, 1])
    out = (dx < px - OVERLAP_TOL) & (dy < py - OVERLAP_TOL)
    np.fill_diagonal(out, False)
    return out


def node_bases_must_overlap(box_a: NDArray[np.float64], box_b: NDArray[np.float64], module: ModuleGeometry) -> bool:
    """For two k-d tree nodes with XY boxes (xlo, ylo, xhi, yhi): do *all* member pairs' bases overlap?

    Then no configuration taking one module from each node is admissible, and the
    node tuple can be pruned. True iff even the farthest two points of the boxes
    are closer than the pitch along both x and y. (Two candidates of one node, the
    same box twice, work the same way.)
    """
    px, py = module.base_pitch
    fx = max(float(box_a[2]) - float(box_b[0]), float(box_b[2]) - float(box_a[0]))
    fy = max(float(box_a[3]) - float(box_b[1]), float(box_b[3]) - float(box_a[1]))
    return fx < px - OVERLAP_TOL and fy < py - OVERLAP_TOL


# --- per candidate: the module against the part and the table ------------------------------


@dataclass(frozen=True)
class ModuleClearances:
    """Per candidate: how each piece of its module stands against the part (mm; negative = collides)."""

    cup_gap: NDArray[np.float64]
    """(C,) lowest part z over the cup's disk minus (z_p - cup_compliance); +inf where nothing."""
    column_gap: NDArray[np.float64]
    """(C,) lowest part z over the column's footprint grown by c, minus (column top + c)."""
    base_cap: NDArray[np.float64]
    """(C,) highest table z at which the base clears the part (base top + c below the part over the
    base's footprint grown by c); +inf where no part lies over the base."""
    on_table: NDArray[np.bool_]
    """(C,) the base's rectangle lies on the table."""
    table_cap: float
    """Highest table z that keeps the table plane c below the part (over the table's rectangle)."""
    table_lo: NDArray[np.float64]
    """(C,) lowest table z within the reach (extension = stroke)."""
    table_hi: NDArray[np.float64]
    """(C,) highest admissible table z: the reach (extension = 0), the base cap and the table cap."""


def module_clearances(points: NDArray[np.float64], part: TriangleSoup, module: ModuleGeometry, table: Table) -> ModuleClearances:
    """Every candidate's module against the part and the table (see the module docstring).

    Args:
        points: (C, 3) contact candidates (mm).
        part: the part's triangles.
        module: the module's solids.
        table: the table's rectangle.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    xy, z = p[:, :2], p[:, 2]
    c = module.clearance_mm
    cup_low = part.lowest_over(xy, "disk", module.cup_radius_mm)
    cup_gap = cup_low - (z - module.cup_compliance_mm)
    if module.column_radius_mm is not None:
        col_low = part.lowest_over(xy, "disk", module.column_radius_mm + c)
    else:
        assert module.column_box_mm is not None
        col_low = part.lowest_over(xy, "rect", 0.5 * module.column_box_mm[0] + c, 0.5 * module.column_box_mm[1] + c)
    column_gap = col_low - (z - module.cup_height_mm + c)
    hx, hy = module.base_half
    base_low = part.lowest_over(xy, "rect", hx + c, hy + c)
    base_cap = base_low - module.base_height - c
    on_table = (xy[:, 0] - hx >= table.x0) & (xy[:, 0] + hx <= table.x1) & (xy[:, 1] - hy >= table.y0) & (xy[:, 1] + hy <= table.y1)
    table_cap = part.lowest_over_table(table) - c
    table_lo = z - module.zero_height_mm - module.stroke_mm
    table_hi = np.minimum(np.minimum(z - module.zero_height_mm, base_cap), table_cap)
    return ModuleClearances(cup_gap, column_gap, base_cap, on_table, float(table_cap), table_lo, table_hi)


def table_range(table_lo: NDArray[np.float64], table_hi: NDArray[np.float64]) -> tuple[float, float]:
    """The table heights admissible for a configuration: [max lo, min hi] (empty when lo > hi)."""
    return float(np.max(table_lo)), float(np.min(table_hi))


def centred_table_z(table_lo: NDArray[np.float64], table_hi: NDArray[np.float64]) -> float:
    """The table height in the middle of the configuration's admissible range (NaN when empty)."""
    lo, hi = table_range(table_lo, table_hi)
    return 0.5 * (lo + hi) if lo <= hi + 1e-9 else math.nan


# --- a whole configuration, at its table height -------------------------------------------


@dataclass(frozen=True)
class ModuleCheck:
    """One planned module against the part, the table and the other modules."""

    index: int
    """0-based position in the configuration (module id - 1)."""
    xy: tuple[float, float]
    """Cup axis on the table (mm)."""
    contact_z: float
    extension_mm: float
    """Actuator extension at the table height (mm)."""
    cup_gap_mm: float
    column_gap_mm: float
    base_gap_mm: float
    """Part over the base's footprint (grown by c) minus (base top + c), at this table height."""
    on_table: bool
    in_stroke: bool
    overlaps: tuple[int, ...]
    """Indices of the modules whose bases overlap this one's."""
    blocks: tuple[str, ...] = ()
    """Ids of the screws whose tool this module blocks."""

    @property
    def problems(self) -> tuple[str, ...]:
        out = []
        if self.cup_gap_mm < 0:
            out.append(f"cup meets the part {-self.cup_gap_mm:.1f} mm below what the balloon conforms to")
        if self.column_gap_mm < 0:
            out.append(f"column intersects the part by {-self.column_gap_mm:.1f} mm")
        if self.base_gap_mm < 0:
            out.append(f"base intersects the part by {-self.base_gap_mm:.1f} mm")
        if not self.on_table:
            out.append("base hangs off the table")
        if not self.in_stroke:
            out.append(f"extension {self.extension_mm:.1f} mm outside the stroke")
        if self.overlaps:
            out.append("base overlaps module(s) " + ", ".join(str(i + 1) for i in self.overlaps))
        if self.blocks:
            out.append("blocks the tool of screw(s) " + ", ".join(self.blocks))
        return tuple(out)

    @property
    def collides(self) -> bool:
        return bool(self.problems)

    def to_dict(self) -> dict[str, Any]:
        return {
            "module": self.index + 1, "x_mm": self.xy[0], "y_mm": self.xy[1], "contact_z_mm": self.contact_z,
            "extension_mm": self.extension_mm, "cup_gap_mm": _finite(self.cup_gap_mm), "column_gap_mm": _finite(self.column_gap_mm),
            "base_gap_mm": _finite(self.base_gap_mm), "on_table": self.on_table, "in_stroke": self.in_stroke,
            "overlaps": [i + 1 for i in self.overlaps], "blocks_screws": list(self.blocks), "collides": self.collides,
            "problems": list(self.problems),
        }


def _finite(v: float) -> float | None:
    """JSON has no infinity: None stands for 'nothing there'."""
    return float(v) if math.isfinite(v) else None


def check_modules(points: NDArray[np.float64], table_z: float, part: TriangleSoup, module: ModuleGeometry, table: Table,
                  blocks: list[tuple[str, ...]] | None = None) -> tuple[tuple[ModuleCheck, ...], float]:
    """Each module of a configuration at the given table height; also the table plane's gap to the part.

    Returns:
        the module checks (in configuration order), and the part's lowest point over the
        table minus (table_z + c) (mm, negative: the part reaches into the table).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cl = module_clearances(p, part, module, table)
    overlap = bases_overlap_matrix(p[:, :2], module)
    base_gap = cl.base_cap - table_z
    ext = p[:, 2] - table_z - module.zero_height_mm
    out = []
    for i in range(p.shape[0]):
        out.append(ModuleCheck(
            index=i, xy=(float(p[i, 0]), float(p[i, 1])), contact_z=float(p[i, 2]), extension_mm=float(ext[i]),
            cup_gap_mm=float(cl.cup_gap[i]), column_gap_mm=float(cl.column_gap[i]), base_gap_mm=float(base_gap[i]),
            on_table=bool(cl.on_table[i]), in_stroke=bool(-1e-9 <= ext[i] <= module.stroke_mm + 1e-9),
            overlaps=tuple(int(j) for j in np.flatnonzero(overlap[i])),
            blocks=() if blocks is None else blocks[i],
        ))
    return tuple(out), float(cl.table_cap - table_z)
