"""The judge on a batch of load cases: per-case first-limit presses, and 'moves' at each case's true COM."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import overload

import numpy as np
from numpy.typing import NDArray

from vacfix.models.compliance import ComplianceParams, evaluate
from vacfix.models.loads import LoadCases
from vacfix.models.point import candidate_columns, point_cases
from vacfix.robust.cases import VertexLoads
from vacfix.search.key import QUANTUM


def quantized(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """x rounded to the search key's resolution (as :func:`vacfix.search.key.quantize`, batched)."""
    return np.where(np.isfinite(x), np.floor(x / QUANTUM + 0.5) * QUANTUM, x)


def holds_all(thresholds: NDArray[np.float64], press_n: float) -> NDArray[np.bool_]:
    """(...) whether each threshold holds the press, as :func:`vacfix.search.key.holds` decides."""
    return np.asarray(quantized(thresholds) >= quantized(np.array([press_n]))[0], dtype=bool)


class _Limits(Sequence[str]):
    """What limits each case, worded only when asked for (wording every case of a grid cost more than judging them)."""

    def __init__(self, text: Callable[[int], str], n: int) -> None:
        self._text, self._n = text, n

    def __len__(self) -> int:
        return self._n

    @overload
    def __getitem__(self, k: int) -> str: ...

    @overload
    def __getitem__(self, k: slice) -> list[str]: ...

    def __getitem__(self, k: int | slice) -> str | list[str]:
        if isinstance(k, slice):
            return [self._text(i) for i in range(*k.indices(self._n))]
        if not -self._n <= k < self._n:
            raise IndexError(k)
        return self._text(k % self._n)


def case_thresholds(kind: str, points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], loads: LoadCases,
                    params: ComplianceParams, f_max: float) -> tuple[NDArray[np.float64], Sequence[str]]:
    """(L,) the judge's first-limit press of every load case, and what limits it (worded on access).

    ``kind`` is 'compliance' (the default profile's judge) or 'point' (the paper's).
    """
    if kind == "compliance":
        res = evaluate(points, normals, com, loads.w0, loads.w1, params)
        return res.threshold, _Limits(res.limit_text, loads.n_cases)
    n = points.shape[0]
    cols = candidate_columns(points, normals, com)
    out = np.zeros((loads.n_cases, 3))
    point_cases(cols, np.arange(n, dtype=np.int64), np.zeros(n), -loads.w0, -loads.w1, np.arange(loads.n_cases, dtype=np.int64),
                f_max, -math.inf, out=out, record=False, f_out=np.zeros((1, 2, n)))
    thr = out[:, 0].copy()
    return thr, [f"overload at contact {int(out[k, 2]) + 1}" if math.isfinite(thr[k]) and out[k, 2] >= 0 else "" for k in range(thr.size)]


def true_com_thresholds(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64], vl: VertexLoads,
                        params: ComplianceParams, com_z_mm: float) -> NDArray[np.float64]:
    """(L,) the compliance judge's first-limit press of each case with 'moves' measured at the case's true COM.

    The judge measures the motion at the nominal COM; the part's COM c + Δ
    moves by delta + theta x Δ. Each case is taken with Δz in {-com_z, 0, com_z}
    (Δz moves no load), the worst of them.
    """
    free = replace(params, move_tol_mm=1e12)
    res = evaluate(points, normals, com, vl.loads.w0, vl.loads.w1, free)
    worst = res.threshold.copy()
    for dz in sorted({-com_z_mm, 0.0, com_z_mm}):
        d = vl.com_shift.copy()
        d[:, 2] = dz
        motion = res.twist1[:, :3] + np.cross(res.twist1[:, 3:], d)  # (L, 3) mm per newton
        speed = np.linalg.norm(motion, axis=1)
        with np.errstate(divide="ignore"):
            moves = np.where(speed > 0, params.move_tol_mm / np.where(speed > 0, speed, 1.0), math.inf)
        worst = np.minimum(worst, moves)
    return worst
