"""The paper's point-contact statics: A F = b by least squares, batched.

Contact j at p_j with unit normal n_j (into the object) carries f_j n_j;
f_j > 0 pushes, f_j < 0 is suction. About the COM c::

    A = [ n_j ; (p_j - c) x n_j ]   (6 x n)
    b = -[ F_ext ; M_ext ]

with gravity (0, 0, -m g) at c, the press f·a at the screw s (moment
(s - c) x f·a) and the tool torque tau·a. The minimum-norm least-squares
solution in mm, N, N·mm is what reproduces the paper's Table I. Because b is
affine in the press force f, so is F: F(f) = alpha + f·beta. The press at
which contact j first needs more than f_max of suction is therefore exact.

The compiled form of the same model, for the search and the report, is
:func:`vacfix.models.point_core.point_cases` (importable from here).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vacfix.config import G
from vacfix.inputs.screws import Screw
from vacfix.models.point_core import point_cases

__all__ = [
    "Loads", "PointStatics", "affine_forces", "build_equilibrium", "build_loads", "candidate_columns", "invert_gram",
    "overload_threshold", "point_cases", "pseudo_inverse", "solve_lstsq_reference", "solve_point_statics",
]


@dataclass(frozen=True)
class Loads:
    """External loads about the COM, split into the part affine in the press force."""

    b_gravity: NDArray[np.float64]
    """(6,) right-hand side of gravity alone."""
    b_press: NDArray[np.float64]
    """(S, 6) right-hand side per newton of press force, per screw."""
    b_torque: NDArray[np.float64]
    """(S, 6) right-hand side of each screw's tool torque (constant during the press)."""


def build_loads(mass_kg: float, com: NDArray[np.float64], screws: tuple[Screw, ...] | list[Screw]) -> Loads:
    """The load vectors b for gravity and for each screw's press and torque."""
    b_g = np.array([0.0, 0.0, mass_kg * G, 0.0, 0.0, 0.0])  # -(0, 0, -mg; 0)
    s = len(screws)
    b_p = np.zeros((s, 6))
    b_t = np.zeros((s, 6))
    for k, screw in enumerate(screws):
        a = screw.axis
        b_p[k, :3] = -a
        b_p[k, 3:] = -np.cross(screw.position - com, a)
        b_t[k, 3:] = -screw.torque * a
    return Loads(b_g, b_p, b_t)


def build_equilibrium(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, 6, n) equilibrium matrices A for M configurations of n contacts.

    Args:
        points: (M, n, 3) contact positions (mm).
        normals: (M, n, 3) unit normals into the object.
        com: (3,) centre of mass (mm).
    """
    r = points - com  # (M, n, 3)
    moment = np.cross(r, normals)  # (M, n, 3)
    return np.concatenate([normals, moment], axis=2).transpose(0, 2, 1)  # (M, 6, n)


def invert_gram(g: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Batched inverses of small symmetric Gram matrices (M, n, n), n <= 4.

    Closed-form adjugates for n = 2 and 3 (numpy's batched inverse for 4).

    Returns:
        inv: (M, n, n) the inverses (garbage where not good);
        good: (M,) well-conditioned rows (determinant above 1e-9 of scale^n).
    """
    m, n, _ = g.shape
    scale = np.einsum("mii->m", g) / n
    inv = np.empty_like(g)
    if n == 2:
        det = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] ** 2
        inv[:, 0, 0], inv[:, 1, 1] = g[:, 1, 1], g[:, 0, 0]
        inv[:, 0, 1] = inv[:, 1, 0] = -g[:, 0, 1]
    elif n == 3:
        inv[:, 0, 0] = g[:, 1, 1] * g[:, 2, 2] - g[:, 1, 2] ** 2
        inv[:, 0, 1] = inv[:, 1, 0] = g[:, 0, 2] * g[:, 1, 2] - g[:, 0, 1] * g[:, 2, 2]
        inv[:, 0, 2] = inv[:, 2, 0] = g[:, 0, 1] * g[:, 1, 2] - g[:, 0, 2] * g[:, 1, 1]
        inv[:, 1, 1] = g[:, 0, 0] * g[:, 2, 2] - g[:, 0, 2] ** 2
        inv[:, 1, 2] = inv[:, 2, 1] = g[:, 0, 1] * g[:, 0, 2] - g[:, 0, 0] * g[:, 1, 2]
        inv[:, 2, 2] = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] ** 2
        det = g[:, 0, 0] * inv[:, 0, 0] + g[:, 0, 1] * inv[:, 1, 0] + g[:, 0, 2] * inv[:, 2, 0]
    else:
        det = np.linalg.det(g)
        inv[:] = 0.0
    good = det > 1e-9 * scale**n
    if n in (2, 3):
        inv[good] /= det[good, None, None]
    elif np.any(good):
        inv[good] = np.linalg.inv(g[good])
    return inv, good


