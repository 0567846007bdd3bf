"""The report package on the bundled example: how long the figures, cell sheet and report.html take, and how big they are.

    python benchmarks/report_cases.py              # every case; prints a Markdown table
    python benchmarks/report_cases.py --json out.json

Each case plans the example once (not timed), writes plan.json + stages.npz, and
then times ``write_report_files`` in a fresh subprocess, as ``vacfix report`` would
run it:

- ``cold``: the first call in the process, after ``read_plan`` and ``load_plan_mesh``
  but before anything of the report package is imported (its imports count);
- ``warm``: a second call in the same process (every import and font cache in place).

The cold call is timed with the bytecode cache in place, as after ``pip install``
(which compiles every module): a priming child writes it first, into a private
``PYTHONPYCACHEPREFIX``. The column "cold, no .pyc" repeats it with
``PYTHONDONTWRITEBYTECODE`` set and an empty cache prefix: every import compiled
from source (the worst case, an install without bytecode).

Wall and CPU seconds are both given (CPU includes the worker thread that encodes
PNGs and compresses plotly.js, and the forked child that draws the force figures
and Table I when a second core is free): the machine may be shared, and then wall time
says more about the neighbours than about vacfix. The targets: write_report_files
within 3 s, report.html under 3 MB.

For ``benchmarks/run.py``: ``CASES`` maps each case's name to its function, and
``table(results)`` formats what they return.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
TARGET_S = 3.0
TARGET_HTML_MB = 3.0
CUP = {"name": "sgb10", "radius_mm": 8.7, "f_max_n": 5.7, "stiffness_normal_n_mm": 30, "stiffness_tangential_n_mm": 15}


def _plan_example(folder: Path, profile: str) -> None:
    import vacfix
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.inputs.cups import CupModel
    from vacfix.io.plan_file import write_plan_files
    from vacfix.pipeline import plan

    p = plan(CASING_MESH, CASING_SCREWS, mass_kg=CASING_MASS_KG, cup=CupModel(**CUP), config=vacfix.Config(time_limit_s=4, profile=profile))
    write_plan_files(folder, p)


def _cpu() -> float:
    """CPU seconds of this process and of its children it has reaped (the report's forked child)."""
    t = os.times()
    return time.process_time() + t.children_user + t.children_system


def _child(plan_dir: str, out_dir: str, with_mesh: bool) -> dict[str, Any]:
    """Runs in the subprocess: the timed calls."""
    t0 = time.perf_counter()
    from vacfix.io.plan_file import read_plan

    pf = read_plan(plan_dir)
    t1, c1 = time.perf_counter(), _cpu()
    from vacfix.report import load_plan_mesh, write_report_files

    vertices, faces = load_plan_mesh(pf) if with_mesh else (None, None)
    t2, c2 = time.perf_counter(), _cpu()
    out = Path(out_dir)
    cold = out / "cold"
    warm = out / "warm"
    cold.mkdir()
    warm.mkdir()
    paths = write_report_files(pf, cold, vertices, faces)
    t3, c3 = time.perf_counter(), _cpu()
    write_report_files(pf, warm, vertices, faces)
    t4, c4 = time.perf_counter(), _cpu()
    page = (cold / "report.html").read_text(encoding="utf-8")
    parts = {k: len(m.group(1)) for k in ("plotly-js", "scene-data", "scene-spec")
             if (m := re.search(rf'id="{k}">(.*?)</script>', page, re.S))}
    parts["images"] = sum(len(x) for x in re.findall(r"data:image/png;base64,([^'\"]*)", page))
    parts["text"] = len(page.encode("utf-8")) - sum(parts.values())
    return {
        "read_plan_s": round(t1 - t0, 3), "load_mesh_s": round(t2 - t1, 3), "load_mesh_cpu_s": round(c2 - c1, 3),
        "cold_wall_s": round(t3 - t2, 3), "cold_cpu_s": round(c3 - c2, 3),
        "warm_wall_s": round(t4 - t3, 3), "warm_cpu_s": round(c4 - c3, 3),
        "files": {p.name: p.stat().st_size for p in paths}, "html_parts": parts,
        "identical": all((warm / p.name).read_bytes() == p.read_bytes() for p in paths),
        "bytecode_cache": not os.environ.get("PYTHONDONTWRITEBYTECODE"),
    }


def _run_child(plan_dir: Path, out_dir: Path, with_mesh: bool, env: dict[str, str]) -> dict[str, Any]:
    """One fresh interpreter: read the plan, then write the report twice (cold, warm)."""
    out_dir.mkdir(exist_ok=True)
    code = f"import json, sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); import report_cases as r; " \
           f"print(json.dumps(r._child({str(plan_dir)!r}, {str(out_dir)!r}, {with_mesh!r})))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    row: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return row


def _measure(profile: str, with_mesh: bool) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="vacfix-report-bench-") as tmp:
        plan_dir = Path(tmp) / "plan"
        out_dir = Path(tmp) / "out"
        plan_dir.mkdir()
        out_dir.mkdir()
        t = time.perf_counter()
        _plan_example(plan_dir, profile)
        plan_s = time.perf_counter() - t
        cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        _run_child(plan_dir, Path(tmp) / "prime", with_mesh, cached)  # writes the bytecode, as pip install does
        row = _run_child(plan_dir, out_dir, with_mesh, cached)
        source = _run_child(plan_dir, Path(tmp) / "source", with_mesh, {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPYCACHEPREFIX": str(Path(tmp) / "empty")})
        row["source_cold_wall_s"] = source["cold_wall_s"]
        row.update(profile=profile, mesh=with_mesh, plan_s=round(plan_s, 2), load=os.getloadavg()[0], cpus=os.cpu_count())
        return row


def case_report_default() -> dict[str, Any]:
    """The example, default profile (the compliance judge), with its mesh."""
    return _measure("default", True)


def case_report_paper() -> dict[str, Any]:
    """The example, paper profile (the point model as the judge), with its mesh."""
    return _measure("paper", True)


def case_report_no_mesh() -> dict[str, Any]:
    """The example without its mesh (footprint from the step-1 rays, no mesh in the 3D view)."""
    return _measure("default", False)


CASES: dict[str, Callable[[], dict[str, Any]]] = {
    "report, default profile": case_report_default,
    "report, paper profile": case_report_paper,
    "report, no mesh": case_report_no_mesh,
}


def table(results: dict[str, dict[str, Any]]) -> str:
    """Markdown: per case the times (cold and warm, wall and CPU), report.html's size and its parts."""
    head = ("| case | cold wall s | cold CPU s | cold, no .pyc, wall s | warm wall s | warm CPU s | report.html MB | plotly.js | "
            "3D data | images | same bytes twice | load avg |")
    lines = [head, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"]
    for name, r in results.items():
        f = r["files"]
        p = r["html_parts"]
        mb = f["report.html"] / 2**20
        lines.append(f"| {name} | {r['cold_wall_s']:.2f} | {r['cold_cpu_s']:.2f} | {r.get('source_cold_wall_s', float('nan')):.2f} | {r['warm_wall_s']:.2f} | {r['warm_cpu_s']:.2f} | "
                     f"{mb:.2f}{'' if mb < TARGET_HTML_MB else ' (over)'} | {p.get('plotly-js', 0) / 1e6:.2f} MB | "
                     f"{p.get('scene-data', 0) / 1e3:.0f} kB | {p.get('images', 0) / 1e3:.0f} kB | {'yes' if r['identical'] else 'NO'} | "
                     f"{r['load']:.1f} on {r['cpus']} |")
    any_row = next(iter(results.values()), None)
    if any_row is not None:
        lines += ["", f"Targets: write_report_files <= {TARGET_S:g} s, report.html < {TARGET_HTML_MB:g} MB. "
                  "Cold: a fresh interpreter with the bytecode cache in place, as after pip install. "
                  "Files of the first case: " + ", ".join(f"{k} {v / 1e3:.0f} kB" for k, v in any_row["files"].items()) + "."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the measurements as JSON here")
    ap.add_argument("--case", choices=list(CASES), action="append", help="run only these cases")
    args = ap.parse_args(argv)
    results = {name: fn() for name, fn in CASES.items() if not args.case or name in args.case}
    print(table(results))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
