"""What the figures, the cell sheet and report.html draw from: a read plan, its stage record, the part's footprint.

:class:`PlanView` is built from the typed :class:`~vacfix.io.plan_file.PlanFile`
(never from a raw dict) and the stage record beside it; :class:`Footprint`
is the outline of the part's XY projection, from the mesh (or, without a
mesh, from the step-1 rays that hit it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.record import STAGES, StageRecord
from vacfix.candidates.seat import Seats
from vacfix.inputs.cups import CupModel
from vacfix.io.plan_file import PlanFile
from vacfix.results import Configuration

MODEL_TITLES = {"compliance": "compliance model", "lp": "LP bound", "point": "point model"}
"""How the report names each model."""


@dataclass(frozen=True)
class PlanView:
    """A plan as the report draws it: the checked plan file, its stage record and seats."""

    plan: PlanFile
    """The plan.json, read and checked."""
    record: StageRecord
    """Every P0 point and the stage that dropped it (stages.npz)."""
    seats: Seats
    """The cup seat of each final candidate, in record order."""
    configs: dict[int, Configuration]
    """The best configuration of each n that has one, by n ascending."""

    @staticmethod
    def from_plan(plan: PlanFile, record: StageRecord | None = None, seats: Seats | None = None) -> PlanView:
        """The view of a read plan; the record and seats are loaded from stages.npz unless given."""
        if record is None or seats is None:
            record, seats = plan.load_record()
        configs = {n: c for n, c in sorted(plan.configurations.items()) if c is not None}
        return PlanView(plan=plan, record=record, seats=seats, configs=configs)

    # --- the stage record -------------------------------------------------------------

    @property
    def points(self) -> NDArray[np.float64]:
        """(N, 3) every P0 point (mm, posed frame)."""
        return self.record.points

    @property
    def dropped_at(self) -> NDArray[np.int8]:
        """(N,) index into STAGES of the filter that dropped each point (len(STAGES) = kept)."""
        return self.record.dropped_at

    @property
    def hit_order(self) -> NDArray[np.int64]:
        """(N,) rank of each hit along its ray (0 = lowest)."""
        return self.record.hit_order

    def in_set(self, name: str) -> NDArray[np.bool_]:
        """(N,) mask of the points in P0 .. P4."""
        return self.record.in_set(name)

    def dropped_by(self, stage: str) -> NDArray[np.bool_]:
        """(N,) mask of the points a named filter removed."""
        return self.record.dropped_by(stage)

    # --- the inputs ---------------------------------------------------------------------

    @property
    def cup(self) -> CupModel:
        """The balloon-hand model."""
        return self.plan.cup

    @property
    def com(self) -> NDArray[np.float64]:
        """(3,) centre of mass (mm)."""
        return self.plan.com

    @property
    def screw_ids(self) -> list[str]:
        """The screw ids, in file order."""
        return [s.id for s in self.plan.screws]

    @property
    def screw_positions(self) -> NDArray[np.float64]:
        """(S, 3) screw head centres (mm)."""
        return np.array([s.position for s in self.plan.screws], dtype=np.float64).reshape(-1, 3)

    @property
    def screw_axes(self) -> NDArray[np.float64]:
        """(S, 3) unit directions the tool pushes."""
        return np.array([s.axis for s in self.plan.screws], dtype=np.float64).reshape(-1, 3)

    @property
    def radius(self) -> float:
        """Cup radius r (mm)."""
        return float(self.plan.cup.radius_mm)

    @property
    def f_max(self) -> float:
        """Suction limit of one cup (N)."""
        return float(self.plan.cup.f_max_n)

    @property
    def press(self) -> float:
        """Required press force (N)."""
        return float(self.plan.config.press_n)

    @property
    def sweep(self) -> NDArray[np.float64]:
        """(P,) press forces of the force-evolution curves (N)."""
        return self.plan.sweep

    @property
    def cell_side(self) -> float:
        """Side of the step-4 cells (mm): the diagonal d over sqrt(2)."""
        return float(self.plan.config.cell_diagonal_mm) / math.sqrt(2.0)

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) the posed mesh's bounds (mm)."""
        return self.plan.mesh.bounds

    @property
    def judge(self) -> str:
        """The model whose verdict is the plan's: 'compliance' or 'point'."""
        return self.plan.judge

    @property
    def chosen_n(self) -> int | None:
        """The plan's number of modules (None: no admissible configuration)."""
        return self.plan.chosen_n

    @property
    def chosen(self) -> Configuration | None:
        """The configuration to deploy."""
        return self.plan.chosen


