"""Write docs/candidates.md: the stage-count table for the example and every shared mesh.

    python scripts/stage_counts.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import yaml

from vacfix.candidates import find_candidates
from vacfix.examples import CASING_MASS_KG, CASING_MESH
from vacfix.inputs.mesh import load_mesh

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"


def table(record) -> list[str]:
    lines = ["| set | points | removed | stage |", "|---|---:|---:|---|"]
    for r in record.count_table():
        lines.append(f"| {r['set']} | {r['count']:,} | {format(r['removed'], ',') if r['removed'] else ''} | {r['by']} |")
    return lines


def main() -> int:
    cases = [("bundled example (casing)", CASING_MESH, dict(mass_kg=CASING_MASS_KG), "`vacfix demo`")]
    for c in yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"]:
        cmd = f"`vacfix candidates {c['file']} --units {c['units']} --up={c['up']} --mass {c['mass_kg']}`"
        cases.append((c["name"], MESHES / c["file"], dict(units=c["units"], up=c["up"], mass_kg=c["mass_kg"]), cmd))
    out = [
        "# Contact candidates: stage counts",
        "",
        "Steps 1-3 at the paper's settings (2 mm grid, k = 50, theta = 60 deg, 60-ray seal ring at",
        "r = 8.7 mm, h = 5 mm, tau = 0.9, delta = 2.5 mm, continuity neighbours from P3), on the bundled",
        "example and on every mesh of `../shared/meshes/cases.yaml` (posed with its units and up axis).",
        "Regenerate with `python scripts/stage_counts.py`.",
        "",
    ]
    for name, path, kw, cmd in cases:
        t = time.perf_counter()
        part = load_mesh(path, **kw)
        record = find_candidates(part)
        dt = time.perf_counter() - t
        out += [f"## {name}", "", f"{cmd} — {len(part.mesh.faces):,} faces, extents "
                f"{' x '.join(f'{e:.1f}' for e in part.mesh.extents)} mm, COM from {part.com_source}, {dt:.2f} s", ""]
        out += table(record) + [""]
    (REPO / "docs" / "candidates.md").write_text("\n".join(out))
    print("wrote docs/candidates.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
