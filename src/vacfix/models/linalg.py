"""Small dense linear algebra for the compiled judges (n <= 6), allocation-free."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vacfix._jit import jit, jit_inline


@jit
def inverse_spd(a: NDArray[np.float64], out: NDArray[np.float64], work: NDArray[np.float64]) -> float:
    """Inverse of a symmetric positive definite matrix by Cholesky.

    Args:
        a: (m, m) the matrix (only its lower triangle is read).
        out: (m, m) receives the inverse.
        work: (m, m) scratch.

    Returns:
        The determinant (> 0), or 0.0 when ``a`` is not numerically positive
        definite (``out`` is then garbage).
    """
    m = a.shape[0]
    low = work
    det = 1.0
    for j in range(m):
        s = a[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > 0.0:
            return 0.0
        d = math.sqrt(s)
        det *= s
        low[j, j] = d
        for i in range(j + 1, m):
            s = a[i, j]
            for k in range(j):
                s -= low[i, k] * low[j, k]
            low[i, j] = s / d
    # out = L^-T L^-1, column by column: solve L y = e_c, then L^T x = y.
    for c in range(m):
        for i in range(m):
            s = 1.0 if i == c else 0.0
            for k in range(i):
                s -= low[i, k] * out[k, c]
            out[i, c] = s / low[i, i]
        for i in range(m - 1, -1, -1):
            s = out[i, c]
            for k in range(i + 1, m):
                s -= low[k, i] * out[k, c]
            out[i, c] = s / low[i, i]
    return det


@jit_inline
def frobenius(a: NDArray[np.float64]) -> float:
    """Frobenius norm of a 2-D array (an upper bound on its spectral norm)."""
    s = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            s += a[i, j] * a[i, j]
    return math.sqrt(s)


@jit
def matvec(a: NDArray[np.float64], x: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """out = a @ x for a (m, k) and x (k,)."""
    for i in range(a.shape[0]):
        s = 0.0
        for k in range(a.shape[1]):
            s += a[i, k] * x[k]
        out[i] = s


@jit
def norm(x: NDArray[np.float64], lo: int, hi: int) -> float:
    """Euclidean norm of x[lo:hi]."""
    s = 0.0
    for i in range(lo, hi):
        s += x[i] * x[i]
    return math.sqrt(s)
