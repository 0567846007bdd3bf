"""A plan.json read back as arrays: what every figure and the report draw from."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.record import SET_NAMES, STAGES


def _arr(values: list[Any], dtype: type = float) -> NDArray[Any]:
    return np.array([np.nan if v is None else v for v in values], dtype=dtype)


@dataclass(frozen=True)
class ConfigView:
    """One configuration as stored in plan.json."""

    n: int
    points: NDArray[np.float64]
    """(n, 3) contact points (mm)."""
    normals: NDArray[np.float64]
    """(n, 3)."""
    margin: float
    """Hull margin (mm)."""
    alpha: NDArray[np.float64]
    """(S, n) forces at zero press."""
    beta: NDArray[np.float64]
    """(S, n) force per newton of press."""
    threshold: NDArray[np.float64]
    """(S,) overload threshold per screw (inf = never)."""
    holds: NDArray[np.bool_]
    """(S,) point-model verdict per screw."""
    modules: list[dict[str, Any]]
    """Placement rows as stored."""
    raw: dict[str, Any]
    """The stored dict."""

    def forces(self, press: NDArray[np.float64]) -> NDArray[np.float64]:
        """(P, S, n) forces along a press sweep."""
        return self.alpha[None] + np.asarray(press)[:, None, None] * self.beta[None]


@dataclass(frozen=True)
class PlanView:
    """The parts of plan.json the figures need, as numpy arrays."""

    data: dict[str, Any]
    points: NDArray[np.float64]
    """(N, 3) every P0 point."""
    normals: NDArray[np.float64]
    dropped_at: NDArray[np.int64]
    """(N,) stage index that dropped each point (len(STAGES) = kept)."""
    hit_order: NDArray[np.int64]
    facing_down: NDArray[np.bool_]
    max_dz: NDArray[np.float64]
    com: NDArray[np.float64]
    screw_ids: list[str]
    screw_positions: NDArray[np.float64]
    """(S, 3)."""
    screw_axes: NDArray[np.float64]
    """(S, 3)."""
    radius: float
    f_max: float
    press: float
    sweep: NDArray[np.float64]
    configs: dict[int, ConfigView]
    chosen_n: int | None
    cell_side: float
    bounds: NDArray[np.float64]
    """(2, 3) mesh bounds."""

    def in_set(self, name: str) -> NDArray[np.bool_]:
        """Mask of the points in P0 .. P4."""
        return self.dropped_at >= SET_NAMES.index(name)

    def dropped_by(self, stage: str) -> NDArray[np.bool_]:
        return self.dropped_at == STAGES.index(stage)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> PlanView:
        rec = data["record"]
        inputs = data["inputs"]
        screws = inputs["screws"]
        configs = {}
        for key, c in data["configurations"].items():
            if c is None:
                continue
            configs[int(key)] = ConfigView(
                n=int(c["n"]),
                points=np.array(c["points"], float),
                normals=np.array(c["normals"], float),
                margin=float(c["margin_mm"]),
                alpha=np.array(c["alpha"], float),
                beta=np.array(c["beta"], float),
                threshold=np.array([np.inf if s["threshold_n"] is None else s["threshold_n"] for s in c["screws"]], float),
                holds=np.array([s["holds"] for s in c["screws"]], bool),
                modules=c["modules"],
                raw=c,
            )
        cfg = inputs["config"]
        return PlanView(
            data=data,
            points=np.column_stack([_arr(rec["x"]), _arr(rec["y"]), _arr(rec["z"])]),
            normals=np.column_stack([_arr(rec["nx"]), _arr(rec["ny"]), _arr(rec["nz"])]),
            dropped_at=np.array(rec["dropped_at"], np.int64),
            hit_order=np.array(rec["hit_order"], np.int64),
            facing_down=np.array(rec["facing_down"], bool),
            max_dz=_arr(rec["max_dz_mm"]),
            com=np.array(inputs["part"]["com_mm"], float),
            screw_ids=[s["id"] for s in screws],
            screw_positions=np.array([s["position"] for s in screws], float).reshape(-1, 3),
            screw_axes=np.array([s["axis"] for s in screws], float).reshape(-1, 3),
            radius=float(inputs["cup"]["radius_mm"]),
            f_max=float(inputs["cup"]["f_max_n"]),
            press=float(cfg["press_n"]),
            sweep=np.array(data["sweep_press_n"], float),
            configs=configs,
            chosen_n=data["plan"]["n"],
            cell_side=float(cfg["cell_diagonal_mm"]) / np.sqrt(2.0),
            bounds=np.array(inputs["mesh"]["bounds_mm"], float),
        )
