"""Input files: regular files only, size limits, and YAML read with limits."""

from __future__ import annotations

import os

import pytest

from vacfix.errors import ScrewFileError
from vacfix.inputs.files import check_regular, read_text
from vacfix.inputs.safeyaml import MAX_NODES, parse_text, short

E = ScrewFileError


def test_regular_files_only(tmp_path):
    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "zero").symlink_to("/dev/zero")
    (tmp_path / "dangling").symlink_to(tmp_path / "gone")
    (tmp_path / "dir").mkdir()
    for name, match in [("pipe", r"is a named pipe \(FIFO\), not a regular file"), ("zero", "is a character device"),
                        ("dangling", "is a symbolic link to '.*gone', which does not exist"), ("dir", "is a folder: --x takes"),
                        ("none", "not found: check the path given to --x")]:
        with pytest.raises(E, match=match):
            check_regular(tmp_path / name, "thing", "--x", E)


def test_size_limit_and_encoding(tmp_path):
    p = tmp_path / "f"
    p.write_bytes(b"x" * 2000)
    with pytest.raises(E, match="is 2 KB; vacfix reads at most 1000 bytes"):
        read_text(p, "thing", "--x", E, limit=1000)
    p.write_bytes(b"\xef\xbb\xbfhello")
    assert read_text(p, "thing", "--x", E) == "hello"  # the BOM is dropped
    p.write_bytes(b"abc\xff")
    with pytest.raises(E, match=r"is not UTF-8 text \(byte 0xff at offset 3\)"):
        read_text(p, "thing", "--x", E)


@pytest.mark.parametrize("text, match", [
    ("a: &a [1, *a]\n", "recursive alias"),
    ("a: *nowhere\n", "has no anchor"),
    ("x: " + "[" * 40 + "]" * 40, "nested more than 32 deep"),
    ("".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 10) if p else ', '.join(['v'] * 10)}]\n"
             for p, c in zip([""] + list("abcdef"), "abcdefg")), f"more than {MAX_NODES:,}"),
    ("a: [1, 2\n", r"not valid YAML: .* line 2, column 1"),
    ("--- 1\n--- 2\n", "not valid YAML"),
])
def test_yaml_limits(text, match):
    with pytest.raises(E, match=match) as info:
        parse_text(text, "f.yaml", "yaml", E)
    assert len(str(info.value)) < 300


def test_yaml_numbers():
    data = parse_text("a: 1e308\nb: 5e0\nc: -1.5E-3\nd: 10\ne: .5\nf: '1e3'\ng: .inf\n", "f", "yaml", E)
    assert data == {"a": 1e308, "b": 5.0, "c": -1.5e-3, "d": 10, "e": 0.5, "f": "1e3", "g": float("inf")}


def test_json_depth_and_syntax():
    with pytest.raises(E, match="nested too deep"):
        parse_text("[" * 100_000 + "]" * 100_000, "f.json", "json", E)
    with pytest.raises(E, match=r"not valid JSON: Expecting value at line 1, column 2"):
        parse_text("[,]", "f.json", "json", E)


def test_short_bounds_any_value():
    assert len(short(list(range(10**6)))) <= 100
    assert len(short("x" * 10**6)) <= 100
    deep: list = []
    for _ in range(1000):
        deep = [deep]
    assert len(short(deep)) <= 100
