"""Write docs/access.md: per plan, the fixture collisions the checks avoid and each screw's tool access.

    python scripts/access_tables.py                    # every case (a few minutes on 2 cores)
    python scripts/access_tables.py --quick            # the bundled example and the rim plate only
    python scripts/access_tables.py --budget 1000000   # node budget per search [200,000]
    python scripts/access_tables.py --time-limit 10    # a time limit instead of the budget

Each case is planned twice by ``vacfix.pipeline.plan`` with the same settings:
collision-blind (``access=AccessSettings(..., constrain=False)``, the CLI's
``--no-access``: the checks run and are reported, not avoided) and with the
access constraints (the default); both chosen configurations are checked at
their table heights (``plan.chosen.access``). Cases: a plate with a low rim (the test's part),
the bundled example, the example on a table that ends under it, the example
with two screws driven from below, and every shared mesh of
../shared/meshes/cases.yaml. Also draws docs/img/access_rim_blind.png and
docs/img/access_rim_checked.png.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
import yaml

from vacfix.access import (
    SGB10_MODULE,
    AccessSettings,
    ModuleGeometry,
    Table,
    ToolSpec,
    TriangleSoup,
    bases_overlap_matrix,
    part_access,
)
from vacfix.access.draw import fig_access_3d, scene_solids
from vacfix.access.filters import REASON_TITLES, REASONS
from vacfix.access.geometry import MODULE_KEYS
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.config import Config
from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
from vacfix.inputs.mesh import PosedMesh, load_mesh
from vacfix.inputs.screws import Screw, load_screws
from vacfix.pipeline import plan as vacfix_plan
from vacfix.results import Plan
from vacfix.search.constraints import cell_of, count_configurations

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
BUDGET = 200_000
"""Node budget per n-module search (with no time limit): reproducible plans."""
BIT = ToolSpec(bit_length_mm=40.0, bit_diameter_mm=6.0)
"""A screwdriver with a Ø6 mm x 40 mm bit in front of its Ø30 mm body."""


def box_at(lo: list[float], hi: list[float]) -> trimesh.Trimesh:
    a, b = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=b - a, transform=trimesh.transformations.translation_matrix((a + b) / 2))


def rim_case() -> tuple[PosedMesh, list[Screw]]:
    """tests/test_access_fixture.py's plate: 160 x 100 x 8 mm, a 20 mm skirt all round, screws at its two ends."""
    parts = [box_at([0, 0, 30], [160, 100, 38]), box_at([0, 0, 10], [160, 3, 30]), box_at([0, 97, 10], [160, 100, 30]),
             box_at([0, 3, 10], [3, 97, 30]), box_at([157, 3, 10], [160, 97, 30])]
    part = load_mesh(trimesh.util.concatenate(parts), mass_kg=0.4, com=[80.0, 50.0, 34.0])
    return part, [Screw(str(i), np.array([x, 50.0, 38.0]), np.array([0, 0, -1.0])) for i, x in enumerate((6.0, 154.0, 80.0))]


def underside_screws(part: PosedMesh) -> list[Screw]:
    """Two screws on the casing's underside near its lowest point, driven upwards (a battery cover, say):
    a flat-faced tool clears the bowl there (elsewhere its curvature meets the tool's face)."""
    caster = VerticalRayCaster(part.mesh.vertices, part.mesh.faces)
    xy = np.array([[-20.0, 10.0], [30.0, -10.0]])
    z = caster.first_hit_z(xy)
    return [Screw(f"U{i}", np.array([x, y, zz]), np.array([0.0, 0.0, 1.0])) for i, ((x, y), zz) in enumerate(zip(xy, z))]


def configuration_counts(plan: Plan) -> dict[int, tuple[int, int, int]]:
    """Per n in (2, 3): configurations meeting the pairwise rules (cells, reach) blind, after the
    per-candidate filters, and after the base rule too. (The COM test is not pairwise: not counted.)"""
    pts = plan.record.points[plan.record.candidate_index]
    cells = cell_of(pts[:, :2], plan.part.bounds[0][:2], plan.config.cell_side_mm)
    same = (cells[:, None, 0] == cells[None, :, 0]) & (cells[:, None, 1] == cells[None, :, 1])
    ok = ~same & (np.abs(pts[:, None, 2] - pts[None, :, 2]) <= plan.cup.stroke_mm)
    np.fill_diagonal(ok, False)
    keep = plan.access.keep
    kept = ok[np.ix_(keep, keep)]
    apart = kept & ~bases_overlap_matrix(pts[keep, :2], plan.access_settings.module)
    return {n: (count_configurations(ok, n), count_configurations(kept, n), count_configurations(apart, n)) for n in (2, 3)}


