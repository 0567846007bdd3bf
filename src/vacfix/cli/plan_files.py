"""A plan's folder as the commands on a plan see it: plan.json found and read, its files copied, Table I written.

``vacfix report``, ``simulate`` and ``export-mjcf`` start from a plan.json; ``vacfix
plan`` writes Table I beside it. The helpers here are shared by
:mod:`vacfix.cli.commands`, :mod:`vacfix.cli.planning` and :mod:`vacfix.cli.simulate`,
so none of those imports another for them. Heavy modules are imported inside the
functions, after the cheap checks.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

from vacfix.cli.console import Console
from vacfix.cli.flags import UsageError
from vacfix.errors import PlanFileError
from vacfix.inputs.files import check_regular
from vacfix.inputs.safeyaml import did_you_mean
from vacfix.io.outdir import MARKER, TMP_TAG, check_interrupted


def plan_file_of(arg: str) -> Path:
    """plan.json from a file or folder argument (a regular file of at most 256 MB)."""
    p = Path(arg)
    if p.is_dir():
        p = p / "plan.json"
        if not p.exists():
            raise PlanFileError(f"'{arg}' holds no plan.json: run `vacfix plan` first, or give the plan.json's path")
    return check_regular(p, "plan file", "PLAN", PlanFileError, limit=256 << 20,
                         missing=f"plan file '{p}' not found: run `vacfix plan` first, or check the path")


def read_plan(args: argparse.Namespace) -> tuple[Path, Any]:
    """The plan file and the typed, checked plan (PlanFileError names the damaged field)."""
    plan_file = plan_file_of(args.plan)
    if getattr(args, "mesh", None):
        check_regular(args.mesh, "mesh file", "--mesh", PlanFileError)
    from vacfix.io.plan_file import read_plan as read  # imports the planner: after the cheap checks

    pf = read(plan_file)
    pf.load_record()  # stages.npz checked too (present, the plan's, the right lengths) before any work
    return plan_file, pf


def plan_mesh(pf: Any, args: argparse.Namespace) -> Any:
    """The plan's mesh as (vertices, faces): ``--mesh`` if given, else the file plan.json names."""
    from vacfix.report import load_plan_mesh

    check_interrupted()
    return load_plan_mesh(pf, args.mesh)


def copy_plan(pf: Any, folder: Path) -> None:
    """plan.json and its stage record, into a new output folder."""
    shutil.copy2(pf.path, folder / "plan.json")
    shutil.copy2(pf.path.parent / pf.record_file, folder / pf.record_file)


def plan_inputs(args: argparse.Namespace, plan_file: Path, pf: Any) -> list[Path]:
    """The files a command on a plan reads: no output folder may hold them."""
    paths = [plan_file, plan_file.parent / pf.record_file]
    for p in (args.mesh, pf.mesh.source):
        if isinstance(p, str) and p:
            paths.append(Path(p))
    return paths


def target_of(args: argparse.Namespace, plan_file: Path) -> tuple[Path, bool]:
    """The output folder and whether it is the plan's own (then files are added, nothing replaced)."""
    if not args.out:
        return plan_file.parent, True
    out = Path(args.out)
    return out, os.path.realpath(out) == os.path.realpath(plan_file.parent)


def sim_data(folder: Path, con: Console) -> Any:
    """sim.json of an earlier ``vacfix simulate`` in ``folder``, or None (unreadable: a warning, then None)."""
    path = folder / "sim.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        con.warn(f"ignored '{path}' ({exc}): report.html is drawn without the MuJoCo check")
        return None


def write_table1(folder: Path, pf: Any) -> None:
    """table1.csv, table1.md and table1.tex (the point model's forces, the paper's Table I)."""
    from vacfix.report.data import table1_data
    from vacfix.report.tables import table1_csv, table1_latex, table1_markdown

    ids, rows, blocks = table1_data(pf)
    press, f_max = float(pf.config.press_n), float(pf.cup.f_max_n)
    (folder / "table1.csv").write_text(table1_csv(ids, rows, blocks), encoding="utf-8")
    (folder / "table1.md").write_text(table1_markdown(ids, rows, blocks, press, f_max), encoding="utf-8")
    (folder / "table1.tex").write_text(table1_latex(ids, rows, blocks, press), encoding="utf-8")


def screw_of(pf: Any, wanted: str | None) -> Any:
    """The plan's screw with id ``wanted`` (None: none asked for); a typo names the nearest id."""
    if wanted is None:
        return None
    for s in pf.screws:
        if str(s.id) == wanted:
            return s
    ids = [str(s.id) for s in pf.screws]
    raise UsageError(f"--screw {wanted!r} is not a screw of this plan{did_you_mean(wanted, ids)}: its screws are "
                     f"{', '.join(ids[:12])}{' ...' if len(ids) > 12 else ''}")


def configuration_n(pf: Any, n: int | None) -> int | None:
    """--n checked against the plan's configurations."""
    have = sorted(int(k) for k, v in pf.configurations.items() if v is not None)
    if n is not None and n not in have:
        raise UsageError(f"--n {n}: this plan has no {n}-module configuration; it has "
                         f"{', '.join(map(str, have)) or 'none'}: pass one of those, or leave --n out")
    return n


def write_beside(folder: Path, name: str, write: Any, names: list[str]) -> Any:
    """Write files into a temporary folder beside them, then rename each into place."""
    for p in folder.glob(f".{name}{TMP_TAG}*"):  # left by a killed run
        if (p / MARKER).is_file():
            shutil.rmtree(p, ignore_errors=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}{TMP_TAG}", dir=folder))
    try:
        (tmp / MARKER).write_text("temporary folder of vacfix export-mjcf\n", encoding="utf-8")
        result = write(tmp)
        check_interrupted()
        for n in reversed(names):  # the mesh first, so the scene never names a missing mesh
            os.replace(tmp / n, folder / n)
        return result
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def safe_name(text: str) -> str:
    """A file-name-safe form of a screw id."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text)[:60] or "_"
