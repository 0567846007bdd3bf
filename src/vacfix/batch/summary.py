"""One row per part: summary.csv (the csv module) and index.html (every user text escaped).

A planned or skipped part's row is read from its folder, plan.json through the typed reader
(:func:`vacfix.io.plan_file.read_plan`) and part.json, so a row says what the folder holds; a
failed part's row comes from its outcome (exit code and message).
"""

from __future__ import annotations

import csv
import datetime as _dt
import html
import io
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

from vacfix.batch.fingerprint import read_part_file
from vacfix.errors import VacfixError

COLUMNS = ("part", "folder", "status", "exit_code", "modules", "verdict", "worst_screw", "worst_press_n", "robustness",
           "proven", "time_s", "peak_rss_mb", "message", "report")
"""summary.csv's columns, in order."""


@dataclass(frozen=True)
class PartRow:
    """One part in the summary."""

    part: str
    """The part's name."""
    folder: str
    """Its folder in the batch folder."""
    status: str
    """planned (this run), skipped (unchanged since an earlier run), failed, or not run (the batch was stopped)."""
    exit_code: int | None
    """As ``vacfix plan`` would exit: 0 holds every screw, 1 fails some, 2 bad input, 3 unexpected error."""
    modules: int | None = None
    """Balloon hands in the plan."""
    verdict: str = ""
    """'holds', 'fails k of S screws', 'no configuration', or 'error'."""
    worst_screw: str = ""
    """The judge's worst screw (its id)."""
    worst_press_n: float | None = None
    """Press at which the worst screw first gives way (N; inf: never)."""
    robustness: str = ""
    """The robust (worst-case) verdict, where the plan has one."""
    proven: bool | None = None
    """Every search ran to proof (else a time limit stopped it; the plan says the gap)."""
    time_s: float | None = None
    """Planning time of the part on its worker (s)."""
    peak_rss_mb: float | None = None
    """Peak resident memory of the worker process while it planned the part (MB)."""
    message: str = ""
    """Why it failed (the file and the fix), or the plan's headline."""
    report: str = ""
    """The part's report.html (or plan.json without a report), relative to the batch folder."""

    @property
    def ok(self) -> bool:
        return self.status in ("planned", "skipped") and self.exit_code == 0


def _robustness(pf: Any) -> str:
    """The plan's robust verdict, where plan.json carries one (part 13's robust plans)."""
    robust = getattr(pf, "robust", None)
    if robust is None:
        return ""
    holds = getattr(robust, "holds_all", None)
    worst = getattr(robust, "worst_threshold", None)
    if holds is None:
        return str(robust)[:80]
    text = "holds worst case" if holds else "fails worst case"
    return text + (f" ({worst:.2f} N)" if isinstance(worst, float) and math.isfinite(worst) else "")


def row_from_folder(batch: Path, name: str, folder: str, status: str, message: str = "") -> PartRow:
    """A planned or skipped part's row, read from its folder.

    Raises:
        PlanFileError: plan.json or part.json is missing or damaged.
    """
    from vacfix.io.plan_file import read_plan

    where = batch / folder
    pf = read_plan(where / "plan.json")
    rec = read_part_file(where)
    chosen = pf.chosen
    verdict, worst, press = "no configuration", "", None
    if chosen is not None:
        failing = len(chosen.failing)
        verdict = "holds" if pf.holds_all else f"fails {failing} of {len(chosen.verdicts)} screws"
        v = min(chosen.verdicts, key=lambda v: v.threshold)
        worst, press = str(v.screw.id), float(v.threshold)
    message = message or rec.message
    report = f"{folder}/report.html" if (where / "report.html").is_file() else f"{folder}/plan.json"
    return PartRow(part=name, folder=folder, status=status, exit_code=rec.exit_code, modules=pf.chosen_n, verdict=verdict,
                   worst_screw=worst, worst_press_n=press, robustness=_robustness(pf), proven=pf.proven, time_s=rec.time_s,
                   peak_rss_mb=rec.peak_rss_mb, message=message, report=report)


def try_row_from_folder(batch: Path, name: str, folder: str, status: str) -> PartRow | None:
    """row_from_folder, or None if the folder is not a complete batch part."""
    try:
        return row_from_folder(batch, name, folder, status)
    except (VacfixError, OSError):
        return None


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.4g}" if abs(value) < 1e4 else f"{value:.1f}"
    return str(value)