def fmt(v: float, digits: int = 1) -> str:
    return "∞" if math.isinf(v) else ("—" if math.isnan(v) else f"{v:.{digits}f}")


def access_s(plan: Plan) -> float:
    """Wall time of the access checks: the per-candidate filters and the best configurations' checks (s)."""
    return plan.timings.get("access", 0.0) + plan.timings.get("access_checks", 0.0)


def plan_line(plan: Plan) -> str:
    c = plan.chosen
    ch = None if c is None else c.access
    if c is None or ch is None:
        return "no configuration"
    proven = "proven" if plan.searches[c.n].proven else f"gap {fmt(plan.searches[c.n].gap, 2)} N"
    problems = sorted({p.split(" by ")[0].split(" meets")[0] for m in ch.modules for p in m.problems})
    what = "fits" if not ch.collides else "**collides**: " + "; ".join(problems)
    return f"{c.n} modules, worst screw {fmt(c.worst_threshold, 2)} N ({proven}), {what}"


def run_case(name: str, part: PosedMesh, screws: list[Screw], cfg: Config, settings: AccessSettings) -> dict[str, Any]:
    t0 = time.perf_counter()
    blind = vacfix_plan(part, screws, config=cfg, access=dataclasses.replace(settings, constrain=False))
    t1 = time.perf_counter()
    safe = vacfix_plan(part, screws, config=cfg, access=settings)
    t2 = time.perf_counter()
    print(f"{name}: blind {t1 - t0:.1f} s, with the checks {t2 - t1:.1f} s", flush=True)
    return {"name": name, "blind": blind, "safe": safe, "counts": configuration_counts(safe)}


def summary_table(results: list[dict[str, Any]]) -> list[str]:
    out = ["| case | P4 | dropped by the filters (" + ", ".join(REASONS[1:]) + ") | 2P removed (filters + bases) of | "
           "3P removed (filters + bases) of | collision-blind plan | plan with the checks | checks [s] |",
           "|---|---:|---|---|---|---|---|---:|"]
    for r in results:
        acc = r["safe"].access
        counts = acc.counts()
        cfg = r["counts"]
        removed = []
        for n in (2, 3):
            total, kept, apart = cfg[n]
            removed.append(f"{total - kept:,} + {kept - apart:,} of {total:,}")
        out.append(f"| {r['name']} | {acc.n_candidates:,} | " + " / ".join(str(counts[k]) for k in REASONS[1:]) + f" | {removed[0]} | {removed[1]} | "
                   f"{plan_line(r['blind'])} | {plan_line(r['safe'])} | {access_s(r['safe']):.2f} |")
    return out


def screw_table(r: dict[str, Any]) -> list[str]:
    ch = None if r["safe"].chosen is None else r["safe"].chosen.access
    blind = None if r["blind"].chosen is None else r["blind"].chosen.access
    if ch is None:
        return ["(no configuration)"]
    out = [f"### {r['name']}", "", "| screw | tool reaches it | clearance [mm] | widest tool [mm] | first hit [mm behind the screw] | "
           "with a Ø6 x 40 mm bit | with the planned fixture | collision-blind fixture |", "|---|---|---:|---:|---|---|---|---|"]
    part = r["safe"].part
    with_bit = part_access(TriangleSoup.of(part), list(r["safe"].screws), BIT)
    for t, b, w in zip(ch.tools, blind.tools if blind is not None else ch.tools, with_bit):
        bit = "yes" if w.reachable else f"no ({fmt(w.clearance_mm)})"
        first = f"part at {fmt(t.part_first_hit_mm)}" if not t.reachable else "—"
        fixture = "clear" if t.clear else ("—" if not t.reachable else f"blocked ({t.first_hit}; modules {list(t.blocking_modules) or '—'})")
        bfix = "clear" if b.clear else ("—" if not b.reachable else f"blocked ({b.first_hit}; modules {list(b.blocking_modules) or '—'})")
        out.append(f"| {t.screw_id} | {'yes' if t.reachable else '**no**'} | {fmt(t.part_clearance_mm)} | {fmt(t.max_diameter_mm)} | "
                   f"{first} | {bit} | {fixture} | {bfix} |")
    return out + [""]