def table1_data(plan: PlanFile) -> tuple[list[str], list[list[float | None]], list[int]]:
    """Table I as :mod:`vacfix.report.tables` takes it: screw ids, per screw the point model's forces at the
    required press (the paper's table) of each block side by side, and the blocks (2P and 3P where present).

    Needs only plan.json, so ``--no-report`` runs can write table1.csv/.md/.tex too.
    """
    present = {n: c for n, c in sorted(plan.configurations.items()) if c is not None}
    blocks: list[int] = [n for n in (2, 3) if n in present] or list(present)[:2]
    rows: list[list[float | None]] = []
    for k in range(len(plan.screws)):
        row: list[float | None] = []
        for n in blocks:
            row += [float(f) for f in present[n].verdicts[k].point_forces]
        rows.append(row)
    return [s.id for s in plan.screws], rows, blocks


# --- the part's footprint ------------------------------------------------------------------


@dataclass(frozen=True)
class Footprint:
    """The outline of the part's XY projection: closed loops, outer ones counter-clockwise, holes clockwise."""

    loops: tuple[NDArray[np.float64], ...]
    """Each (K, 2) mm, posed frame, not repeating its first vertex."""
    is_hole: tuple[bool, ...]
    """Per loop: it bounds a hole (a through-opening of the projection)."""
    resolution_mm: float
    """Pixel size of the rasterised projection the loops were traced on (mm)."""
    source: str
    """'mesh' (the projected triangles) or 'rays' (the step-1 rays that hit the part)."""

    @property
    def outer(self) -> tuple[NDArray[np.float64], ...]:
        """The outer loops (usually one)."""
        return tuple(p for p, h in zip(self.loops, self.is_hole) if not h)

    @property
    def area(self) -> float:
        """Area enclosed (mm^2): outer loops minus holes."""
        return float(sum(abs(_area(p)) * (-1.0 if h else 1.0) for p, h in zip(self.loops, self.is_hole)))

    def contains(self, xy: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(M,) which of the (M, 2) points lie inside (an odd number of loops around them)."""
        from matplotlib.path import Path as MplPath

        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        inside = np.zeros(len(pts), dtype=np.int64)
        for p in self.loops:
            inside += MplPath(p).contains_points(pts)
        return np.asarray(inside % 2 == 1)


def _area(loop: NDArray[np.float64]) -> float:
    """Signed area (mm^2, counter-clockwise positive) of a closed (K, 2) loop."""
    x, y = loop[:, 0], loop[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def simplify_loop(loop: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Douglas-Peucker on a closed (K, 2) loop: every dropped vertex lies within tol of the kept outline."""
    k = len(loop)
    if k <= 4:
        return loop
    # Split the loop at its two mutually farthest vertices (first and the one farthest from it).
    far = int(np.argmax(np.sum((loop - loop[0]) ** 2, axis=1)))
    keep = np.zeros(k, dtype=bool)
    keep[[0, far]] = True
    closed = np.vstack([loop, loop[:1]])
    stack = [(0, far), (far, k)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        p, q = closed[a], closed[b]
        seg = q - p
        mid = closed[a + 1:b]
        length = float(np.hypot(*seg))
        if length == 0.0:
            d = np.hypot(*(mid - p).T)
        else:
            d = np.abs(seg[0] * (mid[:, 1] - p[1]) - seg[1] * (mid[:, 0] - p[0])) / length
        i = int(np.argmax(d))
        if d[i] > tol:
            m = a + 1 + i
            keep[m % k] = True
            stack += [(a, m), (m, b)]
    return np.asarray(loop[keep])


def trace_mask(mask: NDArray[np.bool_], origin: NDArray[np.float64], pixel: float, source: str, tol: float | None = None) -> Footprint:
    """The loops around the True pixels of a (W, H) mask whose pixel (i, j) has its centre at origin + (i, j) * pixel."""
    import contourpy

    padded = np.pad(mask.astype(np.float64), 1)
    gen = contourpy.contour_generator(z=padded.T, line_type="Separate", corner_mask=False)
    loops: list[NDArray[np.float64]] = []
    for line in gen.lines(0.5):
        pts = np.asarray(line, dtype=np.float64)
        if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
            pts = pts[:-1]
        if len(pts) < 3:
            continue
        xy = origin + (pts - 1.0) * pixel
        if abs(_area(xy)) < 4.0 * pixel * pixel:
            continue  # a speck of one or two pixels
        loops.append(simplify_loop(xy, pixel if tol is None else tol))
    from matplotlib.path import Path as MplPath

    holes = []
    for k, p in enumerate(loops):
        around = sum(bool(MplPath(q).contains_point(p[0])) for m, q in enumerate(loops) if m != k)
        holes.append(around % 2 == 1)
    oriented = tuple(p[::-1] if (_area(p) > 0) == h else p for p, h in zip(loops, holes))
    return Footprint(loops=oriented, is_hole=tuple(holes), resolution_mm=float(pixel), source=source)


def _lerp_x(a: NDArray[np.float64], b: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    """x where the segments a -> b (each (R, 2)) cross the heights y (clamped to the segment)."""
    dy = b[:, 1] - a[:, 1]
    s = np.divide(y - a[:, 1], dy, out=np.zeros_like(y), where=dy != 0)
    return np.asarray(a[:, 0] + np.clip(s, 0.0, 1.0) * (b[:, 0] - a[:, 0]))


def rasterize_projection(vertices: NDArray[np.float64], faces: NDArray[np.int64], pixel: float,
                         origin: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.bool_]:
    """(W, H) mask of the pixels the mesh's triangles cover in XY; pixel (i, j) has its centre at origin + (i, j) * pixel.

    Scan conversion: each triangle marks, per pixel row its y-range spans, the run
    of pixel centres between its left and right edge (at least the middle one, so a
    triangle thinner than a pixel still leaves a trace), and each vertex marks its
    pixel. Runs are summed as +1/-1 steps and integrated along each row.
    """
    w, h = size
    p = (np.asarray(vertices, dtype=np.float64)[:, :2] - origin) / pixel
    t = p[np.asarray(faces, dtype=np.int64)]  # (F, 3, 2) in pixel units
    t = np.take_along_axis(t, np.argsort(t[:, :, 1], axis=1)[:, :, None], axis=1)  # vertices by y
    j0 = np.ceil(t[:, 0, 1]).astype(np.int64)
    j1 = np.floor(t[:, 2, 1]).astype(np.int64)
    n_rows = np.maximum(j1 - j0 + 1, 0)
    tri = np.repeat(np.arange(len(t)), n_rows)  # (R,) triangle of each row run
    row = j0[tri] + (np.arange(tri.size) - np.repeat(np.cumsum(n_rows) - n_rows, n_rows))
    y = row.astype(np.float64)
    a, m, b = t[tri, 0], t[tri, 1], t[tri, 2]
    x_long = _lerp_x(a, b, y)
    x_short = np.where(y <= m[:, 1], _lerp_x(a, m, y), _lerp_x(m, b, y))
    xl, xr = np.minimum(x_long, x_short), np.maximum(x_long, x_short)
    mid = np.rint(0.5 * (xl + xr))
    c0 = np.clip(np.minimum(np.ceil(xl), mid), 0, w - 1).astype(np.int64)
    c1 = np.clip(np.maximum(np.floor(xr), mid), 0, w - 1).astype(np.int64)
    row = np.clip(row, 0, h - 1)
    steps = np.bincount(row * (w + 1) + c0, minlength=h * (w + 1)) - np.bincount(row * (w + 1) + c1 + 1, minlength=h * (w + 1))
    cover = np.cumsum(steps.reshape(h, w + 1)[:, :w], axis=1) > 0  # (H, W)
    corner = np.clip(np.rint(p).astype(np.int64), 0, [w - 1, h - 1])
    cover[corner[:, 1], corner[:, 0]] = True
    return np.asarray(cover.T)


def footprint_from_mesh(vertices: NDArray[np.float64], faces: NDArray[np.int64], pixels: int = 1000) -> Footprint:
    """The outline of the union of the mesh's triangles projected on XY, traced on a raster and simplified.

    Args:
        vertices: (V, 3) mm, posed frame.
        faces: (F, 3) vertex indices.
        pixels: raster size along the longer side; the outline is exact to about one pixel.
    """
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
    pixel = max(float(np.max(hi - lo)) / pixels, 1e-6)
    origin = lo - 2.0 * pixel  # two empty pixels around, so every loop closes inside the raster
    w, h = (np.ceil((hi - lo) / pixel).astype(np.int64) + 5).tolist()
    mask = rasterize_projection(v, faces, pixel, origin, (int(w), int(h)))
    return trace_mask(mask, origin, pixel, "mesh")


def footprint_from_record(record: StageRecord) -> Footprint:
    """Without a mesh: the outline of the step-1 rays that hit the part (exact to one grid step)."""
    g = record.grid
    hit = np.zeros(g.nx * g.ny, dtype=bool)
    hit[record.ray] = True
    return trace_mask(hit.reshape(g.nx, g.ny), np.array([g.x0, g.y0]), g.step, "rays", tol=0.5 * g.step)


__all__ = ["MODEL_TITLES", "STAGES", "Footprint", "PlanView", "footprint_from_mesh", "footprint_from_record", "simplify_loop", "table1_data"]