def summary_csv(rows: list[PartRow]) -> str:
    """summary.csv's text: a header and one row per part."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        d = asdict(r)
        w.writerow([_cell(d[c]) for c in COLUMNS])
    return buf.getvalue()


def counts(rows: list[PartRow]) -> dict[str, int]:
    """Parts per status, and how many plans hold every screw."""
    out = {"parts": len(rows), "planned": 0, "skipped": 0, "failed": 0, "not run": 0}
    for r in rows:
        out[r.status] = out.get(r.status, 0) + 1
    out["hold"] = sum(1 for r in rows if r.ok)
    return out


_CSS = """
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;width:100%}th,td{border-bottom:1px solid #ddd;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#f4f4f4;position:sticky;top:0}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.failed td{background:#fdecea}tr.fails td.v{color:#b3261e}tr.holds td.v{color:#1b6e20}tr.notrun td{color:#888}
.msg{max-width:40em;font-size:12px;color:#555}
"""


def index_html(rows: list[PartRow], *, title: str, catalog: str, created: str | None = None) -> str:
    """index.html: the counts and one row per part, each linking to its report (self-contained, no scripts)."""
    e = html.escape
    c = counts(rows)
    created = created or _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    head = ["part", "status", "modules", "verdict", "worst screw", "at (N)", "robustness", "proven", "time (s)", "memory (MB)",
            "message", "report"]
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">', f"<title>{e(title)}</title>",
           f"<style>{_CSS}</style></head><body>", f"<h1>{e(title)}</h1>",
           f"<p>catalogue <code>{e(catalog)}</code> &middot; {c['parts']} parts: {c['planned']} planned, {c['skipped']} "
           f"unchanged, {c['failed']} failed, {c['not run']} not run &middot; {c['hold']} hold every screw &middot; {e(created)}</p>",
           "<table><thead><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr></thead><tbody>"]
    for r in rows:
        kind = "failed" if r.status == "failed" else "notrun" if r.status == "not run" else "holds" if r.ok else "fails"
        link = f'<a href="{e(quote(r.report), quote=True)}">{e(Path(r.report).name)}</a>' if r.report else ""
        cells = [e(r.part), e(r.status + (f" ({r.exit_code})" if r.status == "failed" else "")), e(_cell(r.modules)),
                 e(r.verdict), e(r.worst_screw), e(_cell(r.worst_press_n)), e(r.robustness), e(_cell(r.proven)),
                 e(_cell(r.time_s)), e(_cell(r.peak_rss_mb)), e(r.message), link]
        classes = ["", "", "num", "v", "", "num", "", "", "num", "num", "msg", ""]
        out.append(f'<tr class="{kind}">' + "".join(f'<td class="{k}">{v}</td>' if k else f"<td>{v}</td>"
                                                  for k, v in zip(classes, cells)) + "</tr>")
    out += ["</tbody></table>", "</body></html>", ""]
    return "\n".join(out)


def result_text(rows: list[PartRow], out: Path | str, elapsed_s: float, workers: int) -> str:
    """The one-screen summary of a batch: counts, the parts that failed or do not hold, the files written."""
    c = counts(rows)
    lines = [f"{c['parts']} parts: {c['planned']} planned, {c['skipped']} unchanged (skipped), {c['failed']} failed"
             + (f", {c['not run']} not run" if c["not run"] else "") + f"; {c['hold']} hold every screw "
             f"({elapsed_s:.1f} s on {workers} worker{'s' if workers != 1 else ''})"]
    for r in rows:
        if r.status == "failed":
            lines.append(f"  {r.part}: failed (exit {r.exit_code}): {r.message}")
    not_holding = [r for r in rows if r.status in ("planned", "skipped") and not r.ok]
    if not_holding:
        lines.append("  do not hold every screw: " + ", ".join(f"{r.part} ({r.verdict})" for r in not_holding[:12])
                     + (" ..." if len(not_holding) > 12 else ""))
    lines.append(f"wrote {Path(out) / 'summary.csv'} and {Path(out) / 'index.html'}")
    return "\n".join(lines)
