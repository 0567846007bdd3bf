"""Translating the part, or turning it 90 deg about Z, moves the candidates with it."""

from __future__ import annotations

import numpy as np
import pytest

from vacfix.candidates import find_candidates
from vacfix.examples import CASING_MASS_KG, CASING_MESH
from vacfix.inputs.mesh import load_mesh


def rotz(quarter_turns: int) -> np.ndarray:
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarter_turns % 4]
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def as_set(points: np.ndarray) -> set:
    return set(map(tuple, np.round(points, 6)))


@pytest.mark.parametrize(
    "transform",
    [
        pytest.param(np.array([[1, 0, 0, 37.5], [0, 1, 0, -12.25], [0, 0, 1, 5.0], [0, 0, 0, 1.0]]), id="translate"),
        pytest.param(rotz(1), id="rot90"),
        pytest.param(rotz(2), id="rot180"),
        pytest.param(rotz(3) @ np.array([[1, 0, 0, 8.0], [0, 1, 0, 4.0], [0, 0, 1, 0], [0, 0, 0, 1.0]]), id="rot270+translate"),
    ],
)
def test_candidates_move_with_the_part(casing_record, transform):
    part = load_mesh(CASING_MESH, mass_kg=CASING_MASS_KG, transform=transform)
    record = find_candidates(part)
    assert record.counts() == casing_record.counts()
    moved = casing_record.points[casing_record.candidate_index] @ transform[:3, :3].T + transform[:3, 3]
    assert as_set(moved) == as_set(record.points[record.candidate_index])
    np.testing.assert_allclose(part.com, casing_record.com @ transform[:3, :3].T + transform[:3, 3], atol=1e-6)


def test_face_order_does_not_matter(casing_part, casing_record):
    mesh = casing_part.mesh.copy()
    perm = np.random.default_rng(7).permutation(len(mesh.faces))
    mesh.faces = mesh.faces[perm]
    record = find_candidates(load_mesh(mesh, mass_kg=CASING_MASS_KG))
    assert record.counts() == casing_record.counts()
    np.testing.assert_array_equal(record.points, casing_record.points)
    np.testing.assert_array_equal(record.dropped_at, casing_record.dropped_at)
