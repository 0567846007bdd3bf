"""The stage record: every P0 point, its measurements, and the stage that dropped it.

Counts, figures and "why was this point rejected?" all read this one object.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.raycast import GridSpec
from vacfix.errors import VacfixError

STAGES: tuple[str, ...] = ("inclination", "visibility", "below_com", "seal", "continuity")
"""Filter stages in pipeline order. ``dropped_at == len(STAGES)`` means kept (P4)."""

KEPT = len(STAGES)

SET_NAMES: tuple[str, ...] = ("P0", "P1", "P2", "P_support", "P3", "P4")
"""Point sets: SET_NAMES[k] is what survives the first k filters."""

STAGE_TITLES = {
    "inclination": "Step 1: inclination > theta",
    "visibility": "Step 1: not visible from below",
    "below_com": "Step 1: not below the COM",
    "seal": "Step 2: seal ring incomplete",
    "continuity": "Step 3: Z-discontinuity",
}


@dataclass(frozen=True)
class StageRecord:
    """All P0 points and what each filter made of them."""

    grid: GridSpec
    """The step-1 ray grid."""
    points: NDArray[np.float64]
    """(N, 3) mm, P0 points, posed frame, ordered by grid i, j, then z."""
    normals: NDArray[np.float64]
    """(N, 3) unit SVD normals with n·z >= 0."""
    ray: NDArray[np.int64]
    """(N,) flat grid index i * ny + j of each point's ray."""
    hit_order: NDArray[np.int64]
    """(N,) rank of the hit along its ray (0 = lowest)."""
    face: NDArray[np.int64]
    """(N,) mesh face each point lies on."""
    facing_down: NDArray[np.bool_]
    """(N,) the face's outward normal points down (an underside surface)."""
    inclination_deg: NDArray[np.float64]
    """(N,) angle between the normal and +Z (degrees)."""
    seal_ratio: NDArray[np.float64]
    """(N,) fraction of seal-ring rays that hit; NaN where not evaluated."""
    seal_disk_ok: NDArray[np.bool_]
    """(N,) stricter disk test passed (True where off or not evaluated)."""
    max_dz: NDArray[np.float64]
    """(N,) largest |z_q - z_p| over the XY neighbourhood (mm); NaN where not evaluated."""
    dropped_at: NDArray[np.int8]
    """(N,) index into STAGES of the filter that dropped the point, KEPT if it survived."""
    com: NDArray[np.float64]
    """(3,) centre of mass used by the below-COM filter (mm)."""
    radius_mm: float
    """Cup radius used by the seal and continuity filters (mm)."""

    def __post_init__(self) -> None:
        n = self.points.shape[0]
        if self.points.shape != (n, 3) or self.normals.shape != (n, 3):
            raise VacfixError("StageRecord: points and normals must both be (N, 3)")
        for name in ("ray", "hit_order", "face", "facing_down", "inclination_deg", "seal_ratio", "seal_disk_ok", "max_dz", "dropped_at"):
            if getattr(self, name).shape != (n,):
                raise VacfixError(f"StageRecord: {name} must have shape ({n},)")

    @property
    def n_points(self) -> int:
        """Number of P0 points."""
        return int(self.points.shape[0])

    def in_set(self, name: str) -> NDArray[np.bool_]:
        """(N,) mask of the points in a named set (P0, P1, P2, P_support, P3, P4)."""
        try:
            k = SET_NAMES.index(name)
        except ValueError:
            raise VacfixError(f"unknown point set {name!r}: use one of {', '.join(SET_NAMES)}") from None
        return self.dropped_at >= k

    def dropped_by(self, stage: str) -> NDArray[np.bool_]:
        """(N,) mask of the points a named filter removed."""
        return self.dropped_at == STAGES.index(stage)

    @property
    def candidate_index(self) -> NDArray[np.int64]:
        """(C,) indices into the record of the final candidates (P4)."""
        return np.flatnonzero(self.dropped_at == KEPT)

    def counts(self) -> dict[str, int]:
        """Size of each point set, P0 .. P4."""
        return {name: int(np.count_nonzero(self.dropped_at >= k)) for k, name in enumerate(SET_NAMES)}

    def count_table(self) -> list[dict[str, Any]]:
        """Rows (set, count, removed, by) for the stage-count table."""
        counts = self.counts()
        rows = [{"set": "P0", "count": counts["P0"], "removed": 0, "by": "Step 1: ray grid (all hits)"}]
        for k, stage in enumerate(STAGES):
            before, after = counts[SET_NAMES[k]], counts[SET_NAMES[k + 1]]
            rows.append({"set": SET_NAMES[k + 1], "count": after, "removed": before - after, "by": STAGE_TITLES[stage]})
        return rows

    def why(self, index: int) -> str:
        """Plain-language reason point ``index`` was kept or dropped."""
        i = int(index)
        p = self.points[i]
        head = f"point {i} at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) mm"
        stage = int(self.dropped_at[i])
        if stage == KEPT:
            return f"{head}: kept (a final candidate)"
        name = STAGES[stage]
        detail = {
            "inclination": f"its normal is {self.inclination_deg[i]:.1f} deg from +Z",
            "visibility": f"it is hit {int(self.hit_order[i])} surface(s) above the lowest on its ray",
            "below_com": f"it is not below the COM (z = {p[2]:.2f} >= {self.com[2]:.2f} mm)",
            "seal": f"only {self.seal_ratio[i] * 100:.0f}% of the seal ring meets the surface"
            + ("" if self.seal_disk_ok[i] else ", and the cup disk has a hole"),
            "continuity": f"the surface within r varies by {self.max_dz[i]:.2f} mm in Z",
        }[name]
        return f"{head}: dropped by {STAGE_TITLES[name]} ({detail})"
