"""What ``vacfix batch`` gets from more workers: parts per minute on 1 and 2 local workers, in one run.

    python benchmarks/batch_cases.py             # 10 parts, 1 then 2 workers; prints a Markdown table
    python benchmarks/batch_cases.py --quick     # 5 parts
    python benchmarks/batch_cases.py --json out.json

The catalogue: the bundled example casing and the four smallest shared meshes (enclosure,
featuretype, mouse, minipc), each listed twice under two names (10 parts), planned without the
report. Each part's search stops at a node budget with no time limit (``time_limit_s=0``,
``search_budget``), so a part does the same work on one worker as on two; a time limit would let
a loaded worker do less and flatter the slower setting.

For each worker count a new embedded LocalCluster plans the catalogue into a new folder:
``wall`` includes starting the cluster and the workers' first imports; ``throughput`` is parts
per minute from the first submission to the last result (the figure that scales); then a rerun
of the same catalogue, which skips every part (the hash check), gives the cost of a skipped part.
Memory: the peak resident memory of the worker process while it planned each part (part.json).
Compare rows within one run: this machine is shared and its speed varies.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
SHARED = ("enclosure", "featuretype", "mouse", "minipc")
BUDGET = 200_000
"""Node tuples per n-module search (the same work on any machine and any load)."""


def catalogue(folder: Path, copies: int) -> Path:
    """casing + the four small shared meshes, ``copies`` times each (distinct names)."""
    import yaml

    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS

    cases = {c["name"]: c for c in yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"]}
    base: list[dict[str, Any]] = [{"name": "casing", "mesh": str(CASING_MESH), "screws": str(CASING_SCREWS),
                                   "mass_kg": CASING_MASS_KG}]
    for n in SHARED:
        c = cases[n]
        base.append({"name": n, "mesh": str(MESHES / c["file"]), "screws": str(MESHES / c["screws"]), "units": c["units"],
                     "up": c["up"], "mass_kg": c["mass_kg"]})
    rows = [{**r, "name": f"{r['name']}-{k}"} for k in range(copies) for r in base]
    path = folder / "catalog.yaml"
    path.write_text(json.dumps({"parts": rows}, indent=1))
    return path


def measure(catalog: Path, out: Path, workers: int) -> dict[str, Any]:
    from vacfix.batch import run_batch
    from vacfix.config import Config

    cfg = Config().replace(time_limit_s=0.0, search_budget=BUDGET)
    t0 = time.perf_counter()
    first = run_batch(catalog, out, config=cfg, report=False, workers=workers)
    wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    again = run_batch(catalog, out, config=cfg, report=False, workers=workers)
    rerun_wall = time.perf_counter() - t0
    c = first.counts
    if c["failed"] or c["planned"] != len(first.rows):
        raise SystemExit(f"{workers} worker(s): not every part planned: {c}")
    outs = [o for o in first.outcomes if o.status == "planned"]
    return {
        "workers": workers,
        "parts": len(first.rows),
        "wall_s": wall,
        "elapsed_s": first.elapsed_s,
        "parts_per_min": 60.0 * len(first.rows) / first.elapsed_s,
        "part_s_median": statistics.median(o.time_s for o in outs),
        "part_s_max": max(o.time_s for o in outs),
        "peak_rss_mb_median": statistics.median(o.peak_rss_mb for o in outs),
        "peak_rss_mb_max": max(o.peak_rss_mb for o in outs),
        "rss_start_mb_median": statistics.median(o.start_rss_mb for o in outs),
        "skipped": again.counts["skipped"],
        "rerun_wall_s": rerun_wall,
        "rerun_parts_per_min": 60.0 * len(again.rows) / again.elapsed_s,
        "processes": len({o.worker for o in outs}),
    }


def table(results: list[dict[str, Any]]) -> str:
    lines = ["| workers | parts | wall (s, incl. cluster start) | planning (s) | parts/min | part time median / max (s) "
             "| worker peak RSS per part median / max (MB) | rerun: skipped, parts/min |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        lines.append(f"| {r['workers']} | {r['parts']} | {r['wall_s']:.1f} | {r['elapsed_s']:.1f} | {r['parts_per_min']:.1f} "
                     f"| {r['part_s_median']:.2f} / {r['part_s_max']:.2f} | {r['peak_rss_mb_median']:.0f} / "
                     f"{r['peak_rss_mb_max']:.0f} | {r['skipped']}, {r['rerun_parts_per_min']:.0f} |")
    if len(results) >= 2:
        ratio = results[1]["parts_per_min"] / results[0]["parts_per_min"]
        lines.append("")
        lines.append(f"2 workers / 1 worker: {ratio:.2f}x the parts per minute ({os.cpu_count()} cores; "
                     f"search budget {BUDGET:,} node tuples, no time limit)")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 parts instead of 10")
    ap.add_argument("--workers", default="1,2", help="worker counts, in order [1,2]")
    ap.add_argument("--json", type=Path, help="also write the rows here")
    args = ap.parse_args()
    results = []
    with tempfile.TemporaryDirectory(prefix="vacfix-batch-bench-") as tmp:
        catalog = catalogue(Path(tmp), 1 if args.quick else 2)
        for w in (int(x) for x in args.workers.split(",")):
            results.append(measure(catalog, Path(tmp) / f"out-{w}", w))
            sys.stderr.write(f"{w} worker(s): {results[-1]['parts_per_min']:.1f} parts/min\n")
    sys.stdout.write(table(results) + "\n")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
