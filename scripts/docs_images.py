"""Regenerate the pictures under docs/img/: the demo's figures and a screenshot of its report.

    python scripts/docs_images.py      (needs chromium + chromedriver for the screenshot)
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from browser import find_chromium, open_offline  # noqa: E402
from vacfix.cli.main import main as vacfix  # noqa: E402


def main() -> int:
    img = REPO / "docs" / "img"
    img.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        code = vacfix(["demo", "--out", str(out), "--quiet"])
        if code not in (0, 1):
            return code
        for stem in ("fig_step1-4", "fig_step2_problem", "fig_convexhull", "fig_ft", "fig_table1", "cell_sheet"):
            shutil.copy2(out / f"{stem}.png", img / f"{stem}.png")
        if find_chromium() is None:
            print("chromium not found: skipped the report screenshot")
        else:
            open_offline((out / "report.html").as_uri(), img / "report.png")
    print(f"wrote {img}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
