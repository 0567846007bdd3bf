"""The page's HTML pieces: a table with cell classes, and presses and bounds in words."""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from typing import Any

from vacfix.results import ScrewVerdict, fmt_press


def html_table(header: Sequence[str], rows: Sequence[Sequence[str]], classes: Sequence[Sequence[str]] | None = None, tid: str = "") -> str:
    """An HTML table of escaped text; classes gives each cell's class ('' for none), tid the table's id."""
    out = [f"<table{f' id={chr(34)}{tid}{chr(34)}' if tid else ''}><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
           + "</tr></thead><tbody>"]
    for k, r in enumerate(rows):
        cls = classes[k] if classes else [""] * len(r)
        out.append("<tr>" + "".join(f'<td class="{c}">{html.escape(v)}</td>' if c else f"<td>{html.escape(v)}</td>" for v, c in zip(r, cls))
                   + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def press_text(v: float, digits: int = 2) -> str:
    """A press in N as the plan prints it (``fmt_press``), or with other digits; 'never' when infinite."""
    return fmt_press(v) if digits == 2 else ("never" if not math.isfinite(v) else f"{v:.{digits}f}")


def bound_text(v: float) -> str:
    """A bound: '∞' when there is none."""
    return "∞" if not math.isfinite(v) else f"{v:.2f}"


def screw_list(verdicts: Sequence[ScrewVerdict]) -> str:
    """The verdicts' screw ids, comma-separated."""
    return ", ".join(v.screw.id for v in verdicts)


def none_inf(v: Any) -> float:
    """A number read from JSON, None meaning infinite."""
    return math.inf if v is None else float(v)
