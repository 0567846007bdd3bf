"""Write docs/robustness.md by running every row of the bad-input matrix.

    python scripts/robustness_doc.py
"""

from __future__ import annotations

import dataclasses
import shutil
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from robustness_matrix import HANG_TIMEOUT_S, ROWS, run_row  # noqa: E402


def main() -> int:
    lines = [
        "# Robustness: the bad-input matrix",
        "",
        f"{len(ROWS)} rows. Each is run by `tests/test_robustness.py`, which checks the exit code, the message, that there is",
        "no traceback, that a refused run writes nothing and leaves no temporary folder or lock, and that the user's files",
        "are still there; this page is written from what vacfix actually did by `python scripts/robustness_doc.py`.",
        "Exit codes: 0 plan holds, 1 plan fails some screw, 2 bad input, 3 unexpected error (traceback written to a",
        "file), 130/143 interrupted. Rows marked ⏱ used to hang or run out of memory; they run in a fresh process whose",
        f"{HANG_TIMEOUT_S:g} s timeout is the test's guard, and the time column is this run's wall time for that process",
        "(interpreter start-up included). Rows marked *pending* are strict expected failures: what they need is",
        "being built elsewhere, and the test fails as soon as they pass, so the mark cannot outlive the fix.",
        "",
        "| input | expected behaviour | exit | time | what vacfix says |",
        "|---|---|---:|---:|---|",
    ]
    for row in ROWS:
        tmp = Path(tempfile.mkdtemp(prefix="vacfix-doc-"))
        home = Path(tempfile.mkdtemp(prefix="vacfix-doc-home-"))
        try:
            # Whatever a row gets wrong, the real home folder is out of reach.
            safe = dataclasses.replace(row, env={"HOME": str(home), **row.env})
            code, err, seconds = run_row(safe, row.build(tmp), tmp)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
            shutil.rmtree(home, ignore_errors=True)
        text = [ln for ln in err.splitlines() if ln.startswith(("vacfix: error", "warning:"))]
        said = " / ".join(t.replace(str(tmp), "…").replace("|", "\\|") for t in text[:2]) or "(plans normally)"
        name = row.name + (" ⏱" if row.hang else "") + (" *pending*" if row.xfail else "")
        expected = row.expected + (f" (pending: {row.xfail})" if row.xfail else "")
        when = f"{seconds:.2f} s" if row.hang else ""
        lines.append(f"| {name} | {expected} | {code} | {when} | {said} |")
    lines += [
        "",
        "Also tested: an unexpected error exits 3 with the traceback in a file (`--debug` shows it); SIGINT and SIGTERM",
        "at any moment of a run (from 0.15 s, while numpy, trimesh and numba load, to the writing of the report) exit",
        "130/143 with one line and leave the previous output folder byte-identical with no temporary folder or lock",
        "behind, also when the tests run in a background job (`tests/test_interrupt.py`); SIGKILL at 24 random points",
        "of a run and inside the commit leaves the output path naming a complete folder, old or new, and the next run",
        "leaves nothing behind (`tests/test_interrupt_kill.py`); `vacfix plan ... | true` exits as the run alone does;",
        "every numeric option fed NaN, ±inf, 0, negative and huge values is refused naming the flag, or accepted, as",
        "its documented range says (`tests/test_cli_options.py`); the same input gives the same plan.json across runs,",
        "`PYTHONHASHSEED` values and BLAS thread counts (apart from `created_utc`); reordering the mesh's faces or the",
        "screws does not change the chosen configuration; random triangle soups, boxes and spheres with holes, and",
        "random screw and cup files raise nothing but vacfix errors (hypothesis, derandomised `ci` profile by default;",
        "`HYPOTHESIS_PROFILE=dev python -m pytest` runs 300 examples each).",
        "",
        "A Ctrl-C in the first few tens of milliseconds, while the Python interpreter itself starts (before any line",
        "of vacfix runs), is Python's: it prints its own traceback. A SIGTERM before vacfix's handler is installed",
        "ends the process by the signal's default action (the shell's status 143), silently and before anything",
        "could be written.",
        "",
    ]
    (REPO / "docs" / "robustness.md").write_text("\n".join(lines))
    print("wrote docs/robustness.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