def pseudo_inverse(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, n, 6) minimum-norm least-squares inverses of A (M, 6, n).

    Full-rank systems use the normal equations with an explicit inverse
    (fast, batched); rank-deficient or ill-conditioned ones fall back to
    numpy's SVD-based pinv, which is what ``numpy.linalg.lstsq`` returns.
    """
    m, _, n = a.shape
    at = a.transpose(0, 2, 1)  # (M, n, 6)
    inv, good = invert_gram(at @ a)
    out = np.empty((m, n, 6))
    out[good] = inv[good] @ at[good]
    bad = ~good
    if np.any(bad):
        out[bad] = np.linalg.pinv(a[bad], rcond=1e-12)
    return out


@dataclass(frozen=True)
class PointStatics:
    """Point-model forces of M configurations under S screws' loads."""

    alpha: NDArray[np.float64]
    """(M, S, n) forces at zero press force (gravity and tool torque), N."""
    beta: NDArray[np.float64]
    """(M, S, n) force per newton of press force, N/N."""
    threshold: NDArray[np.float64]
    """(M, S) press force at which some contact first needs more than f_max of
    suction (N); +inf if never; 0 if already at zero press."""
    residual_force: NDArray[np.float64]
    """(M, S) |force residual| of the least-squares solution at the required press (N)."""
    residual_moment: NDArray[np.float64]
    """(M, S) |moment residual| at the required press (N·mm)."""

    def forces_at(self, press: float | NDArray[np.float64]) -> NDArray[np.float64]:
        """Forces at a press force: (M, S, n), or (P, M, S, n) for an array of P."""
        p = np.asarray(press, dtype=np.float64)
        if p.ndim == 0:
            return self.alpha + float(p) * self.beta
        return self.alpha[None] + p[:, None, None, None] * self.beta[None]


def overload_threshold(alpha: NDArray[np.float64], beta: NDArray[np.float64], f_max: float) -> NDArray[np.float64]:
    """(…) press force at which min_j (alpha_j + beta_j f) first drops below -f_max.

    Args:
        alpha, beta: (..., n) affine force coefficients.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(beta < 0, (-f_max - alpha) / beta, np.inf)
    t = np.where(alpha < -f_max, 0.0, t)
    return np.maximum(t.min(axis=-1), 0.0)


def affine_forces(a: NDArray[np.float64], loads: Loads) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares force coefficients: F(f) = alpha + f·beta, each (M, S, n)."""
    pinv = pseudo_inverse(a)  # (M, n, 6)
    m, n, _ = pinv.shape
    b0 = loads.b_gravity[None, :] + loads.b_torque  # (S, 6)
    flat = pinv.reshape(m * n, 6)
    # One GEMM each: (M*n, 6) @ (6, S).
    alpha = (flat @ b0.T).reshape(m, n, -1).transpose(0, 2, 1)
    beta = (flat @ loads.b_press.T).reshape(m, n, -1).transpose(0, 2, 1)
    return alpha, beta


def solve_point_statics(
    a: NDArray[np.float64], loads: Loads, f_max: float, press: float
) -> PointStatics:
    """Least-squares forces, thresholds and residuals for A (M, 6, n)."""
    alpha, beta = affine_forces(a, loads)
    threshold = overload_threshold(alpha, beta, f_max)
    f = alpha + press * beta  # (M, S, n)
    b0 = loads.b_gravity[None, :] + loads.b_torque
    res = np.einsum("mkn,msn->msk", a, f) - (b0 + press * loads.b_press)[None]  # (M, S, 6)
    return PointStatics(
        alpha=alpha,
        beta=beta,
        threshold=threshold,
        residual_force=np.linalg.norm(res[..., :3], axis=-1),
        residual_moment=np.linalg.norm(res[..., 3:], axis=-1),
    )


def solve_lstsq_reference(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """numpy.linalg.lstsq, one system at a time (the test oracle)."""
    out: NDArray[np.float64] = np.asarray(np.linalg.lstsq(a, b, rcond=None)[0], dtype=np.float64)
    return out


# --- the compiled point model's data (the model itself: vacfix.models.point_core.point_cases) ---


def candidate_columns(points: NDArray[np.float64], normals: NDArray[np.float64], com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(C, 6) each candidate's equilibrium column a = [n; (p - c) x n] (mm, unscaled: the paper's units)."""
    return np.concatenate([normals, np.cross(points - com, normals)], axis=1)
