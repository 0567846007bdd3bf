"""Write docs/area-model.md: point model vs area model, per screw, best 2P and 3P.

    python scripts/area_tables.py

Cases: the bundled example; two shared meshes; the example with horizontal
screws (pressing on its side walls); the example with 400 N·mm of tool torque.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml

from vacfix.config import Config
from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
from vacfix.inputs.screws import Screw, load_screws
from vacfix.plan import plan

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"


def thr(v: float) -> str:
    return "never" if not np.isfinite(v) else f"{v:.1f}"


def section(title: str, result, note: str = "") -> list[str]:
    out = [f"## {title}", ""]
    if note:
        out += [note, ""]
    out.append(f"Plan ({result.config.model} model): **{result.chosen_n} modules**, "
               f"{'holds every screw' if result.holds_all else 'does not hold every screw'} at {result.config.press_n:g} N.")
    out.append("")
    out.append("| n | screw | point | point threshold N | equilibrium | area LP | LP capacity N | compliance | first limit (press N) | tilt at the press deg |")
    out.append("|---|---|---|---:|---|---|---:|---|---|---:|")
    agree = total = 0
    for n, c in result.by_n.items():
        if c is None:
            out.append(f"| {n} | — | no configuration | | | | | | | |")
            continue
        for v, a in zip(c.verdicts, c.area):
            cap = a.lp.capacity if a.lp.feasible_at_zero else 0.0
            total += 1
            agree += int(v.holds == a.lp_holds)
            out.append(
                f"| {n} | {v.screw.id} | {'holds' if v.holds else '**fails**'} | {thr(v.threshold)} | "
                f"{'yes' if v.in_equilibrium else f'no ({v.residual_moment:.0f} N·mm)'} | "
                f"{'holds' if a.lp_holds else '**fails**'} | {thr(cap)} | {'ok' if a.compliance_holds else '**no**'} | "
                f"{a.compliance.first_limit or '—'} ({thr(a.compliance.threshold)}) | {a.tilt_deg:.3f} |"
            )
    out += ["", f"Point and area verdicts agree on {agree} of {total} (configuration, screw) pairs.", ""]
    return out


def main() -> int:
    cfg = Config()
    lines = [
        "# Point model vs area model",
        "",
        "For each case: the best 2P and 3P configurations chosen by the area model (default), and per screw the",
        "paper's point-model verdict and overload threshold (least squares; `equilibrium` says whether that",
        "solution balances the loads), the area model's LP verdict and press capacity (the largest press for",
        "which any admissible ring-force distribution exists: friction mu = 0.5 with the vacuum preload, suction",
        "limit 5.7 N per cup), and the compliance verdict (what linear-spring balloons actually do; first limit",
        "reached and at which press). Regenerate with `python scripts/area_tables.py`.",
        "",
    ]
    part_args = dict(mass_kg=CASING_MASS_KG)
    lines += section("Bundled example (casing)", plan(CASING_MESH, CASING_SCREWS, config=cfg, **part_args))
    cases = {c["name"]: c for c in yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"]}
    for name in ("minipc", "trackball"):
        c = cases[name]
        r = plan(MESHES / c["file"], MESHES / c["screws"], units=c["units"], up=c["up"], mass_kg=c["mass_kg"], config=cfg)
        lines += section(f"{name} ({c['file']})", r)
    # Horizontal screws: pressing inwards on the side walls at mid-height.
    side = [
        Screw(id="L", position=np.array([-100.0, 0.0, 30.0]), axis=np.array([1.0, 0, 0])),
        Screw(id="R", position=np.array([100.0, 10.0, 30.0]), axis=np.array([-1.0, 0, 0])),
        Screw(id="F", position=np.array([0.0, -60.0, 30.0]), axis=np.array([0, 1.0, 0])),
        Screw(id="B", position=np.array([40.0, 60.0, 45.0]), axis=np.array([0, -1.0, 0])),
    ]
    r = plan(CASING_MESH, side, config=cfg.replace(press_n=10.0), **part_args)
    lines += section("Horizontal screws (casing, 10 N press on the side walls)", r,
                     "The point model has no friction: with near-vertical normals it cannot resist a sideways press at all "
                     "(its least squares leaves the horizontal force unbalanced), while the area model holds it by friction "
                     "up to its capacity.")
    torque = [Screw(id=s.id, position=s.position, axis=s.axis, torque=400.0) for s in load_screws(CASING_SCREWS).screws]
    r = plan(CASING_MESH, torque, config=cfg, **part_args)
    lines += section("Tool torque (casing, 18 N press and 400 N·mm about each screw axis)", r)
    (REPO / "docs" / "area-model.md").write_text("\n".join(lines))
    print("wrote docs/area-model.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
