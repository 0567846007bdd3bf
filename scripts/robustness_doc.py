"""Write docs/robustness.md by running every row of the bad-input matrix.

    python scripts/robustness_doc.py
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from robustness_matrix import ROWS  # noqa: E402
from vacfix.cli.main import main as vacfix  # noqa: E402


def main() -> int:
    lines = [
        "# Robustness: the bad-input matrix",
        "",
        "Each row is run by `tests/test_robustness.py` (which checks the exit code, the message, that there is no",
        "traceback and that nothing is left half-written); this page is written from what vacfix actually did by",
        "`python scripts/robustness_doc.py`. Exit codes: 0 plan holds, 1 plan fails some screw, 2 bad input,",
        "3 unexpected error (traceback written to a file), 130/143 interrupted.",
        "",
        "| input | expected behaviour | exit | what vacfix says |",
        "|---|---|---:|---|",
    ]
    for row in ROWS:
        with tempfile.TemporaryDirectory() as tmp:
            argv = row.build(Path(tmp))
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = vacfix(argv)
        text = [ln for ln in err.getvalue().splitlines() if ln.startswith(("vacfix: error", "warning:"))]
        said = " / ".join(t.replace(tmp, "…").replace("|", "\\|") for t in text[:2]) or "(plans normally)"
        lines.append(f"| {row.name} | {row.expected} | {code} | {said} |")
    lines += [
        "",
        "Also tested: an unexpected error exits 3 with the traceback in a file (`--debug` shows it); SIGINT and SIGTERM",
        "during a run leave the previous output folder byte-identical and no temporary folder behind; the same input",
        "gives the same plan.json across runs, `PYTHONHASHSEED` values and BLAS thread counts (apart from `created_utc`);",
        "reordering the mesh's faces or the screws does not change the chosen configuration; random triangle soups,",
        "boxes and spheres with holes, and random screw files raise nothing but vacfix errors (hypothesis, derandomised",
        "`ci` profile by default; `HYPOTHESIS_PROFILE=dev python -m pytest` runs 300 examples each).",
        "",
    ]
    (REPO / "docs" / "robustness.md").write_text("\n".join(lines))
    print("wrote docs/robustness.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
