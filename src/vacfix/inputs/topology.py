"""How the edges of a triangle mesh pair up: open, non-manifold and misoriented edges.

This is the judgement of trimesh's ``is_watertight`` and
``is_winding_consistent``, made on merged vertices, without building trimesh's
edge caches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class EdgeTopology:
    """How the edges of a triangle mesh pair up (judged on merged vertices)."""

    n_edges: int
    """Distinct undirected edges."""
    n_open: int
    """Edges used by one face only (holes, cracks)."""
    n_nonmanifold: int
    """Edges shared by more than two faces."""
    n_misoriented: int
    """Edges shared by two faces that run along it in the same direction (inconsistent winding)."""

    @property
    def closed(self) -> bool:
        """Every edge is shared by exactly two faces."""
        return self.n_open == 0 and self.n_nonmanifold == 0

    @property
    def watertight(self) -> bool:
        """Closed and consistently wound: a volume (trimesh's is_watertight and is_winding_consistent)."""
        return self.closed and self.n_misoriented == 0

    def describe(self) -> str:
        """Why the mesh is not watertight, e.g. 'is not watertight (12 open edges)'."""
        if self.watertight:
            return "is watertight"
        if self.closed:
            return (
                f"is closed but inconsistently wound ({self.n_misoriented:,} edges join two faces "
                "that run along them in the same direction)"
            )
        parts = [f"{self.n_open:,} open edges"] if self.n_open else []
        if self.n_nonmanifold:
            parts.append(f"{self.n_nonmanifold:,} edges shared by more than two faces")
        if self.n_misoriented:
            parts.append(f"{self.n_misoriented:,} edges between faces of opposite winding")
        return f"is not watertight ({', '.join(parts)})"


def edge_topology(faces: NDArray[np.int64]) -> EdgeTopology:
    """Count open, non-manifold and misoriented edges of (F, 3) faces.

    The same judgement as trimesh's ``is_watertight`` / ``is_winding_consistent``:
    an edge pair is consistent when the two faces run along it in opposite
    directions.
    """
    faces = np.asarray(faces, dtype=np.int64)
    tail = faces.ravel()  # directed edges tail -> head: (f0, f1), (f1, f2), (f2, f0) per face
    head = faces[:, [1, 2, 0]].ravel()
    n_vertices = int(tail.max()) + 1 if tail.size else 1
    key = np.minimum(tail, head) * n_vertices + np.maximum(tail, head)
    order = np.argsort(key)
    key = key[order]
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    count = np.diff(np.r_[start, key.shape[0]])
    pair = start[count == 2]
    # The two faces of an edge run along it in opposite directions iff one's tail is the other's head.
    misoriented = tail[order[pair]] != head[order[pair + 1]]
    return EdgeTopology(
        n_edges=int(start.shape[0]),
        n_open=int(np.count_nonzero(count == 1)),
        n_nonmanifold=int(np.count_nonzero(count > 2)),
        n_misoriented=int(np.count_nonzero(misoriented)),
    )
