"""Table I (the pull/push forces per screw and balloon) as CSV, Markdown and LaTeX.

The writers take plain data, so plan.json's writer, the report and tests all
call the same code:

- ``ids``: the screw ids, in order;
- ``rows``: per screw, the forces (N) of every block's balloons side by side
  (None where a block has no configuration);
- ``blocks``: the module count of each block (e.g. ``[2, 3]``);
- ``press_n`` and ``f_max_n`` for the captions.

Screw ids are user text: CSV goes through the :mod:`csv` module (a comma,
quote or line break in an id is quoted, not a new column or row), Markdown
escapes ``|`` and line breaks, and LaTeX escapes its ten special characters.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

Row = Sequence[float | None]

_TEX = {
    "\\": r"\textbackslash{}",
    "{": r"\{",
    "}": r"\}",
    "$": r"\$",
    "&": r"\&",
    "#": r"\#",
    "^": r"\textasciicircum{}",
    "_": r"\_",
    "%": r"\%",
    "~": r"\textasciitilde{}",
}


def tex_escape(text: str) -> str:
    """Text safe inside a LaTeX table cell (line breaks become spaces)."""
    return "".join(_TEX.get(ch, ch) for ch in " ".join(str(text).splitlines()))


def markdown_escape(text: str) -> str:
    """Text safe inside a Markdown table cell."""
    return " ".join(str(text).splitlines()).replace("\\", "\\\\").replace("|", "\\|")


def _fmt(v: float | None) -> str:
    return "" if v is None else f"{v:.2f}"


def _check(ids: Sequence[str], rows: Sequence[Row], blocks: Sequence[int]) -> None:
    if len(ids) != len(rows):
        raise ValueError(f"Table I: {len(ids)} screw ids but {len(rows)} rows")
    width = sum(blocks)
    for i, r in zip(ids, rows):
        if len(r) != width:
            raise ValueError(f"Table I: screw {i!r} has {len(r)} forces, blocks {list(blocks)} need {width}")


def table1_csv(ids: Sequence[str], rows: Sequence[Row], blocks: Sequence[int]) -> str:
    """Table I as CSV: a header ``screw,2P_balloon1_N,...`` and one row per screw."""
    _check(ids, rows, blocks)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["screw"] + [f"{n}P_balloon{j + 1}_N" for n in blocks for j in range(n)])
    for i, r in zip(ids, rows):
        w.writerow([str(i)] + [_fmt(v) for v in r])
    return buf.getvalue()


def table1_markdown(ids: Sequence[str], rows: Sequence[Row], blocks: Sequence[int], press_n: float, f_max_n: float) -> str:
    """Table I as a Markdown table with a note on the press and the suction limit."""
    _check(ids, rows, blocks)
    head = ["Screw"] + [f"{n}P B{j + 1} [N]" for n in blocks for j in range(n)]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    lines += ["| " + " | ".join([markdown_escape(i)] + [_fmt(v) for v in r]) + " |" for i, r in zip(ids, rows)]
    note = f"\nForces per balloon at the required press of {press_n:g} N (negative = suction; limit -{f_max_n:g} N).\n"
    return "\n".join(lines) + "\n" + note


def table1_latex(ids: Sequence[str], rows: Sequence[Row], blocks: Sequence[int], press_n: float) -> str:
    """Table I as a LaTeX ``table`` (booktabs, multirow), laid out as the paper's."""
    _check(ids, rows, blocks)
    cols = "c|" + "|".join("r" * n for n in blocks)
    groups = " & ".join(
        f"\\multicolumn{{{n}}}{{c{'|' if k < len(blocks) - 1 else ''}}}{{\\textbf{{{n}P Configuration}} [N]}}"
        for k, n in enumerate(blocks)
    )
    rules, start = [], 2
    for n in blocks:
        rules.append(f"\\cmidrule(lr){{{start}-{start + n - 1}}}")
        start += n
    sub = " & ".join(f"Balloon~{j + 1}" for n in blocks for j in range(n))
    body = "\n".join(f"    {tex_escape(i)} & " + " & ".join(_fmt(v) for v in r) + r" \\" for i, r in zip(ids, rows))
    return (
        "\\begin{table}[htbp]\n  \\centering\n"
        f"  \\caption{{Pull/push forces for each screw at {press_n:g}\\,N press (negative = suction)}}\n"
        "  \\label{tab:pull_push_forces}\n"
        f"  \\begin{{tabular}}{{{cols}}}\n    \\toprule\n"
        f"    \\multirow{{2}}{{*}}{{Screw}} & {groups} \\\\\n    {''.join(rules)}\n"
        f"      & {sub} \\\\\n    \\midrule\n{body}\n    \\bottomrule\n  \\end{{tabular}}\n\\end{{table}}\n"
    )


__all__ = ["markdown_escape", "table1_csv", "table1_latex", "table1_markdown", "tex_escape"]
