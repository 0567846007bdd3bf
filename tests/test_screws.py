"""Screw files: YAML, JSON, CSV, and every bad entry named."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vacfix.errors import ScrewFileError
from vacfix.inputs.screws import load_screws


def test_yaml_json_csv_agree(tmp_path):
    entries = [
        {"id": "a", "position": [1, 2, 3]},
        {"id": 7, "position": [4, 5, 6], "axis": [1, 0, 0], "torque": 150},
    ]
    (tmp_path / "s.json").write_text(json.dumps({"screws": entries}))
    (tmp_path / "s.yaml").write_text("mass_kg: 1.2\nscrews:\n  - {id: a, position: [1, 2, 3]}\n  - {id: 7, position: [4, 5, 6], axis: [2, 0, 0], torque: 150}\n")
    (tmp_path / "s.csv").write_text("id,x,y,z,ax,ay,az,torque\na,1,2,3,,,,\n7,4,5,6,1,0,0,150\n")
    files = [load_screws(tmp_path / n) for n in ("s.json", "s.yaml", "s.csv")]
    assert files[1].mass_kg == 1.2
    for f in files:
        assert [s.id for s in f.screws] == ["a", "7"]
        np.testing.assert_allclose(f.screws[0].axis, [0, 0, -1])
        np.testing.assert_allclose(f.screws[1].axis, [1, 0, 0])  # normalised
        assert f.screws[1].torque == 150.0


@pytest.mark.parametrize(
    "text, match",
    [
        ("screws:\n  - {id: a, position: [1, 2, 3]}\n  - {id: a, position: [1, 2, 3]}\n", r"entry 1 \(id 'a'\): duplicate id 'a'"),
        ("screws:\n  - {id: a, position: [1, .nan, 3]}\n", r"entry 0 \(id 'a'\): position has a NaN"),
        ("screws:\n  - {id: a, position: [1, 2]}\n", "position must be three numbers"),
        ("screws:\n  - {id: a, position: [1, 2, 3], axis: [0, 0, 0]}\n", "axis is the zero vector"),
        ("screws:\n  - {position: [1, 2, 3]}\n", "missing 'id'"),
        ("screws:\n  - {id: b}\n", "missing 'position'"),
        ("screws:\n  - {id: a, position: [1, 2, 3], torque: x}\n", "torque must be a number"),
        ("screws: []\n", "non-empty list"),
        ("nothing: here\n", "no 'screws' list"),
        ("screws: [\n", "not valid YAML"),
    ],
)
def test_bad_entries_named(tmp_path, text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScrewFileError, match=match) as info:
        load_screws(path)
    assert "bad.yaml" in str(info.value)


def test_missing_screw_file(tmp_path):
    with pytest.raises(ScrewFileError, match="not found.*--screws"):
        load_screws(tmp_path / "none.yaml")
