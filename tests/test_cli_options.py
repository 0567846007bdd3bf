"""Every numeric option fed NaN, ±inf, 0, negative and huge values: refused naming the flag, or accepted,
as its range says; combinations, memory estimates and option spelling."""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vacfix.cli.main import main
from vacfix.cli.parser import UsageError, build_parser, check_args, flagify, join_negative_values, parse_args

POSITIONAL = {"candidates": ["m.stl", "--out", "o"], "plan": ["m.stl", "--out", "o"], "demo": [],
              "report": ["p.json"], "export-mjcf": ["p.json"], "simulate": ["p.json"], "batch": ["parts.yaml", "--out", "o"]}
PARSER = build_parser()


def numeric_options() -> list[tuple[str, str, object]]:
    """(command, flag, type function) of every option that takes a number."""
    out = []
    for action in PARSER._actions:
        if isinstance(action, argparse._SubParsersAction):
            for command, sub in action.choices.items():
                for a in sub._actions:
                    if a.option_strings and getattr(a.type, "__name__", "").startswith("--") and hasattr(a.type, "lo"):
                        out.append((command, a.option_strings[0], a.type))
    return out


OPTIONS = numeric_options()


def parse(command: str, flag: str, value: str) -> argparse.Namespace:
    argv = [command, *POSITIONAL[command], flag, value]
    return PARSER.parse_args(join_negative_values(argv, PARSER))


def accepts(t, v: float) -> bool:
    if not math.isfinite(v) or (t.lo is not None and (v < t.lo or (t.lo_open and v == t.lo))) or (t.hi is not None and v > t.hi):
        return False
    return not t.integer or float(v).is_integer()


def test_every_numeric_option_has_a_range():
    flags = {f for _, f, _ in OPTIONS}
    assert {"--grid", "--press", "--mu", "--table-z", "--footprint", "--sweep-step", "--seal-rays", "--search-budget",
            "--time-limit", "--mass", "--density", "--cycles", "--tol-mm", "--n", "--k", "--theta"} <= flags
    for action in PARSER._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                for a in sub._actions:
                    assert a.type not in (float, int), f"{a.option_strings} takes a number without a range"


@pytest.mark.parametrize("command, flag, t", OPTIONS, ids=[f"{c} {f}" for c, f, _ in OPTIONS])
def test_nan_inf_zero_negative_huge(command, flag, t):
    for text in ["nan", "NaN", "inf", "-inf", "Infinity", "0", "-0", "-1", "-1e300", "1e300", "1e308", "true", "", "1,5"]:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        ok = accepts(t, value)
        if ok:
            assert getattr(parse(command, flag, text), flag.lstrip("-").replace("-", "_")) == pytest.approx(value)
        else:
            with pytest.raises(UsageError, match=rf"argument {flag}: must be"):
                parse(command, flag, text)


@settings(max_examples=60)
@given(st.sampled_from(OPTIONS), st.floats(allow_nan=True, allow_infinity=True))
def test_any_float_is_accepted_exactly_when_in_range(option, value):
    command, flag, t = option
    text = repr(value)
    if accepts(t, value):
        parse(command, flag, text)
    else:
        with pytest.raises(UsageError, match=rf"argument {flag}: must be"):
            parse(command, flag, text)


@pytest.mark.parametrize("flag, bad, good", [
    ("--grid", ["0", "-2"], ["0.5", "2"]), ("--press", ["-1", "1e12"], ["0", "18"]), ("--mu", ["-0.1", "1e308"], ["0", "0.5"]),
    ("--search-budget", ["0", "-5", "2.5"], ["1", "4000000", "4e6"]), ("--time-limit", ["-1"], ["0", "10"]),
    ("--seal-rays", ["2", "1e7"], ["3", "60"]), ("--sweep-step", ["0"], ["0.5"]), ("--table-z", ["nan", "inf"], ["-100", "0"]),
    ("--footprint", ["inf", "0"], ["60"]), ("--mass", ["0", "-1", "nan"], ["1.19"]), ("--nmax", ["5", "0"], ["4"]),
])
def test_documented_ranges(flag, bad, good):
    for v in bad:
        with pytest.raises(UsageError, match=flag):
            parse("plan", flag, v)
    for v in good:
        parse("plan", flag, v)


@pytest.mark.parametrize("command, flag, t", OPTIONS[::3], ids=[f"{c} {f}" for c, f, _ in OPTIONS[::3]])
def test_a_refused_value_exits_2_with_one_line(command, flag, t, capsys, tmp_path):
    code = main([command, *POSITIONAL[command], flag, "nan"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"vacfix: error: argument {flag}: must be a finite number")


def test_combinations_name_both_flags():
    with pytest.raises(UsageError, match="--nmin 3 is more than --nmax 2"):
        parse_args(["plan", "m.stl", "--out", "o", "--nmin", "3", "--nmax", "2"])
    with pytest.raises(UsageError, match=r"--press 18 N in --sweep-step 0.0001 N steps makes 180,001 points.*--sweep-step 0.018"):
        parse_args(["plan", "m.stl", "--out", "o", "--sweep-step", "1e-4"])
    args = parse_args(["plan", "m.stl", "--out", "o", "--press", "1000", "--sweep-step", "1"])
    check_args(args)


def test_negative_values_are_values():
    args = parse_args(["plan", "m.stl", "--out", "o", "--com", "-10,0,0", "--table-z", "-1e3", "--up", "-Y"])
    assert args.com == [-10.0, 0.0, 0.0] and args.table_z == -1000.0 and args.up == "-Y"
    assert parse_args(["plan", "m.stl", "--out", "o", "--up", "y"]).up == "+Y"


def test_misspelt_options_suggest_the_nearest():
    with pytest.raises(UsageError, match=r"'--presss' \(did you mean '--press'\?\)"):
        parse_args(["plan", "m.stl", "--out", "o", "--presss", "5"])
    with pytest.raises(UsageError, match=r"'--expermients' \(did you mean '--experiments'\?\)"):
        parse_args(["simulate", "p.json", "--expermients"])


def test_config_messages_name_flags_not_fields():
    assert flagify("press_n must be >= 0; grid_mm must be positive; n_min=3, n_max=2") == \
        "--press must be >= 0; --grid must be positive; --nmin=3, --nmax=2"


def test_help_and_errors_do_not_load_the_heavy_modules():
    code = ("import sys; from vacfix.cli.main import main; rc = main(['plan', 'm.stl', '--out', 'o', '--press', 'nan']); "
            "heavy = [m for m in ('numpy', 'scipy', 'trimesh', 'matplotlib', 'numba') if m in sys.modules]; print(rc, heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    assert out.strip() == "2 []"
    out = subprocess.run([sys.executable, "-m", "vacfix", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and re.search(r"candidates.*plan.*report", out.stdout, re.S)


def test_version_and_no_command(capsys):
    assert main(["--version"]) == 0
    assert "vacfix 0.1.0" in capsys.readouterr().out
    assert main([]) == 2
