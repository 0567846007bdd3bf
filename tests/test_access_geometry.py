"""Module geometry, the table and the tool: defaults, parsing, and every bad input with its message."""

from __future__ import annotations

import math

import pytest

from vacfix.access import (
    SGB10_MODULE,
    ModuleGeometry,
    ModuleGeometryError,
    Table,
    ToolSpec,
    load_module,
    module_for_cup,
    parse_table,
)
from vacfix.errors import ConfigError, CupModelError
from vacfix.inputs.cups import SGB10, CupModel


def test_sgb10_defaults_agree_with_the_cup_catalogue() -> None:
    m = module_for_cup(SGB10)
    assert m == SGB10_MODULE
    assert m.base_box_mm[:2] == (SGB10.base_size_mm, SGB10.base_size_mm)
    assert (m.zero_height_mm, m.stroke_mm) == (SGB10.base_height_mm, SGB10.stroke_mm)
    assert m.cup_radius_mm >= SGB10.radius_mm  # the cup body is at least as wide as its suction disk
    d = m.to_dict()
    assert d["column_shape"] == "round" and d["base_box_mm"] == [50.0, 50.0, 30.0]


def test_module_section_from_a_cup_file(tmp_path) -> None:
    f = tmp_path / "cup.yaml"
    f.write_text("name: big\nradius_mm: 12\nf_max_n: 9\nbase_size_mm: 70\nstroke_mm: 40\n"
                 "module:\n  column_box_mm: [30, 20]\n  base_box_mm: [70, 60, 25]\n  clearance_mm: 2\n")
    cup = CupModel(name="big", radius_mm=12, f_max_n=9, base_size_mm=70, stroke_mm=40)
    m = load_module(f, cup)
    assert m.column_radius_mm is None and m.column_box_mm == (30.0, 20.0)
    assert m.base_box_mm == (70.0, 60.0, 25.0) and m.clearance_mm == 2.0 and m.stroke_mm == 40.0
    assert m.base_pitch == (70.0, 60.0)


def test_a_cup_file_without_a_module_section_gives_the_defaults_with_the_cups_base(tmp_path) -> None:
    f = tmp_path / "cup.yaml"
    f.write_text("cups:\n  - name: wide\n    radius_mm: 8.7\n    f_max_n: 5.7\n    base_size_mm: 60\n")
    m = load_module(f, CupModel(name="wide", radius_mm=8.7, f_max_n=5.7, base_size_mm=60))
    assert m.base_box_mm == (60.0, 60.0, 30.0)


@pytest.mark.parametrize(
    ("section", "match"),
    [
        ({"colum_radius_mm": 10}, r"colum_radius_mm.*column_radius_mm"),
        ({"cup_height_mm": "tall"}, r"cup_height_mm must be a number"),
        ({"cup_height_mm": True}, r"cup_height_mm must be a number"),
        ({"cup_height_mm": 0}, r"cup_height_mm must be > 0"),
        ({"clearance_mm": -1}, r"clearance_mm must be >= 0"),
        ({"base_box_mm": [50, 50]}, r"base_box_mm must be a list of 3 numbers"),
        ({"column_box_mm": [30, 30], "column_radius_mm": 10}, r"either a radius .* or a box .*not both"),
        ({"column_radius_mm": 30}, r"must fit inside the base's footprint"),
        ({"cup_radius_mm": 26}, r"must fit inside the base's footprint"),
        ({"base_box_mm": [50, 50, 70]}, r"no room for the column"),
        ({"stroke_mm": 60}, r"contradicts the cup's stroke_mm 50"),
        ({"zero_height_mm": 90}, r"contradicts the cup's base_height_mm 80"),
        ([1, 2], r"'module' must be a mapping"),
    ],
)
def test_bad_module_sections_name_the_field(section, match) -> None:
    with pytest.raises(ModuleGeometryError, match=match):
        module_for_cup(SGB10, section, "cup file 'x.yaml', module")


def test_module_errors_are_cup_model_errors() -> None:
    assert issubclass(ModuleGeometryError, CupModelError)
    with pytest.raises(ModuleGeometryError, match="column"):
        ModuleGeometry(column_radius_mm=None)


def test_table_parsing() -> None:
    t = parse_table("-100, -80, 120,90")
    assert (t.x0, t.y0, t.x1, t.y1) == (-100, -80, 120, 90) and t.bounded
    assert not Table().bounded
    assert Table().to_dict() == {"x0": None, "y0": None, "x1": None, "y1": None}


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("1,2,3", r"four numbers X0,Y0,X1,Y1"),
        ("a,0,1,1", r"got 'a'"),
        ("0,0,inf,1", r"must be finite"),
        ("10,0,0,5", r"X0 < X1 and Y0 < Y1"),
        ("0,5,10,5", r"X0 < X1 and Y0 < Y1"),
    ],
)
def test_bad_table_flags(text, match) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_table(text)


def test_tool_segments() -> None:
    assert ToolSpec().segments() == ((1.0, 150.0, 15.0),)
    bit = ToolSpec(bit_length_mm=40, bit_diameter_mm=5)
    assert bit.segments() == ((1.0, 40.0, 2.5), (40.0, 190.0, 15.0))
    assert ToolSpec().to_dict()["diameter_mm"] == 30.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"diameter_mm": 0}, "diameter_mm must be a positive number"),
        ({"length_mm": math.nan}, "length_mm must be a positive number"),
        ({"tip_mm": -1}, "tip_mm must be a number >= 0"),
        ({"tip_mm": 200}, "must be shorter than the tool"),
        ({"clearance_mm": True}, "clearance_mm must be a number >= 0"),
    ],
)
def test_bad_tools(kwargs, match) -> None:
    with pytest.raises(ConfigError, match=match):
        ToolSpec(**kwargs)
