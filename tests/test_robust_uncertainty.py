"""The uncertainty set: documented defaults, every field checked with its fix, files with a 'did you mean'."""

from __future__ import annotations

import json

import pytest

from vacfix.errors import ConfigError
from vacfix.robust import GROUPS, UncertaintySet, load_uncertainty, nominal_set, uncertainty_from_dict


def test_defaults_are_the_issue_s():
    u = UncertaintySet()
    assert u.com_mm == (10.0, 10.0, 5.0) and u.com_shape == "box"
    assert u.mass_rel == 0.2
    assert u.mu_range == (0.3, 0.7)
    assert u.press_point_mm == 1.0 and u.press_cone_deg == 5.0 and u.placement_mm == 1.0
    assert u.stiffness_scale == (0.7, 1.3) and u.stiffness_ratio == (0.7, 1.3)
    assert u.active() == GROUPS
    assert u.ratio_grid() == (0.7, 1.0, 1.3)


@pytest.mark.parametrize(("changes", "message"), [
    ({"com_mm": (10.0, 10.0)}, r"com_mm must be three half-widths \[x, y, z\] in mm"),
    ({"com_mm": (10.0, -1.0, 5.0)}, r"com_mm\[1\] must be >= 0 mm, got -1: give the COM tolerance"),
    ({"com_shape": "sphere"}, r"com_shape must be one of box, ellipsoid, got 'sphere'"),
    ({"mass_rel": 1.5}, r"mass_rel must be at most 0.9, got 1.5: give the mass tolerance as a fraction"),
    ({"mass_rel": True}, r"mass_rel must be a number, got True \(a boolean\)"),
    ({"mu_range": (0.7, 0.3)}, r"mu_range must be \[low, high\] with low <= high, got \[0.7, 0.3\]: give the friction range"),
    ({"mu_range": (0.3,)}, r"mu_range must be two numbers \[low, high\]"),
    ({"stiffness_scale": (1.1, 1.3)}, r"stiffness_scale \[1.1, 1.3\] must contain the nominal value 1"),
    ({"stiffness_ratio": (0.0, 1.3)}, r"stiffness_ratio\[0\] must be >= 0.001"),
    ({"press_cone_deg": 45.0}, r"press_cone_deg must be at most 30 deg, got 45: give the cone's half-angle"),
    ({"press_point_mm": -1.0}, r"press_point_mm must be >= 0 mm"),
    ({"cone_sides": 2}, r"cone_sides must be a whole number from 3 to 64, got 2"),
    ({"placement_samples": 1.5}, r"placement_samples must be a whole number"),
    ({"polygon_directions": 3}, r"polygon_directions must be a whole number from 4 to 720"),
])
def test_bad_fields_are_named_with_the_fix(changes, message):
    with pytest.raises(ConfigError, match=message):
        UncertaintySet(**changes)


def test_only_keeps_one_group_and_nominal_keeps_none():
    u = UncertaintySet()
    assert u.only("com").active() == ("com",)
    assert u.only("mu", "mass").active() == ("mass", "mu")
    assert nominal_set().active() == () and nominal_set().is_nominal
    assert u.only().describe() == "nothing uncertain"
    with pytest.raises(ConfigError, match=r"unknown uncertainty group\(s\) 'friction': the groups are mass, com"):
        u.only("friction")


def test_yaml_file_over_the_defaults(tmp_path):
    path = tmp_path / "u.yaml"
    path.write_text("# tolerances of the test part\ncom_mm: [5, 8, 2]\ncom_shape: ellipsoid\nmu_range: [0.4, 0.6]\n"
                    "press_cone_deg: 3\nmass_rel: 0.1\n")
    u = load_uncertainty(path)
    assert u.com_mm == (5.0, 8.0, 2.0) and u.com_shape == "ellipsoid" and u.mu_range == (0.4, 0.6)
    assert u.press_cone_deg == 3.0 and u.mass_rel == 0.1
    assert u.placement_mm == 1.0  # untouched: the default
    assert uncertainty_from_dict(u.to_dict()) == u  # the plan.json view reads back


def test_file_under_an_uncertainty_key_and_json(tmp_path):
    path = tmp_path / "u.json"
    path.write_text(json.dumps({"uncertainty": {"mu_range": None, "placement_mm": 0}}))
    u = load_uncertainty(path)
    assert u.mu_range is None and u.placement_mm == 0.0
    assert "mu" not in u.active() and "placement" not in u.active()


@pytest.mark.parametrize(("text", "message"), [
    ("mass_rell: 0.1\n", r"uncertainty file '.*u.yaml': unknown key 'mass_rell' \(did you mean 'mass_rel'\?\); the keys are com_mm"),
    ("com_tolerance: [1, 1, 1]\n", r"unknown key 'com_tolerance'"),
    ("mu_range: [0.6, 0.2]\n", r"uncertainty file '.*u.yaml': mu_range must be \[low, high\] with low <= high"),
    ("com_mm: [1, 'a', 2]\n", r"com_mm must be a list of numbers"),
    ("- 1\n- 2\n", r"expected a mapping of uncertainty fields"),
    ("com_mm: [1, 2\n", r"is not valid YAML"),
])
def test_bad_files_name_the_file_and_field(tmp_path, text, message):
    path = tmp_path / "u.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_uncertainty(path)


def test_missing_file_names_the_flag(tmp_path):
    with pytest.raises(ConfigError, match=r"uncertainty file '.*nope.yaml' not found: check the path given to --uncertainty"):
        load_uncertainty(tmp_path / "nope.yaml")


def test_describe_names_every_tolerance():
    text = UncertaintySet().describe()
    for word in ("COM +-", "mass +-20 %", "mu 0.3-0.7", "press point +-1 mm", "within 5 deg", "placement +-1 mm", "k_t/k_n"):
        assert word in text


def test_flags_over_a_file_name_the_flag():
    from vacfix.robust.uncertainty import uncertainty_from_flags

    base = UncertaintySet(mass_rel=0.1)
    u = uncertainty_from_flags({"com_mm": [4.0, 4.0, 1.0], "press_cone_deg": 2.0, "mu_range": None}, base)
    assert u.com_mm == (4.0, 4.0, 1.0) and u.press_cone_deg == 2.0 and u.mass_rel == 0.1 and u.mu_range == (0.3, 0.7)
    with pytest.raises(ConfigError, match=r"^--mu-range must be \[low, high\] with low <= high, got \[0.9, 0.1\]"):
        uncertainty_from_flags({"mu_range": [0.9, 0.1]})
    with pytest.raises(ConfigError, match=r"^--com-tol\[2\] must be >= 0 mm"):
        uncertainty_from_flags({"com_mm": [1.0, 1.0, -2.0]})
