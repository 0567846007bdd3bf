"""The search's k-d tree over the candidates, with what its bounds need per node.

With the cell spacing rule the tree respects the cells: below the nodes
that group whole cells, every node lies in one cell, so two modules can
never be asked to share one. Each node stores its box; the representatives
and deviations that turn the exact judge into a bound over every
configuration drawn from a group of nodes are in :mod:`vacfix.search.groups`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

LEAF_SIZE = 4
"""Most candidates in a leaf."""
LEAF_DIAMETER = 5.0
"""Largest XY diagonal of a leaf with more than one candidate (mm): a leaf is split
further when its members spread wider, so that bounds over leaves stay tight."""


@dataclass(frozen=True)
class Tree:
    """Nodes 0 .. M-1 (0 is the root); candidates in tree order."""

    order: NDArray[np.int64]
    """(C,) candidate index (into the search's candidate arrays) at each tree position."""
    lo: NDArray[np.int64]
    """(M,) first tree position of each node."""
    hi: NDArray[np.int64]
    """(M,) one past its last."""
    left: NDArray[np.int64]
    """(M,) left child, -1 for a leaf."""
    right: NDArray[np.int64]
    """(M,) right child, -1 for a leaf."""
    cell: NDArray[np.int64]
    """(M,) the one cell all its members lie in, or -1 if several."""
    box: NDArray[np.float64]
    """(M, 6) xmin, ymin, zmin, xmax, ymax, zmax of its members (mm)."""
    diam: NDArray[np.float64]
    """(M,) diagonal of the box (mm)."""

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.lo.shape[0])


