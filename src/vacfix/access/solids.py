"""Triangle soups and the meshes of the solids: module pieces, the tool, the table.

:class:`TriangleSoup` holds a mesh's triangles with an XY bin grid, and answers
"lowest / highest z over a footprint" exactly (see :mod:`vacfix.access._kernels`).
Round solids are meshed as *circumscribed* polygons (``SIDES`` sides), so a
polygonal cylinder contains the true one: a check against it errs on the safe
side by at most r·(1/cos(π/SIDES) - 1) (0.12 % of the radius).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access import _kernels as k
from vacfix.access.geometry import ModuleGeometry, Table, ToolSpec

SIDES = 64
"""Sides of the polygon that stands for a circle in a solid's mesh."""


class TriangleSoup:
    """A triangle mesh (no topology needed) with a bin grid for footprint queries.

    Args:
        vertices: (V, 3) mm.
        faces: (F, 3) indices into vertices.
        cell: side of the XY bins (mm); about the size of the footprints queried.
    """

    def __init__(self, vertices: NDArray[np.float64], faces: NDArray[np.int64], cell: float = 10.0) -> None:
        v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        self.vertices = v
        self.faces = f
        self.tris: NDArray[np.float64] = np.ascontiguousarray(v[f])
        """(F, 3, 3) corner coordinates of every triangle (mm)."""
        self._cell = float(cell)
        self._bins: tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]] | None = None

    @classmethod
    def of(cls, mesh: Any, cell: float = 10.0) -> TriangleSoup:
        """A soup from a TriangleSoup, a PosedMesh, a trimesh or a (vertices, faces) pair."""
        if isinstance(mesh, TriangleSoup):
            return mesh
        inner = getattr(mesh, "mesh", mesh)  # PosedMesh -> trimesh
        if hasattr(inner, "vertices") and hasattr(inner, "faces"):
            return cls(np.asarray(inner.vertices), np.asarray(inner.faces), cell)
        vertices, faces = mesh
        return cls(vertices, faces, cell)

    @property
    def n_faces(self) -> int:
        return int(self.tris.shape[0])

    def _grid(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        if self._bins is None:
            self._bins = k.build_bins(self.tris, self._cell)
        return self._bins

    def lowest_over(self, centres: NDArray[np.float64], shape: str, a: float, b: float = 0.0) -> NDArray[np.float64]:
        """Lowest z of the soup over footprints at each centre (exact; see :mod:`vacfix.access._kernels`).

        Args:
            centres: (Q, 2) XY of the footprints' centres (mm).
            shape: 'disk' (radius a) or 'rect' (half sides a along x, b along y).

        Returns:
            (Q,) lowest z, +inf where the soup has no point over the footprint.
        """
        c = np.ascontiguousarray(np.asarray(centres, dtype=np.float64).reshape(-1, 2))
        if c.shape[0] == 0:
            return np.zeros(0)
        grid, start, items = self._grid()
        kind = k.DISK if shape == "disk" else k.RECT
        return k.footprint_lowest(self.tris, grid, start, items, cx=np.ascontiguousarray(c[:, 0]), cy=np.ascontiguousarray(c[:, 1]),
                                  kind=kind, a=float(a), b=float(b))

    def lowest_over_table(self, table: Table) -> float:
        """Lowest z of the soup over the table's rectangle (+inf if none lies over it)."""
        if not table.bounded:
            return float(self.tris[:, :, 2].min()) if self.n_faces else math.inf
        lo = self.tris[:, :, :2].min(axis=(0, 1))
        hi = self.tris[:, :, :2].max(axis=(0, 1))
        x0, x1 = max(table.x0, lo[0] - 1.0), min(table.x1, hi[0] + 1.0)
        y0, y1 = max(table.y0, lo[1] - 1.0), min(table.y1, hi[1] + 1.0)
        if x0 > x1 or y0 > y1:
            return math.inf
        centre = np.array([[0.5 * (x0 + x1), 0.5 * (y0 + y1)]])
        return float(self.lowest_over(centre, "rect", 0.5 * (x1 - x0), 0.5 * (y1 - y0))[0])


# --- meshes of the solids -------------------------------------------------------------------


def _polygon(radius: float, sides: int = SIDES) -> NDArray[np.float64]:
    """(sides, 2) a regular polygon circumscribing the circle of the radius."""
    t = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    rr = radius / math.cos(math.pi / sides)
    return rr * np.column_stack([np.cos(t), np.sin(t)])


def prism(outline: NDArray[np.float64], z0: float, z1: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed vertical prism over a convex XY outline (m, 2), counter-clockwise, from z0 to z1."""
    m = outline.shape[0]
    v = np.vstack([np.column_stack([outline, np.full(m, z0)]), np.column_stack([outline, np.full(m, z1)])])
    i = np.arange(m)
    j = (i + 1) % m
    sides = np.vstack([np.column_stack([i, j, m + j]), np.column_stack([i, m + j, m + i])])
    fan = np.column_stack([np.zeros(m - 2, dtype=np.int64), np.arange(1, m - 1), np.arange(2, m)])
    faces = np.vstack([sides, fan[:, ::-1], fan + m])
    return v, faces.astype(np.int64)


def rect_outline(cx: float, cy: float, hx: float, hy: float) -> NDArray[np.float64]:
    """(4, 2) counter-clockwise corners of an axis-aligned rectangle."""
    return np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])


def cylinder_along(start: NDArray[np.float64], direction: NDArray[np.float64], t0: float, t1: float, radius: float,
                   sides: int = SIDES) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed circumscribed cylinder of the radius along unit direction, from start + t0·d to start + t1·d."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    e1, e2 = perpendicular_frame(d)
    v, f = prism(_polygon(radius, sides), t0, t1)
    world = np.asarray(start, dtype=np.float64) + v[:, :1] * e1 + v[:, 1:2] * e2 + v[:, 2:3] * d
    return world, f


def perpendicular_frame(d: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two unit vectors e1, e2 with (e1, e2, d) a right-handed orthonormal frame."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(ref, d)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    return e1, e2


def tool_solid(position: NDArray[np.float64], axis: NDArray[np.float64], tool: ToolSpec) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The tool's cylinders (bit and body) for the screw at position pushing along axis, as one mesh."""
    behind = -np.asarray(axis, dtype=np.float64)
    parts = [cylinder_along(position, behind, t0, t1, r) for t0, t1, r in tool.segments()]
    return _join(parts)


def _join(parts: list[tuple[NDArray[np.float64], NDArray[np.int64]]]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    if not parts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    vs, fs, off = [], [], 0
    for v, f in parts:
        vs.append(v)
        fs.append(f + off)
        off += v.shape[0]
    return np.vstack(vs), np.vstack(fs)


@dataclass(frozen=True)
class Piece:
    """One solid of a module placed in the cell."""

    module: int
    """Index of the module in its configuration (0-based)."""
    kind: str
    """'cup', 'column' or 'base'."""
    vertices: NDArray[np.float64]
    """(V, 3) mm."""
    faces: NDArray[np.int64]
    """(F, 3)."""


def column_outline(module: ModuleGeometry, cx: float, cy: float, grow: float = 0.0) -> NDArray[np.float64]:
    """(m, 2) the column's XY outline at (cx, cy), grown by ``grow`` mm."""
    if module.column_radius_mm is not None:
        return _polygon(module.column_radius_mm + grow) + [cx, cy]
    assert module.column_box_mm is not None
    return rect_outline(cx, cy, 0.5 * module.column_box_mm[0] + grow, 0.5 * module.column_box_mm[1] + grow)


def module_pieces(points: NDArray[np.float64], table_z: float, module: ModuleGeometry) -> list[Piece]:
    """The cup, column and base of each module with its contact at points (n, 3), the table at table_z.

    The cup reaches the contact (its face), the column fills the gap from the base's
    top to the cup, the base stands on the table.
    """
    out = []
    hx, hy = module.base_half
    for i, (x, y, z) in enumerate(np.asarray(points, dtype=np.float64).reshape(-1, 3)):
        cup_bottom = z - module.cup_height_mm
        base_top = table_z + module.base_height
        out.append(Piece(i, "cup", *prism(_polygon(module.cup_radius_mm) + [x, y], cup_bottom, z)))
        if cup_bottom > base_top:
            out.append(Piece(i, "column", *prism(column_outline(module, x, y), base_top, cup_bottom)))
        out.append(Piece(i, "base", *prism(rect_outline(x, y, hx, hy), table_z, base_top)))
    return out


def table_slab(table: Table, table_z: float, window_lo: NDArray[np.float64], window_hi: NDArray[np.float64],
               thickness: float = 1.0) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The table top as a thin box under table_z, cut to the table rectangle within an XY window (mm).

    Thin, so that a tool reaching through it reports the table's top (within the thickness) as what it meets.
    """
    x0, y0 = max(table.x0, float(window_lo[0])), max(table.y0, float(window_lo[1]))
    x1, y1 = min(table.x1, float(window_hi[0])), min(table.y1, float(window_hi[1]))
    if x0 >= x1 or y0 >= y1:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return prism(rect_outline(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0), 0.5 * (y1 - y0)), table_z - thickness, table_z)
