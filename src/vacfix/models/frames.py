"""Each cup's local frame: two tangents and its normal, chosen deterministically."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def tangent_basis(normals: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(C, 3), (C, 3): an orthonormal tangent pair (t1, t2) for each unit normal, t1 x t2 = n."""
    ref = np.where(np.abs(normals[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t2 = np.cross(normals, ref)
    t2 /= np.linalg.norm(t2, axis=1, keepdims=True)
    t1 = np.cross(t2, normals)
    return t1, t2


def cup_frames(normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """(C, 3, 3) rotation of each cup frame: columns t1, t2, n (n normalised)."""
    n = np.asarray(normals, dtype=np.float64)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    t1, t2 = tangent_basis(n)
    return np.stack([t1, t2, n], axis=2)
