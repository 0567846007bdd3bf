"""The loader's own merge, topology and volume equal trimesh's, bit for bit (what the pipeline used before)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from vacfix.inputs.mesh import clean_mesh, edge_topology, volume_and_centroid


def soup(mesh: trimesh.Trimesh, seed: int, jitter: float, n_flip: int, n_drop: int, n_degenerate: int) -> trimesh.Trimesh:
    """An STL-like triangle soup of ``mesh`` (every face its own three vertices), perturbed."""
    rng = np.random.default_rng(seed)
    faces = mesh.faces.copy()
    flip = rng.choice(len(faces), size=min(n_flip, len(faces)), replace=False)
    faces[flip] = faces[flip, ::-1]
    faces = np.delete(faces, rng.choice(len(faces), size=min(n_drop, len(faces) - 1), replace=False), axis=0)
    vertices = mesh.vertices[faces.reshape(-1)]
    # Corners that should be one vertex, off by up to `jitter` (trimesh merges at 1e-8).
    vertices = vertices + rng.choice([0.0, jitter], size=vertices.shape) * rng.uniform(-1, 1, vertices.shape)
    faces = np.arange(len(vertices)).reshape(-1, 3)
    if n_degenerate:
        sliver = vertices[faces[:n_degenerate, [0, 0, 1]]].reshape(-1, 3)
        faces = np.vstack([faces, len(vertices) + np.arange(len(sliver)).reshape(-1, 3)])
        vertices = np.vstack([vertices, sliver])
    return trimesh.Trimesh(vertices, faces, process=False)


MESHES = {
    "box": trimesh.creation.box(extents=(30, 20, 10)),
    "sphere": trimesh.creation.icosphere(2, radius=25.0),
    "torus": trimesh.creation.torus(30.0, 8.0, 24, 12),
}


@given(
    st.sampled_from(sorted(MESHES)),
    st.integers(0, 2**32 - 1),
    st.sampled_from([0.0, 1e-10, 3e-9, 1e-6]),
    st.integers(0, 3),
    st.integers(0, 2),
    st.integers(0, 2),
)
def test_clean_equals_trimesh_process(name, seed, jitter, n_flip, n_drop, n_degenerate):
    raw = soup(MESHES[name], seed, jitter, n_flip, n_drop, n_degenerate)
    whole, clean, n_bad = clean_mesh(raw, "soup")
    area = trimesh.triangles.area(raw.triangles)
    scale = float(np.max(np.ptp(raw.vertices[raw.faces.ravel()], axis=0)))
    good = area > 1e-12 * scale * scale
    ref_whole = trimesh.Trimesh(raw.vertices, raw.faces, process=True, validate=False)
    ref_clean = trimesh.Trimesh(raw.vertices, raw.faces[good], process=True, validate=False)
    assert n_bad == int(np.count_nonzero(~good))
    for ours, ref in ((whole, ref_whole), (clean, ref_clean)):
        np.testing.assert_array_equal(ours.vertices, ref.vertices)
        np.testing.assert_array_equal(ours.faces, ref.faces)
    topology = edge_topology(whole.faces)
    assert topology.watertight == bool(ref_whole.is_watertight and ref_whole.is_winding_consistent)
    assert topology.closed == ref_whole.is_watertight
    if ref_whole.is_watertight:
        assert (topology.n_misoriented == 0) == ref_whole.is_winding_consistent
    assert (n_flip == 0 and n_drop == 0 and n_degenerate == 0 and jitter < 1e-8) <= topology.watertight


@pytest.mark.parametrize("name", sorted(MESHES))
@pytest.mark.parametrize("inside_out", [False, True])
def test_volume_and_centroid_equal_trimesh(name, inside_out):
    mesh = MESHES[name].copy()
    mesh.apply_translation([120.0, -35.0, 7.0])
    if inside_out:
        mesh.invert()
    volume, centroid = volume_and_centroid(mesh.vertices, mesh.faces)
    assert volume == mesh.volume
    np.testing.assert_array_equal(centroid, mesh.center_mass)
    assert (volume < 0) == inside_out


def test_volume_of_the_example_equals_trimesh(casing_part):
    mesh = casing_part.mesh
    volume, centroid = volume_and_centroid(mesh.vertices, mesh.faces)
    assert volume == mesh.volume
    np.testing.assert_array_equal(centroid, mesh.center_mass)


def test_topology_counts():
    box = trimesh.creation.box(extents=(1, 1, 1))
    assert edge_topology(box.faces).watertight and edge_topology(box.faces).n_edges == 18
    opened = edge_topology(box.faces[1:])
    assert (opened.n_open, opened.n_nonmanifold, opened.closed) == (3, 0, False)
    fin = np.vstack([box.faces, [[0, 1, 8]]])  # a third face on edge 0-1
    assert edge_topology(fin).n_nonmanifold == 1
    flipped = box.faces.copy()
    flipped[[0, 5]] = flipped[[0, 5], ::-1]
    t = edge_topology(flipped)
    assert t.closed and not t.watertight and t.n_misoriented > 0
    assert "inconsistently wound" in t.describe()


def test_hash_collisions_fall_back_to_sorting_rows(monkeypatch):
    from vacfix.inputs import mesh_clean as mesh_module  # where the vertex merge lives

    raw = soup(MESHES["torus"], 5, 3e-9, 2, 1, 1)
    expected = clean_mesh(raw, "soup")
    # Every vertex one hash: the merge must notice and sort the rows themselves.
    monkeypatch.setattr(mesh_module, "_row_hash", lambda columns: np.zeros(columns[0].shape[0], dtype=np.int64))
    got = clean_mesh(raw, "soup")
    for ours, ref in zip(got[:2], expected[:2]):
        np.testing.assert_array_equal(ours.vertices, ref.vertices)
        np.testing.assert_array_equal(ours.faces, ref.faces)
