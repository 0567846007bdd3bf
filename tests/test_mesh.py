"""Loading, posing and measuring meshes; bad mesh input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from conftest import box_at
from vacfix.errors import ConfigError, MeshError
from vacfix.inputs.mesh import UP_ROTATIONS, load_mesh, pose_matrix


def write_box(tmp_path, name="box.stl", extents=(100, 60, 40)):
    path = tmp_path / name
    trimesh.creation.box(extents=extents).export(path)
    return path


def test_watertight_mass_and_com_from_volume(tmp_path):
    path = write_box(tmp_path)
    part = load_mesh(path)
    assert part.watertight and part.mass_source == "volume" and part.com_source == "volume"
    # 100 x 60 x 40 mm = 240 cm^3 of ABS at 1.05 g/cm^3.
    assert part.mass_kg == pytest.approx(0.240 * 1.05)
    np.testing.assert_allclose(part.com, 0.0, atol=1e-9)
    assert load_mesh(path, mass_kg=2.0).mass_kg == 2.0


def test_open_mesh_needs_mass_and_uses_surface_centroid(tmp_path):
    mesh = box_at([0, 0, 0], [10, 10, 10])
    mesh.update_faces(mesh.face_normals[:, 2] > -0.5)  # remove the bottom: open
    mesh.remove_unreferenced_vertices()
    path = tmp_path / "open.stl"
    mesh.export(path)
    with pytest.raises(ConfigError, match="not watertight.*--mass"):
        load_mesh(path)
    part = load_mesh(path, mass_kg=0.5)
    assert part.com_source == "surface"
    assert any("surface centroid" in w for w in part.warnings)
    # Four walls and a top, area-weighted: centroid above mid-height.
    assert part.com[2] == pytest.approx((4 * 100 * 5 + 100 * 10) / 500)
    given = load_mesh(path, mass_kg=0.5, com=[1, 2, 3])
    np.testing.assert_allclose(given.com, [1, 2, 3])


@pytest.mark.parametrize(
    "up, mapped",
    [("+Z", (1, 2, 3)), ("-Z", (1, -2, -3)), ("+Y", (1, -3, 2)), ("-Y", (1, 3, -2)), ("+X", (-3, 2, 1)), ("-X", (3, 2, -1))],
)
def test_up_rotations_follow_cases_yaml(up, mapped):
    np.testing.assert_allclose(pose_matrix("mm", up)[:3, :3] @ [1, 2, 3], mapped)
    assert np.linalg.det(UP_ROTATIONS[up]) == pytest.approx(1.0)


def test_units_scale_and_warning(tmp_path):
    path = write_box(tmp_path, extents=(0.1, 0.06, 0.04))
    raw = load_mesh(path, mass_kg=0.2)
    assert any("--units" in w for w in raw.warnings)
    scaled = load_mesh(path, units="m", mass_kg=0.2)
    np.testing.assert_allclose(scaled.mesh.extents, [100, 60, 40])
    assert not any("--units" in w for w in scaled.warnings)
    inch = load_mesh(write_box(tmp_path, "in.stl", (1, 1, 1)), units="in", mass_kg=0.1)
    np.testing.assert_allclose(inch.mesh.extents, 25.4)


def test_transform_applied_after_pose(tmp_path):
    path = write_box(tmp_path)
    t = np.eye(4)
    t[:3, 3] = [10, 20, 30]
    part = load_mesh(path, transform=t)
    np.testing.assert_allclose(part.com, [10, 20, 30], atol=1e-9)
    with pytest.raises(ConfigError, match="singular"):
        load_mesh(path, transform=np.zeros((4, 4)))


def test_degenerate_faces_dropped_with_count(tmp_path):
    mesh = trimesh.creation.box(extents=(10, 10, 10))
    v = np.vstack([mesh.vertices, [[0, 0, 0], [1, 1, 1], [2, 2, 2]]])
    f = np.vstack([mesh.faces, [[8, 9, 10]]])  # collinear: zero area
    part = load_mesh(trimesh.Trimesh(v, f, process=False), mass_kg=1.0)
    assert part.n_degenerate_dropped == 1
    assert len(part.mesh.faces) == 12


@pytest.mark.parametrize(
    "content, match",
    [
        (b"", "is empty"),
        (b"solid x\n facet normal 0 0 1\n outer loop\n vertex 1 2\n garbage\nendsolid\n", "could not be read|no faces|holds no"),
        (b"\x89PNG\r\n\x1a\n" + bytes(200), "is a PNG image, not a mesh"),
    ],
)
def test_bad_files(tmp_path, content, match):
    path = tmp_path / "bad.stl"
    path.write_bytes(content)
    with pytest.raises(MeshError, match=match):
        load_mesh(path, mass_kg=1.0)


def test_missing_and_folder(tmp_path):
    with pytest.raises(MeshError, match="not found"):
        load_mesh(tmp_path / "nope.stl")
    with pytest.raises(MeshError, match="is a folder"):
        load_mesh(tmp_path)


def test_nan_vertices(tmp_path):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]], float)
    with pytest.raises(MeshError, match="NaN"):
        load_mesh(trimesh.Trimesh(v, [[0, 1, 2]], process=False), mass_kg=1.0)
