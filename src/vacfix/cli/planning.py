"""The work of ``vacfix plan`` and ``demo`` between reading the inputs and printing the summary.

The uncertainty set checked before any work (:func:`read_uncertainty`), the plan
and its robustness record (:func:`make_plans`), and every file of the plan's
folder (:func:`write_plan_outputs`). Heavy modules are imported inside the
functions.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from vacfix.cli.console import Console
from vacfix.cli.flags import UsageError
from vacfix.cli.part_inputs import Inputs
from vacfix.cli.plan_files import write_table1
from vacfix.cli.settings import uncertainty_from_args, uncertainty_given
from vacfix.errors import ConfigError


def read_uncertainty(args: argparse.Namespace, cfg: Any, inp: Inputs, con: Console) -> Any:
    """The uncertainty set of a plan, checked against the judge before any work (None: the plan is not assessed).

    The default set has its mu range widened to hold ``--mu``. With ``--robust``, ``--uncertainty`` or any uncertainty
    flag a bad set is an error naming the file or flag; without, a set the judge cannot take is a warning.
    """
    from vacfix.robust.plan import check_uncertainty, fit_mu_range
    from vacfix.robust.uncertainty import UncertaintySet

    if getattr(args, "robust", False) or uncertainty_given(args):
        uset = uncertainty_from_args(args, fit_mu_range(UncertaintySet(), cfg.mu))  # a file's or --mu-range's range replaces it
        if getattr(args, "uncertainty", None):
            inp.paths.append(Path(args.uncertainty))
        try:
            check_uncertainty(uset, inp.cup, cfg)
        except ConfigError as exc:
            where = f"uncertainty file '{args.uncertainty}'" if getattr(args, "uncertainty", None) else "the uncertainty set"
            raise UsageError(f"{where}: {exc}") from None
        return uset
    uset = fit_mu_range(UncertaintySet(), cfg.mu)
    try:
        check_uncertainty(uset, inp.cup, cfg)
    except ConfigError as exc:
        con.warn(f"the plan is not assessed over the default uncertainty set: {exc}")
        return None
    return uset


def make_plans(args: argparse.Namespace, part: Any, inp: Inputs, cfg: Any, access: Any, uset: Any, con: Console) -> tuple[Any, Any]:
    """The plan (by its worst case with ``--robust``) and its robustness record (None when not assessed)."""
    import dataclasses

    from vacfix.pipeline import plan as make_plan
    from vacfix.robust.plan import assess_plan, plan_robust, robustness_warnings

    if getattr(args, "robust", False):
        return plan_robust(part, inp.screws.screws, uncertainty=uset, config=cfg, cup=inp.cup, access=access, progress=con.progress)
    result = make_plan(part, inp.screws.screws, config=cfg, cup=inp.cup, access=access, progress=con.progress)
    if uset is None:
        return result, None
    rob = assess_plan(result, uset, progress=con.progress)
    result = dataclasses.replace(result, warnings=(*result.warnings, *robustness_warnings(rob.chosen, rob.messages)),
                                 timings={**result.timings, "robust": rob.time_s})
    return result, rob


def write_plan_outputs(folder: Path, result: Any, no_report: bool, con: Console, robustness: Any = None) -> list[str]:
    """plan.json (with its robustness section when given) and stages.npz, Table I, stages.ply and (unless no_report)
    the figures, cell sheet and report.html, all drawn from the plan.json just written, as ``vacfix report`` draws them."""
    import numpy as np

    from vacfix.io.plan_file import read_plan, write_plan_files
    from vacfix.io.stages import write_stage_ply

    con.progress("writing plan.json and Table I")
    write_plan_files(folder, result, robustness=robustness)
    pf = read_plan(folder / "plan.json")
    write_table1(folder, pf)
    write_stage_ply(folder / "stages.ply", result.record)
    written = ["plan.json", pf.record_file, "table1.csv/.md/.tex", "stages.ply"]
    if not no_report:
        from vacfix.report import write_report_files

        con.progress("drawing the figures, the cell sheet and report.html")
        write_report_files(pf, folder, np.asarray(result.part.mesh.vertices), np.asarray(result.part.mesh.faces))
        written += ["figures", "cell_sheet.pdf", "report.html"]
    return written
