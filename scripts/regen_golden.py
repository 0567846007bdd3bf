"""Regenerate tests/data/golden_cases.json (only when a change to the results is intended).

    python scripts/regen_golden.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from golden import GOLDEN, SETTINGS, cases, summarize  # noqa: E402


def main() -> int:
    data = {"settings": SETTINGS, "cases": {c["name"]: summarize(c) for c in cases()}}
    GOLDEN.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
