"""The mesh–mesh backend: python-fcl, optional, and what vacfix does without it.

vacfix's own checks (:mod:`vacfix.access._kernels`) are exact for what it
collides: triangle soups against vertical prisms (cup, column, base, table) and
coaxial cylinders (the tool). They need no library, are deterministic, and give
what a plan reports and fcl does not: the signed radial clearance (fcl's distance
is 0 as soon as two shapes touch, and its penetration depth for a mesh is not
the radial one) and the first contact along the tool's axis (fcl needs a
bisection over many queries for it).

The FCL backend (``backend="fcl"``, python-fcl, the optional ``[collision]``
extra) answers the same tool-vs-part questions through the Flexible Collision
Library: a ``fcl.Cylinder`` primitive against a BVH of the part's triangles,
clearance and first hit by bisection on the radius and on the cylinder's start.
It is an independent code path the tests hold the exact one against, and the
way to collide shapes vacfix does not model (a tool mesh of your own). It was
chosen over manifold3d because it works on triangle soups (four of the seven
shared meshes are not watertight, which manifold3d refuses) and answers
collision and distance, not booleans; over trimesh's ``CollisionManager``
because that meshes the cylinder (fcl's primitive is exact).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.access.geometry import ToolSpec
from vacfix.access.tool import ToolAccess, tool_frame
from vacfix.errors import VacfixError
from vacfix.inputs.screws import Screw

BACKENDS: tuple[str, ...] = ("exact", "fcl")
"""'exact': vacfix's own triangle tests (always available); 'fcl': python-fcl (optional extra)."""

INSTALL_HINT = "pip install 'vacfix[collision]' (or: pip install python-fcl)"


class CollisionBackendMissing(VacfixError):
    """The collision backend asked for is not installed."""


def load_fcl() -> Any:
    """The ``fcl`` module (python-fcl).

    Raises:
        CollisionBackendMissing: with the install command, when python-fcl is missing.
    """
    try:
        import fcl
    except ImportError as exc:
        raise CollisionBackendMissing(
            f"the 'fcl' collision backend needs python-fcl, which is not installed ({exc}): {INSTALL_HINT}; "
            "or use the default backend 'exact', which needs nothing"
        ) from None
    return fcl


def fcl_available() -> bool:
    """Whether python-fcl can be imported."""
    try:
        load_fcl()
    except CollisionBackendMissing:
        return False
    return True


def check_backend(name: str) -> str:
    """A valid backend name, its library present.

    Raises:
        VacfixError: an unknown name (the valid ones listed); CollisionBackendMissing for 'fcl' without python-fcl.
    """
    if name not in BACKENDS:
        raise VacfixError(f"unknown collision backend {name!r}: use one of {', '.join(BACKENDS)}")
    if name == "fcl":
        load_fcl()
    return name


class FclPart:
    """The part's triangles as an FCL BVH, and a cylinder query against it.

    Args:
        vertices: (V, 3) mm.
        faces: (F, 3).
    """

    def __init__(self, vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> None:
        self._fcl = load_fcl()
        v = np.ascontiguousarray(vertices, dtype=np.float64)
        f = np.ascontiguousarray(faces, dtype=np.int32)
        bvh = self._fcl.BVHModel()
        bvh.beginModel(len(v), len(f))
        bvh.addSubModel(v, f)
        bvh.endModel()
        self._obj = self._fcl.CollisionObject(bvh, self._fcl.Transform())

    def cylinder_collides(self, start: NDArray[np.float64], frame: NDArray[np.float64], t0: float, t1: float, radius: float) -> bool:
        """Whether the cylinder of the radius from start + t0·d to start + t1·d (d = frame[2]) meets the part."""
        if t1 <= t0 or radius <= 0:
            return False
        centre = np.asarray(start, dtype=np.float64) + 0.5 * (t0 + t1) * frame[2]
        tf = self._fcl.Transform(np.ascontiguousarray(frame.T), centre)  # columns e1, e2, d: local z along d
        cyl = self._fcl.CollisionObject(self._fcl.Cylinder(float(radius), float(t1 - t0)), tf)
        return bool(self._fcl.collide(self._obj, cyl, self._fcl.CollisionRequest(), self._fcl.CollisionResult()) > 0)


def _bisect(pred_low: Any, lo: float, hi: float, tol: float) -> float:
    """The boundary between lo (pred True) and hi (pred False), to tol."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if pred_low(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def fcl_part_access(vertices: NDArray[np.float64], faces: NDArray[np.int64], screws: Sequence[Screw], tool: ToolSpec,
                    tol: float = 1e-3, reach: float = 100.0) -> tuple[ToolAccess, ...]:
    """Each screw's tool against the part through FCL (clearance and first hit by bisection, to tol mm).

    A clearance above ``reach`` mm is reported as +inf (nothing near). No point-in-part test:
    FCL, like vacfix's exact backend, tests surfaces.
    """
    part = FclPart(vertices, faces)
    out = []
    for s in screws:
        frame = tool_frame(s)
        pos = np.asarray(s.position, dtype=np.float64)
        clearance, first, widest = math.inf, -math.inf, math.inf
        for t0, t1, r in tool.segments():
            need = r + tool.clearance_mm
            if part.cylinder_collides(pos, frame, t0, t1, 1e-6):
                rho = 0.0
            elif not part.cylinder_collides(pos, frame, t0, t1, r + reach):
                rho = math.inf
            else:
                rho = _bisect(lambda x, p=pos, fr=frame, t0=t0, t1=t1: not part.cylinder_collides(p, fr, t0, t1, x), 1e-6, r + reach, tol)
            clearance = min(clearance, rho - r)
            widest = 2.0 * rho
            if rho < need:
                hit = _bisect(lambda x, p=pos, fr=frame, t1=t1, need=need: part.cylinder_collides(p, fr, x, t1, need), t0, t1, tol)
                first = max(first, hit)
        ok = clearance >= tool.clearance_mm
        out.append(ToolAccess(s.id, ok, ok, float(clearance), float(clearance), float(widest), "" if ok else "part",
                              math.nan if ok else float(first)))
    return tuple(out)
