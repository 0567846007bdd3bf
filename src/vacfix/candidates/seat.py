"""The seat of a cup: the plane of the surface a cup of radius r actually covers.

The paper's normal is the SVD of a point's 50 nearest neighbours in 3D; next
to a wall or a rib those neighbours include other surfaces, and the normal
tilts (by up to 22 degrees on a real appliance base) although the cup sits
on a flat patch. The default profile judges with the *cup-seat normal*
instead: a plane fitted to the first hits from below (what a cup rising
from below meets) within the cup radius of the contact in XY, on the same
surface (within the continuity threshold delta of the contact's height, as
Step 3 defines a level seat). Its flatness is the largest distance of those
points from the plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Seats:
    """The cup seat of each candidate."""

    normals: NDArray[np.float64]
    """(C, 3) unit plane normals, n·z > 0 (into the part for an underside)."""
    flatness_mm: NDArray[np.float64]
    """(C,) largest distance of a seat point from the fitted plane (mm)."""
    n_points: NDArray[np.int64]
    """(C,) seat points the plane was fitted to."""
    tilt_deg: NDArray[np.float64]
    """(C,) angle between the seat normal and +Z (degrees)."""


def fit_seats(
    contacts: NDArray[np.float64],
    visible: NDArray[np.float64],
    radius: float,
    same_surface_mm: float,
    fallback: NDArray[np.float64],
) -> Seats:
    """Fit each contact's seat plane.

    Args:
        contacts: (C, 3) contact points (mm).
        visible: (V, 3) the first hits from below of the ray grid (P0 points with hit order 0).
        radius: the cup radius r (mm).
        same_surface_mm: largest |z - z_p| of a seat point (mm).
        fallback: (C, 3) normals used where fewer than three seat points exist.
    """
    c = contacts.shape[0]
    normals = np.array(fallback, dtype=np.float64, copy=True)
    flat = np.zeros(c)
    count = np.zeros(c, dtype=np.int64)
    if c == 0 or visible.shape[0] == 0:
        return Seats(normals, flat, count, _tilt(normals))
    tree = cKDTree(visible[:, :2])
    lists = tree.query_ball_point(contacts[:, :2], r=radius + 1e-9)
    # Every contact's seat points at once: one flat list, owner[j] the contact of point j (in contact order).
    sizes = np.fromiter((len(m) for m in lists), dtype=np.int64, count=c)
    members = np.fromiter((j for m in lists for j in m), dtype=np.int64, count=int(sizes.sum()))
    owner = np.repeat(np.arange(c), sizes)
    pts = visible[members]
    keep = np.abs(pts[:, 2] - contacts[owner, 2]) <= same_surface_mm
    pts, owner = pts[keep], owner[keep]
    count[:] = np.bincount(owner, minlength=c)
    mean = np.stack([np.bincount(owner, pts[:, a], minlength=c) for a in range(3)], axis=1) / np.maximum(count, 1)[:, None]
    centred = pts - mean[owner]
    cov = np.zeros((c, 3, 3))
    np.add.at(cov, owner, centred[:, :, None] * centred[:, None, :])
    fit = count >= 3
    _, vecs = np.linalg.eigh(cov[fit])
    nrm = vecs[:, :, 0]
    nrm = np.where(nrm[:, 2:3] < 0, -nrm, nrm)
    normals[fit] = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    dist = np.abs(np.einsum("ij,ij->i", centred, normals[owner]))
    np.maximum.at(flat, owner, dist)
    flat[~fit] = 0.0
    return Seats(normals, flat, count, _tilt(normals))


def _tilt(normals: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(np.degrees(np.arccos(np.clip(normals[:, 2], -1.0, 1.0))), dtype=np.float64)
