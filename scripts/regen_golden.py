"""Regenerate tests/data/golden_cases.json (only when a change to the results is intended).

    python scripts/regen_golden.py [--v01 DIR]

``--v01 DIR`` adds, per part, the stage counts and the two-module configuration vacfix 0.1's exact
point-model search chose with knn_ties="index" (files paper_ref_<name>.json written by that version),
which the paper profile must reproduce; without it the recorded ones are kept.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from golden import GOLDEN, cases, summarize  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--v01", type=Path)
    args = ap.parse_args()
    old = json.loads(GOLDEN.read_text())["cases"] if GOLDEN.exists() else {}
    data: dict[str, dict] = {"cases": {}}
    for c in cases():
        row = summarize(c)
        name = "casing" if c["name"] == "example" else c["name"]
        if args.v01 is not None and (args.v01 / f"paper_ref_{name}.json").exists():
            ref = json.loads((args.v01 / f"paper_ref_{name}.json").read_text())
            row["paper_v01"] = {"counts": ref["counts"], "2": ref["by_n"]["2"]["record_index"]}
        elif "paper_v01" in old.get(c["name"], {}):
            row["paper_v01"] = old[c["name"]]["paper_v01"]
        data["cases"][c["name"]] = row
        print(c["name"], json.dumps(row)[:200], flush=True)
    GOLDEN.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
