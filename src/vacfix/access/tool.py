"""Tool access: the screwdriver's cylinder behind each screw against the part, the modules and the table.

The tool is coaxial cylinders (``ToolSpec.segments``) along the screw axis behind
the screw point: t in [tip, bit + length] at distance t behind it, i.e. at
position - t·axis. In the tool's frame (the axis along +z, the screw point at the
origin) every obstacle's triangles are tested exactly (:func:`vacfix.access._kernels.tube_query`):

- **clearance**: the smallest radial distance of the obstacle within each
  cylinder's slab, minus the cylinder's radius (mm; negative = the tool
  intersects it; +inf when nothing lies within the tool's length);
- **first hit**: the obstacle point inside the tool's cylinder farthest behind the
  screw, where a tool coming in along its axis meets it first.

A screw is *reachable* when the tool clears the part (clearance >= the tool's
``clearance_mm``); it is *clear* when it also clears every module of a
configuration and the table. A module that blocks a reachable screw's tool is a
collision the search avoids: per candidate, :func:`tool_blockers` tells whether
the tool's solid enters the module's cup or column prism (independent of the
table height) and caps the table height for its base.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access import _kernels as k
from vacfix.access.geometry import ModuleGeometry, Table, ToolSpec
from vacfix.access.solids import TriangleSoup, module_pieces, perpendicular_frame, table_slab, tool_solid
from vacfix.inputs.screws import Screw

InsideTest = Callable[[NDArray[np.float64]], NDArray[np.bool_]]
"""Whether points (Q, 3) lie inside the part's material (for closed meshes)."""


@dataclass(frozen=True)
class TubeHit:
    """One obstacle against one screw's tool."""

    clearance_mm: float
    """min over the tool's cylinders of (radial distance of the obstacle within the slab - radius); +inf: none."""
    first_mm: float
    """Axial distance behind the screw point of the first contact (NaN when the tool clears it)."""
    max_diameter_mm: float
    """Widest body that would clear the obstacle (2 x its radial distance within the body's slab)."""


def tool_frame(screw: Screw) -> NDArray[np.float64]:
    """(3, 3) rows e1, e2, d: the tool's frame, d = -axis (behind the screw)."""
    d = -np.asarray(screw.axis, dtype=np.float64)
    d = d / np.linalg.norm(d)
    e1, e2 = perpendicular_frame(d)
    return np.vstack([e1, e2, d])


def tube_against(tris_world: NDArray[np.float64], screw: Screw, tool: ToolSpec, need: float) -> TubeHit:
    """The tool of one screw against a triangle soup (F, 3, 3) in the world frame.

    Args:
        need: the radial gap that counts as clear (mm): a triangle closer than the radius
            plus ``need`` is a contact for the first hit.
    """
    segs = tool.segments()
    if tris_world.shape[0] == 0:
        return TubeHit(math.inf, math.nan, math.inf)
    frame = tool_frame(screw)
    local = (tris_world - np.asarray(screw.position, dtype=np.float64)) @ frame.T  # (F, 3, 3) in the tool frame
    z = local[:, :, 2]
    t_lo, t_hi = segs[0][0], segs[-1][1]
    near = (z.max(axis=1) >= t_lo) & (z.min(axis=1) <= t_hi)
    tris = np.ascontiguousarray(local[near])
    clearance, first, widest = math.inf, -math.inf, math.inf
    for t0, t1, r in segs:
        rho, hit, _face = k.tube_query(tris, t0, t1, r + need)
        clearance = min(clearance, rho - r)
        if rho < r + need:
            first = max(first, hit)
        widest = 2.0 * rho  # the last segment is the body
    return TubeHit(float(clearance), float(first) if math.isfinite(first) else math.nan, float(widest))


