"""Screw files, field by field: types, ranges, unknown keys, CSV dialects, size limits."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vacfix.errors import ScrewFileError
from vacfix.inputs.screws import ENTRY_KEYS, MAX_SCREWS, TOP_KEYS, load_screws, parse_screws

GOOD = {"id": "a", "position": [1.0, 2.0, 3.0]}


def one(**fields):
    return parse_screws({"screws": [dict(GOOD, **fields)]}).screws[0]


@pytest.mark.parametrize("field, value, match", [
    ("position", [True, 0, 0], r"position\[0\] must be a number.*a boolean"),
    ("position", ["1", 0, 0], r"position\[0\] must be a number.*text"),
    ("position", [1, 2], "position must be three numbers"),
    ("position", [1e308, 0, 0], r"position\[0\] must be at most 1e\+06"),
    ("position", [math.inf, 0, 0], "NaN or infinite"),
    ("position", {"x": 1}, "position must be a list of 3 numbers"),
    ("axis", [0, 0, 0], "zero vector"),
    ("axis", [0, 0, None], r"axis\[2\] must be a number"),
    ("torque", True, "torque must be a number.*a boolean"),
    ("torque", "5", "torque must be a number.*text"),
    ("torque", math.nan, "torque must be finite"),
    ("torque", 1e12, "torque must be at most"),
    ("id", True, "id must be text or a whole number"),
    ("id", 1.5, "id must be text or a whole number"),
    ("id", ["a"], "id must be text or a whole number"),
    ("id", "a\nb", "line break"),
    ("id", "x" * 101, "101 characters long"),
    ("id", "  ", "missing 'id'"),
])
def test_bad_fields_name_the_entry_and_field(field, value, match):
    with pytest.raises(ScrewFileError, match=match) as info:
        one(**{field: value})
    assert "entry 0" in str(info.value)
    assert len(str(info.value)) < 300


def test_unknown_keys_suggest_the_nearest():
    with pytest.raises(ScrewFileError, match=r"unknown key 'axs' \(did you mean 'axis'\?\)"):
        one(axs=[1, 0, 0])
    with pytest.raises(ScrewFileError, match=r"unknown key 'mass' \(did you mean 'mass_kg'\?\)"):
        parse_screws({"mass": 1, "screws": [GOOD]})
    with pytest.raises(ScrewFileError, match=r"unknown key 'colour'; the keys are id, position, axis, torque"):
        one(colour="red")


@pytest.mark.parametrize("mass, match", [(True, "a boolean"), ("1.2", "text"), (0, "must be > 0"), (-1, "must be > 0"),
                                         (1e9, "at most 10000"), (math.nan, "finite")])
def test_mass_kg_is_a_plausible_number(mass, match):
    with pytest.raises(ScrewFileError, match=f"mass_kg.*{match}"):
        parse_screws({"mass_kg": mass, "screws": [GOOD]})


def test_implausible_mass_and_many_screws_warn():
    sf = parse_screws({"mass_kg": 80, "screws": [GOOD]})
    assert any("80 kg, which is implausible" in w for w in sf.warnings)
    sf = parse_screws({"screws": [{"id": str(k), "position": [k, 0, 0]} for k in range(60)]})
    assert any("60 screws" in w and "minutes" in w for w in sf.warnings)
    assert parse_screws({"mass_kg": 1.2, "screws": [GOOD]}).warnings == ()


def test_too_many_screws(tmp_path):
    with pytest.raises(ScrewFileError, match=f"holds {MAX_SCREWS + 1:,} screws; vacfix plans at most {MAX_SCREWS:,}"):
        parse_screws({"screws": [{"id": str(k), "position": [k, 0, 0]} for k in range(MAX_SCREWS + 1)]})
    big = tmp_path / "s.yaml"
    big.write_text("screws:\n" + "  - {id: x, position: [0, 0, 0]}\n" * 40_000)
    with pytest.raises(ScrewFileError, match=r"is 1\.\d MB; vacfix reads at most 1.0 MB"):
        load_screws(big)


def test_yaml_12_numbers_and_aliases(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("down: &d [0, 0, -1]\nscrews:\n  - {id: a, position: [1e1, 5e0, 1.5e1], axis: *d}\n")
    with pytest.raises(ScrewFileError, match="unknown key 'down'"):  # anchors live in known keys only
        load_screws(p)
    p.write_text("screws:\n  - {id: a, position: &p [1e1, 5e0, 1.5e1]}\n  - {id: b, position: *p, axis: [1, 0, 0]}\n")
    sf = load_screws(p)
    np.testing.assert_allclose(sf.screws[1].position, [10.0, 5.0, 15.0])


@pytest.mark.parametrize("text, match", [
    ("\ufeffid,x,y,z\na,1,2,3\n", None),
    ("id;x;y;z;torque\na;1,5;2;3;0,25\n", None),
    ("id\tx\ty\tz\na\t1.5\t2\t3\n", None),
    ('id,x,y,z\n"a, left",1.5,2,3\n', None),
    ("a,1,2,3\n", r"the first row 'a,1,2,3' is data, not a header"),
    ("id,x,y\na,1,2\n", "has no column z"),
    ("id,x,y,z,axs\na,1,2,3,1\n", r"unknown column 'axs' \(did you mean 'ax'\?\)"),
    ("id,x,y,z,ax\na,1,2,3,1\n", "all three axis columns"),
    ("id,x,y,z\na,1,2,oops\n", "row 1: column z must be a number, got 'oops'"),
    ("id,x,y,z\na,1,2,3,4\n", "5 values but the header has 4 columns"),
    ("id,x,y,z\na,1,2,nan\n", "z must be a finite number"),
])
def test_csv_dialects_and_messages(tmp_path, text, match):
    p = tmp_path / "s.csv"
    p.write_text(text, encoding="utf-8")
    if match is None:
        s = load_screws(p).screws[0]
        assert s.position[0] == 1.5 or s.position[0] == 1.0
    else:
        with pytest.raises(ScrewFileError, match=match):
            load_screws(p)


def test_csv_decimal_commas_and_quoted_ids(tmp_path):
    p = tmp_path / "s.csv"
    p.write_text("id;x;y;z;torque\na;1,5;2;3;0,25\n")
    s = load_screws(p).screws[0]
    np.testing.assert_allclose(s.position, [1.5, 2, 3])
    assert s.torque == 0.25
    p.write_text('id,x,y,z\n"a, left",1,2,3\n')
    assert load_screws(p).screws[0].id == "a, left"


VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=5), st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
                   st.lists(st.booleans(), min_size=3, max_size=3), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
KEYS = st.sampled_from([*ENTRY_KEYS, "axs", "posiiton", "tork", "Id", "x"])


@given(entries=st.lists(st.dictionaries(KEYS, VALUES, max_size=5), max_size=4),
       top=st.dictionaries(st.sampled_from([*TOP_KEYS, "mass", "units"]), VALUES, max_size=2))
def test_any_entry_is_a_screw_or_a_screw_file_error(entries, top):
    data = dict(top, screws=entries)
    try:
        sf = parse_screws(data)
    except ScrewFileError as exc:
        msg = str(exc)
        assert len(msg) < 400 and "\n" not in msg
        return
    for s in sf.screws:  # what is accepted is valid
        assert np.all(np.isfinite(s.position)) and abs(np.linalg.norm(s.axis) - 1) < 1e-9 and math.isfinite(s.torque)
    assert all(set(e) <= set(ENTRY_KEYS) for e in entries)
    assert set(top) <= set(TOP_KEYS)


def test_json_and_yaml_messages_name_the_line(tmp_path):
    p = tmp_path / "s.json"
    p.write_text('{"screws": [\n  {"id": "a",}\n]}')
    with pytest.raises(ScrewFileError, match=r"not valid JSON: .* line 2"):
        load_screws(p)
    p = tmp_path / "s.yaml"
    p.write_text("screws:\n  - {id: a, position: [0, 0\n")
    with pytest.raises(ScrewFileError, match=r"not valid YAML: .* line \d+"):
        load_screws(p)


def test_every_message_is_one_short_line_even_for_huge_values():
    with pytest.raises(ScrewFileError) as info:
        one(position=[list(range(10**5))] * 3)
    assert len(str(info.value)) < 300 and re.search(r"position\[0\] must be a number", str(info.value))
    with pytest.raises(ScrewFileError) as info:
        parse_screws({"screws": "x" * 10**6})
    assert len(str(info.value)) < 300
