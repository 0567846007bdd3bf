"""A plan's output folder: every file one run writes, and the atomic, ownership-checked save.

``vacfix plan``, ``vacfix demo`` and ``vacfix batch`` all write a plan this way; everything but
plan.json and stages.npz is drawn from the plan.json just written, as ``vacfix report`` draws it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from vacfix.results import Plan

Progress = Callable[[str], None]


def write_table1(folder: Path, pf: object) -> None:
    """table1.csv, table1.md and table1.tex (the point model's forces: the paper's Table I)."""
    from vacfix.report.data import table1_data
    from vacfix.report.tables import table1_csv, table1_latex, table1_markdown

    ids, rows, blocks = table1_data(pf)  # type: ignore[arg-type]
    press, f_max = float(pf.config.press_n), float(pf.cup.f_max_n)  # type: ignore[attr-defined]
    (folder / "table1.csv").write_text(table1_csv(ids, rows, blocks), encoding="utf-8")
    (folder / "table1.md").write_text(table1_markdown(ids, rows, blocks, press, f_max), encoding="utf-8")
    (folder / "table1.tex").write_text(table1_latex(ids, rows, blocks, press), encoding="utf-8")


def write_plan_folder(folder: Path, plan: Plan, report: bool = True, progress: Progress | None = None) -> list[str]:
    """plan.json and stages.npz, Table I, stages.ply and (with ``report``) the figures, the cell sheet
    and report.html into an (empty, temporary) folder. Returns the names written, for people."""
    from vacfix.io.plan_file import read_plan, write_plan_files
    from vacfix.io.stages import write_stage_ply

    say = progress or (lambda _m: None)
    say("writing plan.json and Table I")
    write_plan_files(folder, plan)
    pf = read_plan(folder / "plan.json")
    write_table1(folder, pf)
    write_stage_ply(folder / "stages.ply", plan.record)
    written = ["plan.json", pf.record_file, "table1.csv/.md/.tex", "stages.ply"]
    if report:
        from vacfix.report import write_report_files

        say("drawing the figures, the cell sheet and report.html")
        write_report_files(pf, folder, np.asarray(plan.part.mesh.vertices), np.asarray(plan.part.mesh.faces))
        written += ["figures", "cell_sheet.pdf", "report.html"]
    return written


def save_plan(out: str | Path, plan: Plan, *, force: bool = False, report: bool = True, inputs: Iterable[str | Path] = (),
              progress: Progress | None = None) -> list[str]:
    """Write a plan's folder atomically at ``out`` (see :mod:`vacfix.io.outdir`: never over someone else's files).

    Raises:
        OutputError: the folder holds files vacfix did not write, is an input's folder, or cannot be written.
    """
    from vacfix.io.outdir import OutputDir

    with OutputDir(out, force=force, inputs=inputs) as target, target.stage() as tmp:
        return write_plan_folder(tmp, plan, report, progress)
