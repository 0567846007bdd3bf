"""What the exact search's compiled kernels read: the static problem and its codes.

:class:`Problem` holds a search's candidates in tree order, the tree's nodes
and the judge's data per candidate and per node (see
:mod:`vacfix.search.kernels` for the search, :mod:`vacfix.search.bounds`
for what it bounds with).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

COMPLIANCE, POINT = 0, 1
"""Judges."""
CELLS, DISTANCE, NO_SPACING = 0, 1, 2
"""Spacing rules."""


class Problem(NamedTuple):
    """Everything static the kernels read (tree order throughout)."""

    n: int
    judge: int
    lo: NDArray[np.int64]
    hi: NDArray[np.int64]
    left: NDArray[np.int64]
    right: NDArray[np.int64]
    cell: NDArray[np.int64]
    box: NDArray[np.float64]
    diam: NDArray[np.float64]
    pts: NDArray[np.float64]
    """(C, 3) candidate points."""
    cand_cell: NDArray[np.int64]
    orig: NDArray[np.int64]
    """(C,) the candidate index each tree position stands for (the tie rule's indices)."""
    mat: NDArray[np.float64]
    """Judge data per candidate: compliance K (C, 6, 6); point: unused (C, 1, 1)."""
    wmap: NDArray[np.float64]
    """Compliance H (C, 6, 6); point columns (C, 6) reshaped (C, 6, 1)."""
    geo0: NDArray[np.float64]
    """(C, 3) zeros: a single candidate's group size (the exact judge)."""
    node_mat: NDArray[np.float64]
    """(M, ...) the judge's matrices of each node's representative member (compliance K)."""
    node_wmap: NDArray[np.float64]
    """(M, ...) its wrench map (compliance H; point: its column)."""
    node_geo: NDArray[np.float64]
    """(M, 3) how far the members stray from it: compliance (dr, alpha, dq), see
    models.compliance.judge_cases; point (column deviation, 0, 0)."""
    node_nz_min: NDArray[np.float64]
    """(M,) smallest z component of a member's normal (the cosine of its largest tilt)."""
    w0: NDArray[np.float64]
    """(L, 6) load wrenches in the judge's units (compliance: scaled; point: b = -W)."""
    w1: NDArray[np.float64]
    w0_raw: NDArray[np.float64]
    """(L, 6) the wrench at zero press, unscaled (tipping bound)."""
    w1_raw: NDArray[np.float64]
    """(L, 6) the press wrench per newton, unscaled (energy and tipping bounds)."""
    arm: NDArray[np.float64]
    """(L,) distance of the press point from the COM (mm)."""
    prm: NDArray[np.float64]
    """Compliance core parameters; [0] is f_max for the point judge."""
    k_trans: float
    """Largest translational cup stiffness (N/mm)."""
    k_rot: float
    """Largest rotational cup stiffness (N·mm/rad)."""
    com: NDArray[np.float64]
    radius: float
    hull_rule: int
    spacing: int
    footprint: float
    stroke: float
    """Largest z-spread of the contacts (mm); inf when not constrained."""
    base_side: float
    """Side of the square magnetic bases centred under the cups (mm); two bases may not
    overlap. 0: not checked."""
    dirs: NDArray[np.float64]
    """(D, 2) unit directions of the margin bound."""
    cand_nz: NDArray[np.float64]
    """(C,) z component of each candidate's normal."""
    cols: NDArray[np.float64]
    """(C, 6) the point judge's equilibrium columns (zeros for compliance)."""
    node_cols: NDArray[np.float64]
    """(M, 6) the columns of each node's representative."""
    node_eta: NDArray[np.float64]
    """(M,) the largest deviation of a member's column from it."""
    zero1: NDArray[np.float64]
    """(C,) zeros."""
    dummy3: NDArray[np.float64]
    dummy4: NDArray[np.float64]
