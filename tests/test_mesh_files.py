"""Reading a mesh file safely: what is not a regular mesh file gets one line naming it and the fix, at once."""

from __future__ import annotations

import gzip
import os
import threading

import numpy as np
import pytest
import trimesh

from vacfix.errors import ConfigError, MeshError
from vacfix.inputs.mesh import load_mesh, read_mesh_file


def stl_bytes(mesh: trimesh.Trimesh | None = None) -> bytes:
    return trimesh.exchange.stl.export_stl(mesh if mesh is not None else trimesh.creation.box(extents=(40, 30, 10)))


def load_within(path, seconds: float = 10.0, **kw):
    """load_mesh in a thread: returns its exception, failing if it blocks."""
    out: list[BaseException | None] = [None]

    def run():
        try:
            load_mesh(path, mass_kg=1.0, **kw)
        except BaseException as exc:  # handed to the test
            out[0] = exc

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f"load_mesh({path}) blocked"
    return out[0]


def one_line(exc: BaseException | None, *needles: str) -> str:
    assert isinstance(exc, MeshError), repr(exc)
    text = str(exc)
    assert "\n" not in text
    for needle in needles:
        assert needle in text, text
    return text


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
def test_named_pipe_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "part.stl"
    os.mkfifo(fifo)  # nobody writes: opening it for reading would block forever
    one_line(load_within(fifo), str(fifo), "named pipe (FIFO)", "not a regular file")


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_link_to_dev_zero_is_refused_without_reading(tmp_path):
    link = tmp_path / "part.stl"
    link.symlink_to("/dev/zero")
    one_line(load_within(link), str(link), "character device", "/dev/zero", "not a regular file")
    one_line(load_within("/dev/zero"), "character device")


def test_dangling_link_is_named(tmp_path):
    link = tmp_path / "part.stl"
    link.symlink_to(tmp_path / "gone.stl")
    one_line(load_within(link), "is a link to", "does not exist")


def test_size_cap(tmp_path, monkeypatch):
    path = tmp_path / "big.stl"
    path.write_bytes(stl_bytes(trimesh.creation.icosphere(4)))  # 5,120 triangles, 256 KB
    monkeypatch.setenv("VACFIX_MAX_MESH_MB", "0.1")
    one_line(load_within(path), str(path), "over the 0.1 MB vacfix reads", "VACFIX_MAX_MESH_MB")
    with pytest.raises(MeshError, match="over the"):
        read_mesh_file(path)
    assert read_mesh_file(path, max_bytes=1 << 20)[0].faces.shape == (5120, 3)
    monkeypatch.setenv("VACFIX_MAX_MESH_MB", "lots")
    with pytest.raises(ConfigError, match="VACFIX_MAX_MESH_MB='lots' is not a number"):
        load_mesh(path, mass_kg=1.0)
    monkeypatch.setenv("VACFIX_MAX_MESH_MB", "1")
    assert len(load_mesh(path, mass_kg=1.0).mesh.faces) == 5120


@pytest.mark.parametrize(
    "pack, what",
    [(gzip.compress, "is gzip-compressed: gunzip it first"), (lambda b: b"\xfd7zXZ\x00" + b[:300], "is xz-compressed: unxz it first")],
)
def test_compressed_stl_says_so(tmp_path, pack, what):
    path = tmp_path / "part.stl"
    path.write_bytes(pack(stl_bytes()))
    text = one_line(load_within(path), str(path), what)
    assert "truncated" not in text and "triangles" not in text


def test_truncated_binary_stl_still_named(tmp_path):
    path = tmp_path / "cut.stl"
    path.write_bytes(stl_bytes()[:-30])
    one_line(load_within(path), "is truncated", "announces 12 triangles")


def test_zero_triangle_binary_stl(tmp_path):
    path = tmp_path / "empty.stl"
    path.write_bytes(bytes(80) + (0).to_bytes(4, "little"))
    one_line(load_within(path), "holds no triangles")


def test_binary_stl_whose_header_says_solid(tmp_path):
    # Some exporters start the 80-byte binary header with "solid": still binary.
    data = bytearray(stl_bytes())
    data[:80] = b"solid exported by a CAD tool".ljust(80, b" ")
    path = tmp_path / "solid_header.stl"
    path.write_bytes(bytes(data))
    part = load_mesh(path)
    assert part.watertight and len(part.mesh.faces) == 12


def test_binary_stl_reads_as_trimesh_reads_it(casing_part):
    from vacfix.examples import CASING_MESH

    ours, digest = read_mesh_file(CASING_MESH)
    theirs = trimesh.load(CASING_MESH, process=False)
    np.testing.assert_array_equal(ours.vertices, theirs.vertices)
    np.testing.assert_array_equal(ours.faces, theirs.faces)
    assert digest == casing_part.sha256 and len(digest) == 64


def box_with_flipped_face() -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=(10, 10, 10))
    faces = box.faces.copy()
    faces[0] = faces[0, ::-1]
    return trimesh.Trimesh(box.vertices, faces, process=False)


def test_inconsistent_winding_is_not_called_open():
    with pytest.raises(MeshError, match=r"closed but inconsistently wound \(3 edges .*orient its faces.*--mass KG") as info:
        load_mesh(box_with_flipped_face())
    assert "not watertight" not in str(info.value)
    part = load_mesh(box_with_flipped_face(), mass_kg=0.1)
    assert not part.watertight and part.com_source == "surface"
    assert any("inconsistently wound" in w for w in part.warnings)


def test_open_mesh_says_how_open():
    box = trimesh.creation.box(extents=(10, 10, 10))
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:], process=False)  # one side missing
    with pytest.raises(ConfigError, match=r"is not watertight \(4 open edges\), so its mass cannot be computed: pass --mass KG"):
        load_mesh(open_box)
    warning = load_mesh(open_box, mass_kg=0.1).warnings[-1]
    assert "not watertight (4 open edges)" in warning and "winding" not in warning