def _split(points: NDArray[np.float64], idx: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Halve idx at the median of its longer XY extent (ties by index, so deterministic)."""
    xy = points[idx, :2]
    axis = int(np.argmax(np.ptp(xy, axis=0)))
    order = np.lexsort((idx, xy[:, axis]))
    half = idx.shape[0] // 2
    return idx[order[:half]], idx[order[half:]]


def build_tree(points: NDArray[np.float64], cells: NDArray[np.int64] | None, leaf_size: int = LEAF_SIZE) -> Tree:
    """A k-d tree over points (C, 3); cells (C,) integer labels to respect, or None.

    Cells are grouped first (split by their centres), then each cell's
    candidates are split by position.
    """
    c = points.shape[0]
    cell_of = np.zeros(c, dtype=np.int64) if cells is None else np.asarray(cells, dtype=np.int64)
    lo: list[int] = []
    hi: list[int] = []
    left: list[int] = []
    right: list[int] = []
    cell: list[int] = []
    order: list[int] = []

    def new_node() -> int:
        for arr in (lo, hi, left, right, cell):
            arr.append(-1)
        return len(lo) - 1

    # An explicit stack: (node, candidate indices, cell labels present or None for one cell).
    root = new_node()
    labels = np.unique(cell_of)
    stack: list[tuple[int, NDArray[np.int64], bool]] = [(root, np.arange(c, dtype=np.int64), labels.size > 1 and cells is not None)]
    # Depth-first, left before right, so that every node's members are contiguous.
    while stack:
        node, idx, several_cells = stack.pop()
        if several_cells:
            present = np.unique(cell_of[idx])
            if present.size > 1:
                centres = np.array([points[idx[cell_of[idx] == k], :2].mean(axis=0) for k in present])
                axis = int(np.argmax(np.ptp(centres, axis=0)))
                ranked = present[np.lexsort((present, centres[:, axis]))]
                first = set(ranked[: present.size // 2].tolist())
                mask = np.array([k in first for k in cell_of[idx]])
                a, b = idx[mask], idx[~mask]
                lo[node] = len(order)
                l_node, r_node = new_node(), new_node()
                left[node], right[node] = l_node, r_node
                stack.append((r_node, b, bool(np.unique(cell_of[b]).size > 1)))
                stack.append((l_node, a, bool(np.unique(cell_of[a]).size > 1)))
                continue
        cell[node] = int(cell_of[idx[0]]) if cells is not None else -1
        lo[node] = len(order)
        ext = np.ptp(points[idx, :2], axis=0) if idx.shape[0] > 1 else np.zeros(2)
        if idx.shape[0] <= leaf_size and float(np.hypot(*ext)) <= LEAF_DIAMETER or idx.shape[0] == 1:
            order.extend(idx.tolist())
            hi[node] = len(order)
            continue
        a, b = _split(points, idx)
        l_node, r_node = new_node(), new_node()
        left[node], right[node] = l_node, r_node
        stack.append((r_node, b, False))
        stack.append((l_node, a, False))
    lo_a = np.array(lo, dtype=np.int64)
    hi_a = np.array(hi, dtype=np.int64)
    left_a = np.array(left, dtype=np.int64)
    right_a = np.array(right, dtype=np.int64)
    # Inner nodes end where their last descendant leaf ends (children are laid out after them).
    for node in range(len(lo) - 1, -1, -1):
        if left_a[node] >= 0:
            lo_a[node] = lo_a[left_a[node]]
            hi_a[node] = hi_a[right_a[node]]
    cell_a = np.array(cell, dtype=np.int64)
    for node in range(len(lo) - 1, -1, -1):
        if left_a[node] >= 0 and cells is not None and cell_a[node] < 0:
            cl, cr = cell_a[left_a[node]], cell_a[right_a[node]]
            cell_a[node] = cl if cl == cr and cl >= 0 else -1
    order_a = np.array(order, dtype=np.int64)
    pts = points[order_a]
    box = np.zeros((len(lo), 6))
    for node in range(len(lo)):
        p = pts[lo_a[node] : hi_a[node]]
        box[node, :3] = p.min(axis=0)
        box[node, 3:] = p.max(axis=0)
    diam = np.linalg.norm(box[:, 3:] - box[:, :3], axis=1)
    return Tree(order=order_a, lo=lo_a, hi=hi_a, left=left_a, right=right_a, cell=cell_a, box=box, diam=diam)


def node_means(tree: Tree, values: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per node: the mean of its members' values and the largest Frobenius deviation from it.

    Args:
        values: (C, ...) per-candidate arrays in the candidates' own order.

    Returns:
        mean: (M, ...); dev: (M,) max over members of |value - mean|_F.
    """
    v = values[tree.order]
    flat = v.reshape(v.shape[0], -1)
    csum = np.concatenate([np.zeros((1, flat.shape[1])), np.cumsum(flat, axis=0)])
    count = (tree.hi - tree.lo).astype(np.float64)
    mean = (csum[tree.hi] - csum[tree.lo]) / count[:, None]
    dev = np.zeros(tree.n_nodes)
    for node in range(tree.n_nodes):
        d = flat[tree.lo[node] : tree.hi[node]] - mean[node]
        dev[node] = float(np.sqrt((d * d).sum(axis=1).max()))
    return mean.reshape((tree.n_nodes,) + values.shape[1:]), dev


def node_group_deviation(tree: Tree, values: NDArray[np.float64], groups: list[list[int]]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Like node_means for (C, 6, 6) maps, with deviations and norms per group of rows.

    Returns:
        mean: (M, 6, 6); dev: (M, G) max over members of |(value - mean)[rows g]|_F;
        norm: (M, G) |mean[rows g]|_F.
    """
    mean, _ = node_means(tree, values)
    v = values[tree.order]
    dev = np.zeros((tree.n_nodes, len(groups)))
    for node in range(tree.n_nodes):
        d = v[tree.lo[node] : tree.hi[node]] - mean[node]
        for g, rows in enumerate(groups):
            dev[node, g] = float(np.sqrt((d[:, rows, :] ** 2).sum(axis=(1, 2)).max()))
    norm = np.stack([np.sqrt((mean[:, rows, :] ** 2).sum(axis=(1, 2))) for rows in groups], axis=1)
    return mean, dev, norm
