"""Regenerate the pictures under docs/img/: the example's figures, its cell sheet and a screenshot of its report.

    python scripts/docs_images.py      (needs chromium + chromedriver for the screenshot)

The example is planned with the default profile (the compliance judge) and the
SGB-10 cup with the stiffnesses the plan's defaults are moving to, written as
plan.json + stages.npz, read back through the typed reader and drawn by
``vacfix.report.write_report_files``, exactly as ``vacfix report`` does.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from browser import find_chromium, open_offline  # noqa: E402

STEMS = ("fig_step1-4", "fig_step2_problem", "fig_convexhull", "fig_ft", "fig_table1", "cell_sheet")


def main() -> int:
    import vacfix
    from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
    from vacfix.inputs.cups import CupModel
    from vacfix.io.plan_file import read_plan, write_plan_files
    from vacfix.pipeline import plan
    from vacfix.report import load_plan_mesh, write_report_files

    img = REPO / "docs" / "img"
    img.mkdir(parents=True, exist_ok=True)
    cup = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30, stiffness_tangential_n_mm=15)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        out.mkdir()
        p = plan(CASING_MESH, CASING_SCREWS, mass_kg=CASING_MASS_KG, cup=cup, config=vacfix.Config(time_limit_s=10),
                 progress=lambda m: print(m, flush=True))
        write_plan_files(out, p)
        pf = read_plan(out)
        vertices, faces = load_plan_mesh(pf)
        write_report_files(pf, out, vertices, faces)
        for stem in STEMS:
            shutil.copy2(out / f"{stem}.png", img / f"{stem}.png")
        if find_chromium() is None:
            print("chromium not found: skipped the report screenshot")
        else:
            open_offline((out / "report.html").as_uri(), img / "report.png")
    print(f"wrote {img}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
