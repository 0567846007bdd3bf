"""The exact search's groups: what each k-d tree node's members share, for the bounds.

Per node of :func:`vacfix.search.tree.build_tree`: its representative (a
virtual cup at the centre of its box for the compliance judge, :func:`centres`;
the member nearest it for the point judge, :func:`medoids`), how far the members stray from it (:func:`compliance_groups`
for the compliance judge, :func:`node_min` for a smallest member value), and
the coarse lattice the seed search starts from (:func:`lattice`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vacfix.models.compliance import GEO, ComplianceParams
from vacfix.search.tree import Tree


def pairs(tree: Tree) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Every (node, member) pair, members as candidate indices: (P,) node ids and (P,) members."""
    sizes = tree.hi - tree.lo
    node = np.repeat(np.arange(tree.n_nodes), sizes)
    pos = np.arange(int(sizes.sum())) - np.repeat(np.cumsum(sizes) - sizes, sizes) + np.repeat(tree.lo, sizes)
    return node, tree.order[pos]


def medoids(tree: Tree, pts: NDArray[np.float64]) -> NDArray[np.int64]:
    """(M,) for each node, the member nearest to the centre of its box (index into pts; ties by tree order)."""
    node, member = pairs(tree)
    centre = 0.5 * (tree.box[:, :3] + tree.box[:, 3:])
    d = np.linalg.norm(pts[member] - centre[node], axis=1)
    first = np.lexsort((np.arange(node.size), d, node))
    starts = np.searchsorted(node[first], np.arange(tree.n_nodes))
    return np.asarray(member[first][starts], dtype=np.int64)


def centres(tree: Tree, nrm: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per node, a virtual representative cup: the centre of its box and its members' mean normal, (M, 3) each.

    It is nearer to the farthest member than any member is (half the box's diagonal at most), and the
    group bounds grow with that distance."""
    node, member = pairs(tree)
    centre = 0.5 * (tree.box[:, :3] + tree.box[:, 3:])
    unit = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    mean = np.zeros((tree.n_nodes, 3))
    np.add.at(mean, node, unit[member])
    length = np.linalg.norm(mean, axis=1, keepdims=True)
    # Normals that cancel (walls facing each other, allowed with --theta 90) have no mean: take the first member's.
    first = unit[tree.order[tree.lo]]
    return centre, np.where(length > 1e-6 * (tree.hi - tree.lo)[:, None], mean / np.maximum(length, 1e-300), first)


def compliance_groups(tree: Tree, pts: NDArray[np.float64], nrm: NDArray[np.float64], rep_pts: NDArray[np.float64],
                      rep_nrm: NDArray[np.float64], kp: ComplianceParams, com: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, 5) per node: (dr, alpha, dq) of its members against its representative cup (rep_pts, rep_nrm:
    (M, 3) each) and the range of their levers com_z - z (see judge_cases).

    dq is the relative change of a cup's stiffness when its normal turns by the angle between a
    member's and the representative's normals: with the stiffness isotropic in the tangent plane it
    depends on that angle only, through the 2 x 2 block of the plane holding both normals.
    """
    node, member = pairs(tree)
    dr = np.linalg.norm(pts[member] - rep_pts[node], axis=1)
    n0 = rep_nrm[node] / np.linalg.norm(rep_nrm[node], axis=1, keepdims=True)
    ni = nrm[member] / np.linalg.norm(nrm[member], axis=1, keepdims=True)
    ang = np.arccos(np.clip(np.einsum("ij,ij->i", ni, n0), -1.0, 1.0))
    c, s_ = np.cos(ang), np.sin(ang)
    dq = np.zeros(node.size)
    for a, b in ((kp.k_tangential, kp.k_normal), (kp.k_bending, kp.k_torsion)):
        # diag(a, b) turned by the angle, minus diag(a, b), scaled by diag(a, b)^-1/2 on both sides
        m11 = (a * c * c + b * s_ * s_ - a) / a
        m22 = (a * s_ * s_ + b * c * c - b) / b
        m12 = (a - b) * c * s_ / np.sqrt(a * b)
        tr, det = m11 + m22, m11 * m22 - m12 * m12
        disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0.0))
        dq = np.maximum(dq, np.maximum(np.abs(tr / 2 + disc), np.abs(tr / 2 - disc)))
    geo = np.zeros((tree.n_nodes, GEO))
    np.maximum.at(geo[:, 0], node, dr)
    np.maximum.at(geo[:, 1], node, 2 * np.sin(ang / 2))
    np.maximum.at(geo[:, 2], node, dq)
    lever = com[2] - pts[member, 2]
    geo[:, 3] = np.inf
    geo[:, 4] = -np.inf
    np.minimum.at(geo[:, 3], node, lever)
    np.maximum.at(geo[:, 4], node, lever)
    return geo


def node_min(tree: Tree, values: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M,) the smallest member value of each node."""
    node, member = pairs(tree)
    out = np.full(tree.n_nodes, np.inf)
    np.minimum.at(out, node, values[member])
    return out


def lattice(points: NDArray[np.float64], target: int) -> NDArray[np.int64]:
    """A coarse, deterministic subsample: the first candidate in each square bin, about target of them."""
    xy = points[:, :2]
    ext = np.maximum(np.ptp(xy, axis=0), 1e-9)
    side = max(float(np.sqrt(ext[0] * ext[1] / max(target, 1))), 1e-6)
    for _ in range(30):
        b = np.floor((xy - xy.min(axis=0)) / side).astype(np.int64)
        key = b[:, 0] * (int(b[:, 1].max()) + 1) + b[:, 1]
        _, first = np.unique(key, return_index=True)
        if first.size <= 1.3 * target:
            return np.sort(first).astype(np.int64)
        side *= 1.15
    return np.sort(first).astype(np.int64)
