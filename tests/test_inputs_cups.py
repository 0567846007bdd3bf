"""Cup files: the catalogue, one mapping or ``cups: [...]``, every field checked."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from vacfix.errors import CupModelError
from vacfix.inputs.cups import CUP_FILE_KEYS, SGB10, CupModel, cup_from_dict, load_cup

GOOD = {"name": "x", "radius_mm": 8.0, "f_max_n": 5.0}


def test_catalogue_and_files(tmp_path):
    assert load_cup("SGB10") is SGB10
    p = tmp_path / "cup.yaml"
    p.write_text("cups:\n  - {name: big, radius_mm: 12, f_max_n: 9.5, stroke_mm: 80}\n")
    cup = load_cup(p)
    assert (cup.name, cup.radius_mm, cup.f_max_n, cup.stroke_mm) == ("big", 12.0, 9.5, 80.0)
    p = tmp_path / "cup.json"
    p.write_text('{"radius_mm": 5e0, "f_max_n": 4}')
    assert load_cup(p).name == "cup" and load_cup(p).radius_mm == 5.0


@pytest.mark.parametrize("data, match", [
    ({"cups": 5}, r"'cups' must be a non-empty list of mappings, got 5"),
    ({"cups": {"a": 1}}, r"'cups' must be a non-empty list of mappings, got \{'a': 1\}"),
    ({"cups": []}, "'cups' must be a non-empty list"),
    ({"cups": [5]}, "expected a mapping"),
    ({"cups": [GOOD], "extra": 1}, r"unknown key 'extra'"),
    (5, "expected a mapping"),
    (dict(GOOD, f_max=5), r"unknown key 'f_max' \(did you mean 'f_max_n'\?\)"),
    ({"name": "x", "radius_mm": 8}, "missing f_max_n"),
    (dict(GOOD, radius_mm=True), "radius_mm must be a number.*a boolean"),
    (dict(GOOD, radius_mm="8"), "radius_mm must be a number.*text"),
    (dict(GOOD, radius_mm=0), "radius_mm must be > 0"),
    (dict(GOOD, radius_mm=1e9), "radius_mm must be at most 500"),
    (dict(GOOD, f_max_n=math.nan), "f_max_n must be a finite number"),
    (dict(GOOD, stroke_mm=-1), "stroke_mm must be >= 0"),
    (dict(GOOD, name=True), "name must be text"),
])
def test_bad_cup_data(data, match):
    with pytest.raises(CupModelError, match=match):
        cup_from_dict(data, "cup file 'c.yaml'")


def test_names_and_paths(tmp_path):
    with pytest.raises(CupModelError, match=r"unknown cup model 'sgb1' \(did you mean 'sgb10'\?\)"):
        load_cup("sgb1")
    with pytest.raises(CupModelError, match=r"cup file 'nope.yaml' not found: check the path given to --cup"):
        load_cup("nope.yaml")
    (tmp_path / "d.yaml").mkdir()
    with pytest.raises(CupModelError, match="is a folder"):
        load_cup(tmp_path / "d.yaml")


def test_the_dataclass_refuses_booleans():
    with pytest.raises(CupModelError, match="radius_mm must be a positive number"):
        CupModel(name="x", radius_mm=True, f_max_n=5.0)


VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10, 10**7), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=4), st.lists(st.integers(), max_size=2))


@given(st.dictionaries(st.sampled_from([*CUP_FILE_KEYS, "radius", "fmax"]), VALUES, max_size=6))
def test_any_mapping_is_a_cup_or_a_cup_error(data):
    try:
        cup = cup_from_dict(data, "cup file 'c.yaml'")
    except CupModelError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 300
        return
    assert math.isfinite(cup.radius_mm) and cup.radius_mm > 0 and cup.f_max_n > 0
    assert set(data) <= set(CUP_FILE_KEYS)


def test_a_module_section_reaches_the_access_solids_and_a_typo_is_named(tmp_path, capsys):
    from vacfix.access import module_for_cup
    from vacfix.cli.main import main

    good = tmp_path / "cup.yaml"
    good.write_text("name: wide\nradius_mm: 8.7\nf_max_n: 5.7\nmodule:\n  column_radius_mm: 12\n")
    cup = load_cup(good)
    assert module_for_cup(cup, cup.module).column_radius_mm == 12.0
    assert module_for_cup(load_cup("sgb10"), None).column_radius_mm != 12.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nradius_mm: 8.7\nf_max_n: 5.7\nmodule:\n  colum_radius_mm: 3\n")
    out = tmp_path / "o"
    assert main(["demo", "--cup", str(bad), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "did you mean 'column_radius_mm'" in err
    assert not out.exists()
    (tmp_path / "list.yaml").write_text("name: x\nradius_mm: 8.7\nf_max_n: 5.7\nmodule: [1, 2]\n")
    with pytest.raises(CupModelError, match="'module' must be a mapping"):
        load_cup(tmp_path / "list.yaml")