@dataclass(frozen=True)
class ToolAccess:
    """Can the screwdriver reach one screw, and what is in its way."""

    screw_id: str
    reachable: bool
    """The tool clears the part (the screw can be driven at all)."""
    clear: bool
    """The tool also clears every module and the table (always == reachable without a configuration)."""
    clearance_mm: float
    """Smallest clearance over the part, the modules and the table (mm; negative: intersects; inf: nothing near)."""
    part_clearance_mm: float
    """Clearance from the part alone (mm)."""
    max_diameter_mm: float
    """Widest tool body that clears the part (mm)."""
    first_hit: str
    """What a tool coming in along the axis meets first: 'part', 'module 2 column', 'table', or ''."""
    first_hit_mm: float
    """How far behind the screw point that first contact is (mm; NaN when clear)."""
    blocking_modules: tuple[int, ...] = ()
    """Module ids (1-based) whose solids the tool intersects."""
    inside_part: bool = False
    """The tool lies wholly inside the part's material (a screw position inside the part?)."""
    part_first_hit_mm: float = math.nan
    """Where the tool meets the part first (mm behind the screw point; NaN when the part is clear)."""

    @property
    def message(self) -> str:
        """One line for people."""
        if self.clear:
            room = "nothing within its length" if not math.isfinite(self.clearance_mm) else f"clearance {self.clearance_mm:.1f} mm"
            return f"screw {self.screw_id}: the tool reaches it ({room})"
        if self.inside_part:
            return f"screw {self.screw_id}: the tool would lie inside the part: is the screw position inside the material?"
        if not self.reachable:
            return (f"screw {self.screw_id}: the tool cannot reach it: it meets the part {self.part_first_hit_mm:.1f} mm behind the "
                    f"screw point (clearance {self.part_clearance_mm:.1f} mm; the widest tool that passes is Ø{self.max_diameter_mm:.1f} mm)")
        who = ", ".join(f"module {i}" for i in self.blocking_modules) or "the table"
        return (f"screw {self.screw_id}: the fixture blocks the tool ({who}); coming in along its axis it meets {self.first_hit} "
                f"{self.first_hit_mm:.1f} mm behind the screw point (clearance {self.clearance_mm:.1f} mm)")

    def to_dict(self) -> dict[str, Any]:
        """plan.json's per-screw ``tool_access`` entry (null for infinite / undefined numbers)."""

        def num(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {
            "screw": self.screw_id, "reachable": self.reachable, "clear": self.clear, "clearance_mm": num(self.clearance_mm),
            "part_clearance_mm": num(self.part_clearance_mm), "max_tool_diameter_mm": num(self.max_diameter_mm),
            "first_hit": self.first_hit or None, "first_hit_mm": num(self.first_hit_mm),
            "part_first_hit_mm": num(self.part_first_hit_mm), "blocking_modules": list(self.blocking_modules),
            "inside_part": self.inside_part, "message": self.message,
        }


_PROBE_ANGLES = (0.4, 2.5, 4.6)
"""Directions (rad) of the three probe points about the tool's axis, off any grid a CAD part is built on."""


def _inside_tool(screw: Screw, tool: ToolSpec, inside: InsideTest | None) -> bool:
    """With no surface inside the tool's cylinders, the tool is wholly in or wholly out of the material.

    Three points inside the body's cylinder (half its radius off the axis, mid-length) vote, so that
    one vertical line grazing a wall of the part (where a parity count is fragile) cannot decide.
    """
    if inside is None:
        return False
    t0, t1, r = tool.segments()[-1]
    e1, e2, d = tool_frame(screw)
    centre = np.asarray(screw.position) + 0.5 * (t0 + t1) * d
    probes = np.array([centre + 0.5 * r * (np.cos(a) * e1 + np.sin(a) * e2) for a in _PROBE_ANGLES])
    return bool(np.count_nonzero(inside(probes)) >= 2)


def part_access(part: TriangleSoup, screws: Sequence[Screw], tool: ToolSpec, inside: InsideTest | None = None) -> tuple[ToolAccess, ...]:
    """Each screw's tool against the part alone.

    Args:
        part: the part's triangles.
        screws: the screws.
        tool: the screwdriver.
        inside: a point-in-part test (closed meshes) to catch a tool wholly inside the material.
    """
    out = []
    for s in screws:
        hit = tube_against(part.tris, s, tool, tool.clearance_mm)
        # No surface inside the tool's cylinders: the tool lies wholly inside or wholly outside the material.
        within = hit.clearance_mm >= 0 and _inside_tool(s, tool, inside)
        ok = hit.clearance_mm >= tool.clearance_mm and not within
        first = hit.first_mm if not ok else math.nan
        out.append(ToolAccess(
            screw_id=s.id, reachable=ok, clear=ok, clearance_mm=hit.clearance_mm, part_clearance_mm=hit.clearance_mm,
            max_diameter_mm=hit.max_diameter_mm, first_hit="" if ok else "part", first_hit_mm=first,
            blocking_modules=(), inside_part=within, part_first_hit_mm=first,
        ))
    return tuple(out)


def tool_access(part: TriangleSoup, screws: Sequence[Screw], tool: ToolSpec, *, points: NDArray[np.float64] | None = None,
                table_z: float | None = None, module: ModuleGeometry | None = None, table: Table | None = None,
                inside: InsideTest | None = None, part_results: Sequence[ToolAccess] | None = None) -> tuple[ToolAccess, ...]:
    """Each screw's tool against the part and, given a configuration, its modules and the table.

    Args:
        part: the part's triangles.
        screws: the screws.
        tool: the screwdriver.
        points: (n, 3) the configuration's contacts (None: the part only).
        table_z: the configuration's table height (mm).
        module: the modules' solids.
        table: the table's rectangle (the table top is an obstacle too).
        inside: a point-in-part test for closed meshes.
        part_results: :func:`part_access` of the same screws and tool, when already known (the filters have it).
    """
    base = tuple(part_results) if part_results is not None else part_access(part, screws, tool, inside)
    if points is None:
        return base
    if table_z is None or module is None:
        raise ValueError("tool_access: a configuration needs its table_z and module geometry")
    pieces = module_pieces(points, table_z, module)
    lo = np.minimum(part.tris.reshape(-1, 3).min(axis=0), np.asarray([s.position for s in screws]).min(axis=0))
    hi = np.maximum(part.tris.reshape(-1, 3).max(axis=0), np.asarray([s.position for s in screws]).max(axis=0))
    reach = tool.length_mm + tool.bit_length_mm + 2 * max(module.base_box_mm)
    slab_v, slab_f = table_slab(table or Table(), table_z, lo[:2] - reach, hi[:2] + reach)
    out = []
    for s, acc in zip(screws, base):
        best = acc.part_clearance_mm
        first, first_t = acc.first_hit, acc.first_hit_mm
        blocking: set[int] = set()
        on_table = False
        obstacles = [(f"module {pc.module + 1} {pc.kind}", pc.module, pc.vertices[pc.faces]) for pc in pieces]
        if slab_f.shape[0]:
            obstacles.append(("table", -1, slab_v[slab_f]))
        for name, index, tris in obstacles:
            hit = tube_against(tris, s, tool, module.clearance_mm)
            best = min(best, hit.clearance_mm)
            if hit.clearance_mm < module.clearance_mm:
                if index >= 0:
                    blocking.add(index + 1)
                else:
                    on_table = True
                if not math.isfinite(first_t) or hit.first_mm > first_t:
                    first, first_t = name, hit.first_mm
        clear = acc.reachable and not blocking and not on_table
        out.append(ToolAccess(
            screw_id=s.id, reachable=acc.reachable, clear=clear, clearance_mm=best, part_clearance_mm=acc.part_clearance_mm,
            max_diameter_mm=acc.max_diameter_mm, first_hit=first, first_hit_mm=first_t,
            blocking_modules=tuple(sorted(blocking)), inside_part=acc.inside_part, part_first_hit_mm=acc.part_first_hit_mm,
        ))
    return tuple(out)


@dataclass(frozen=True)
class ToolBlockers:
    """Per candidate and screw: does the module under the candidate block the screw's tool?"""

    blocks: NDArray[np.bool_]
    """(C, S) the tool enters the module's cup or column (at any table height)."""
    base_cap: NDArray[np.float64]
    """(C, S) highest table z at which the module's base clears the tool (+inf: never in the way)."""


def tool_blockers(points: NDArray[np.float64], screws: Sequence[Screw], tool: ToolSpec, module: ModuleGeometry,
                  active: Sequence[bool] | None = None) -> ToolBlockers:
    """For every candidate's module and every screw's tool: cup and column hit, and the base's cap.

    Exact per candidate: the cup and column are vertical prisms from the table to the
    contact, so the tool enters them iff its lowest point over the (grown) footprint
    lies below their top; the base's top moves with the table, which the tool's
    lowest point over the base caps.

    Args:
        points: (C, 3) contact candidates.
        screws: the screws.
        tool: the screwdriver.
        module: the modules' solids.
        active: per screw, whether to test it (unreachable screws need not be kept clear).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    c = module.clearance_mm
    blocks = np.zeros((p.shape[0], len(screws)), dtype=bool)
    cap = np.full((p.shape[0], len(screws)), np.inf)
    hx, hy = module.base_half
    for j, s in enumerate(screws):
        if active is not None and not active[j]:
            continue
        v, f = tool_solid(np.asarray(s.position), np.asarray(s.axis), tool)
        solid = TriangleSoup(v, f, cell=10.0)
        xy = p[:, :2]
        cup = solid.lowest_over(xy, "disk", module.cup_radius_mm + c) < p[:, 2]
        if module.column_radius_mm is not None:
            col_low = solid.lowest_over(xy, "disk", module.column_radius_mm + c)
        else:
            assert module.column_box_mm is not None
            col_low = solid.lowest_over(xy, "rect", 0.5 * module.column_box_mm[0] + c, 0.5 * module.column_box_mm[1] + c)
        column = col_low < p[:, 2] - module.cup_height_mm + c
        blocks[:, j] = cup | column
        cap[:, j] = solid.lowest_over(xy, "rect", hx + c, hy + c) - module.base_height - c
    return ToolBlockers(blocks, cap)


def inside_by_parity(caster: Any) -> InsideTest:
    """A point-in-part test for a closed mesh: an odd number of surfaces above the point on its vertical line."""

    def inside(points: NDArray[np.float64]) -> NDArray[np.bool_]:
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        hits = caster.cast_points(pts[:, :2])
        above = hits.z > pts[hits.ray, 2]
        count = np.bincount(hits.ray[above], minlength=pts.shape[0])
        return np.asarray(count % 2 == 1)

    return inside