def draw_rim(r: dict[str, Any], path: Path) -> None:
    import matplotlib.pyplot as plt

    blind, safe = r["blind"], r["safe"]
    part = safe.part
    for tag, p in (("blind", blind), ("checked", safe)):
        assert p.chosen is not None and p.chosen.access is not None
        solids = scene_solids(p.chosen.access, p.access_settings.module, list(p.screws), p.access_settings.tool)
        title = ("collision-blind optimum: both columns through the 20 mm rim (red)" if tag == "blind"
                 else "with the checks: the modules stand clear of the rim")
        fig = fig_access_3d(part.mesh.vertices, part.mesh.faces, solids, title)
        fig.savefig(path.with_name(f"{path.stem}_{tag}.png"), dpi=130)
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the example and the rim plate only")
    ap.add_argument("--budget", type=int, default=BUDGET, help=f"node budget per n-module search, no time limit [{BUDGET:,}]")
    ap.add_argument("--time-limit", type=float, default=0.0, help="search time limit per plan (s) instead of the budget [0: the budget]")
    ap.add_argument("--bench", type=Path, help="the JSON of `python benchmarks/access_cases.py --json FILE`, for the cost section")
    args = ap.parse_args(argv)
    cfg = Config(time_limit_s=args.time_limit, search_budget=None) if args.time_limit > 0 else Config(time_limit_s=0, search_budget=args.budget)
    stop = (f"at the time limit ({args.time_limit:g} s per plan)" if args.time_limit > 0
            else f"at a node budget of {args.budget:,} node tuples per n-module search (no time limit: the same plans on any machine)")
    settings = AccessSettings(SGB10_MODULE, Table(), ToolSpec())
    casing = load_mesh(CASING_MESH, mass_kg=CASING_MASS_KG)
    casing_screws = list(load_screws(CASING_SCREWS).screws)
    results = []
    rim_part, rim_screws = rim_case()
    rim = run_case("rim plate (test part, 4 mm grid, 2 modules)", rim_part, rim_screws, Config(grid_mm=4.0, time_limit_s=0, n_min=2, n_max=2), settings)
    results.append(rim)
    results.append(run_case("bundled example", casing, casing_screws, cfg, settings))
    if not args.quick:
        table = Table(-110.0, -70.0, 75.0, 70.0)
        results.append(run_case("example, table ends at x = 75 mm", casing, casing_screws, cfg, AccessSettings(SGB10_MODULE, table, ToolSpec())))
        results.append(run_case("example + 2 screws driven from below", casing, casing_screws + underside_screws(casing), cfg, settings))
        cases = yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"] if (MESHES / "cases.yaml").exists() else []
        for c in cases:
            part = load_mesh(MESHES / c["file"], units=c["units"], up=c["up"], mass_kg=c["mass_kg"])
            screws = list(load_screws(MESHES / c["screws"]).screws)
            try:
                results.append(run_case(c["name"], part, screws, cfg, settings))
            except Exception as exc:  # a shared mesh the planner refuses: say so in the table
                print(f"{c['name']}: {exc}", flush=True)
    img = REPO / "docs" / "img" / "access_rim.png"
    draw_rim(rim, img)
    m: ModuleGeometry = settings.module
    lines = [
        "# Fixture collisions and tool access",
        "",
        "Written by `python scripts/access_tables.py` (the numbers below are from one run on the project's 2-core machine).",
        "Each case is planned twice by `vacfix.pipeline.plan` with the same search settings: **collision-blind**",
        "(`access=AccessSettings(..., constrain=False)`, the CLI's `--no-access`, what the paper profile always does: the",
        "checks are run and reported, not avoided) and **with the checks** (the default profile's default: the",
        "per-candidate filters before the search, the base-overlap rule in it, the table height centred in the admissible",
        "interval); both chosen configurations are checked at their table heights (`plan.chosen.access`). Searches stop",
        f"{stop} unless marked proven; the rim plate is searched to proof.",
        "",
        "## What is checked",
        "",
        "The SGB-10 module as assumed (`vacfix.access.SGB10_MODULE`, every number an assumption to be replaced by the",
        f"module's drawing in a cup file's `module:` section): cup Ø{2 * m.cup_radius_mm:g} mm × {m.cup_height_mm:g} mm compressed, "
        f"whose balloon conforms to {m.cup_compliance_mm:g} mm; round column Ø{2 * (m.column_radius_mm or 0):g} mm from the base to the cup; "
        f"magnetic base {m.base_box_mm[0]:g} × {m.base_box_mm[1]:g} × {m.base_box_mm[2]:g} mm; cup face {m.zero_height_mm:g} mm above the "
        f"table at zero extension, {m.stroke_mm:g} mm stroke; {m.clearance_mm:g} mm clearance. Tool: a Ø30 mm × 150 mm cylinder on the",
        "screw axis behind the screw point (the first 1 mm, where the tip meets the screw head, excepted). Table: unbounded",
        "unless given.",
        "",
        "Per candidate (a keep-mask with a reason, before the search): " + "; ".join(f"`{k}`: {REASON_TITLES[k]}" for k in REASONS[1:]) + ".",
        "Every test is exact against the part's triangles (the lowest point of the mesh over the column's or base's",
        "footprint, not a sample of rays: a 1 mm rib between two rays of the 2 mm grid is seen). Pairwise: two bases may",
        "not overlap (|dx| < 50 and |dy| < 50 mm), whatever the cells. *Removed* counts the configurations that meet the",
        "pairwise rules (the spacing rule and the reach) and that the filters remove, then the base rule; the COM test is",
        "not pairwise and not counted.",
        "",
        "The planner applies these checks itself. On the command line, `vacfix plan` takes the table as",
        "`--table X0,Y0,X1,Y1` (the usable rectangle in the posed frame, mm; every base must lie on it), the screwdriver",
        "as `--tool-diameter MM` and `--tool-length MM`, and `--no-access` to plan collision-blind (the collisions are still",
        "reported in plan.json and the report). The module's solids come from the cup file's `module:` section, checked by",
        "`vacfix.access.module_for_cup` over the SGB-10 defaults (keys: " + ", ".join(f"`{k}`" for k in MODULE_KEYS) + "), e.g.",
        "",
        "```yaml",
        "module: {column_radius_mm: 12}",
        "```",
        "",
        "In Python the same settings go to `vacfix.pipeline.plan(mesh, screws, access=AccessSettings(...))`; the plan",
        "carries the per-candidate checks (`plan.access`, `plan.access.counts()`), the candidates the search saw",
        "(`plan.searched`) and each configuration's fixture check (`plan.by_n[n].access`, the chosen one's",
        "`plan.chosen.access`):",
        "",
        "```python",
        "import dataclasses",
        "from vacfix.access import AccessSettings, SGB10_MODULE, Table, ToolSpec",
        "from vacfix.pipeline import plan",
        "settings = AccessSettings(SGB10_MODULE, Table(-110, -70, 75, 70), ToolSpec(diameter_mm=30))",
        "p = plan(mesh, screws, access=settings)                                  # collisions are constraints",
        "blind = plan(mesh, screws, access=dataclasses.replace(settings, constrain=False))  # checked, not avoided",
        "p.access.counts(), p.searched, p.chosen.access.collides, p.timings['access'], p.timings['access_checks']",
        "```",
        "",
        "The pieces, for a script of one's own:",
        "",
        "```python",
        "from vacfix.access import AccessSettings, SGB10_MODULE, Table, ToolSpec, candidate_filters, check_configuration",
        "acc = candidate_filters(points, part, screws, SGB10_MODULE, Table(-110, -70, 75, 70), ToolSpec(diameter_mm=30))",
        "acc.keep, acc.why(i), acc.tools[s].message      # keep-mask, reasons, each screw's tool against the part",
        "check = check_configuration(points[config], table_z, part, screws, SGB10_MODULE)  # modules and tools at a table height",
        "```",
        "",
        "## Per plan",
        "",
    ]
    lines += summary_table(results)
    lines += [
        "",
        "![the rim plate, collision-blind](img/access_rim_blind.png)",
        "![the rim plate, with the checks](img/access_rim_checked.png)",
        "",
        "## Tool access per screw",
        "",
        "*Clearance*: the smallest radial distance of the part from the tool's axis within the tool's length, minus",
        "its radius (negative: the tool intersects the part; ∞: nothing within the tool's length). *Widest tool*: the",
        "largest body diameter that clears the part. *First hit*: for a tool coming in along its axis, the obstacle it",
        "meets first and how far behind the screw point. A screw the tool cannot reach is not a fixture failure, but",
        "the plan says so. *With a bit*: the same screwdriver with a Ø6 × 40 mm bit in front of its body (`ToolSpec(bit_length_mm=40,",
        "bit_diameter_mm=6)`). *With the planned fixture*: the tool against the planned modules and the table top too.",
        "The shared meshes' screws are synthetic (a 3 × 3 grid dropped onto the top surface): many land beside ribs and",
        "walls or on curved surfaces, where a flat 30 mm tool face meets the part around them.",
        "",
    ]
    for r in results:
        lines += screw_table(r)
    if args.bench is not None:
        spec = importlib.util.spec_from_file_location("access_cases", REPO / "benchmarks" / "access_cases.py")
        assert spec is not None and spec.loader is not None
        bench = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(bench)
        lines += ["## What the checks cost", "",
                  "From `python benchmarks/access_cases.py` (its docstring says what each row measures; the shared machine's",
                  "times vary by up to 2x between runs, and a search stopped by its time limit overshoots it by a varying amount).",
                  "Both plans run the checks (the collision-blind one reports them), so the ratio is the constrained plan's wall",
                  "time over the same plan less its access stages (`plan.timings['access']` and `['access_checks']`).",
                  "", bench.table(json.loads(args.bench.read_text())), ""]
    (REPO / "docs" / "access.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("wrote docs/access.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
