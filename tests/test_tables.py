"""Table I writers: user text in screw ids never breaks a CSV row, a Markdown cell or LaTeX."""

from __future__ import annotations

import csv
import io

import pytest

from vacfix.report.tables import markdown_escape, table1_csv, table1_latex, table1_markdown, tex_escape

IDS = ["0", "a,b", 'say "hi"', "line\nbreak", "50%_off & #1 {x} ~^$\\"]
ROWS = [[1.0, -2.0, 3.0, None, 0.5] for _ in IDS]
BLOCKS = [2, 3]


def test_csv_round_trips_every_id():
    text = table1_csv(IDS, ROWS, BLOCKS)
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["screw", "2P_balloon1_N", "2P_balloon2_N", "3P_balloon1_N", "3P_balloon2_N", "3P_balloon3_N"]
    assert [r[0] for r in rows[1:]] == IDS
    assert all(len(r) == 6 for r in rows)
    assert rows[1][1:] == ["1.00", "-2.00", "3.00", "", "0.50"]


def test_plain_ids_give_the_same_bytes_as_before():
    text = table1_csv(["0", "1"], [[1.0, 2.0], [3.0, None]], [2])
    assert text == "screw,2P_balloon1_N,2P_balloon2_N\n0,1.00,2.00\n1,3.00,\n"


def test_markdown_cells_stay_cells():
    text = table1_markdown(IDS, ROWS, BLOCKS, 18.0, 5.7)
    body = [ln for ln in text.splitlines() if ln.startswith("| ") and not ln.startswith("| Screw")]
    assert len(body) == len(IDS)
    for line in body:
        cells = [c for c in line.replace("\\|", "").split("|")][1:-1]
        assert len(cells) == 6
    assert "limit -5.7 N" in text and markdown_escape("a|b") == "a\\|b"


def test_latex_escapes_the_specials():
    assert tex_escape("50%_off & #1 {x} ~^$\\") == (
        r"50\%\_off \& \#1 \{x\} \textasciitilde{}\textasciicircum{}\$\textbackslash{}")
    text = table1_latex(IDS, ROWS, BLOCKS, 18.0)
    body = text.split("\\midrule\n", 1)[1].split("\\bottomrule", 1)[0]
    for line in body.strip().splitlines():
        assert line.count("&") - line.count("\\&") == 5  # one cell per column, none from an id
    assert "line break" in text and "\\begin{tabular}{c|rr|rrr}" in text


def test_shape_mismatch_is_a_programming_error():
    with pytest.raises(ValueError):
        table1_csv(["a"], [[1.0]], [2])
