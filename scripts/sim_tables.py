"""Write docs/simulation.md (and docs/img/fig_sr.png): MuJoCo vs the quasi-static verdicts, and the experiments.

    python scripts/sim_tables.py           (needs the [sim] extra)
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from vacfix.cli.main import main as vacfix  # noqa: E402
from vacfix.io.plan_file import load_plan  # noqa: E402
from vacfix.report import load_plan_mesh  # noqa: E402
from vacfix.sim import experiments, simulate_plan  # noqa: E402

try:  # the CLI's Markdown tables moved to vacfix.cli.summary
    from vacfix.cli.summary import sim_markdown
except ImportError:
    from vacfix.cli.main import sim_markdown  # type: ignore[attr-defined,no-redef]

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"


def plan_case(tmp: Path, name: str, args: list[str]) -> Path:
    out = tmp / name
    code = vacfix(["plan", *args, "--out", str(out), "--quiet", "--no-report"]) if args else vacfix(["demo", "--out", str(out), "--quiet", "--no-report"])
    if code not in (0, 1):
        raise SystemExit(f"planning {name} failed with exit {code}")
    return out


def main() -> int:
    lines = ["# Dynamic check in MuJoCo", "",
             "Each configuration's balloons are simulated in MuJoCo (compliant pads, adhesion = f_max per cup, friction",
             "mu = 0.5; see `vacfix.sim.scene`): settle, ramp the press at each screw to 18 N, hold; the part holds when it moves",
             "less than 1 mm and 1 deg. The MuJoCo threshold is where a longer ramp (40 N/s up to 80 N) first exceeds that.",
             "**These are simulations, not the paper's hardware results.** Regenerate with `python scripts/sim_tables.py`.", ""]
    cases = [("bundled example (casing)", [])]
    for c in yaml.safe_load((MESHES / "cases.yaml").read_text())["cases"]:
        cases.append((c["name"], [str(MESHES / c["file"]), "--units", c["units"], f"--up={c['up']}", "--mass", str(c["mass_kg"]),
                                  "--screws", str(MESHES / c["screws"])]))
    total = {"pairs": 0, "point": 0, "area": 0}
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        example_data = None
        for name, args in cases:
            folder = plan_case(tmp, name.split()[0], args)
            data = load_plan(folder)
            mesh = load_plan_mesh(data)
            t = time.perf_counter()
            res = simulate_plan(data, mesh=mesh)
            res["run_time_s"] = round(time.perf_counter() - t, 1)
            for k in total:
                total[k] += res["agreement"][k]
            lines += [f"## {name}", "", sim_markdown(res, None)]
            if not args:
                example_data = (data, mesh)
        lines += ["## Overall", "", f"Over {total['pairs']} (configuration, screw) pairs: the point model agrees with MuJoCo on "
                  f"{total['point']} ({100 * total['point'] / max(total['pairs'], 1):.0f}%), the area model on {total['area']} "
                  f"({100 * total['area'] / max(total['pairs'], 1):.0f}%).", ""]
        assert example_data is not None
        t = time.perf_counter()
        exp = experiments(example_data[0], example_data[1])
        exp["run_time_s"] = round(time.perf_counter() - t, 1)
    lines += ["## The paper's experiments, simulated (bundled example, its plan)", "",
              "Repeatability as in the paper's Fig. \"sr\": per screw, 10 press-and-turn cycles (loosen, then tighten; 300 N·mm)",
              "at 18 N and at 25 N without re-alignment, the tool's contact point jittered (sigma 1 mm, seeded); a cycle",
              "succeeds when the part stays within 1 mm / 1 deg. The same loads on the part held by a rigid two-jaw parallel",
              "clamp instead (jaws on the two long side faces at the COM, 50 N, friction 0.3), as in the paper's Fig. \"vs\".", "",
              sim_markdown({"configurations": {}, "agreement": {"pairs": 0}}, exp), "",
              "![simulated success rates](img/fig_sr.png)", ""]
    ids = [r["id"] for r in exp["rows"]]
    x = np.arange(len(ids))
    fig, ax = plt.subplots(figsize=(7.0, 2.6), constrained_layout=True)
    for k, (key, label, colour) in enumerate([("balloons_18N", "balloons 18 N", "#1a9850"), ("balloons_25N", "balloons 25 N", "#d73027"),
                                              ("clamp_18N", "clamp 18 N", "#91bfdb"), ("clamp_25N", "clamp 25 N", "#4575b4")]):
        ax.bar(x + (k - 1.5) * 0.2, [100 * r[key] for r in exp["rows"]], 0.2, label=label, color=colour)
    ax.set_xticks(x, ids)
    ax.set_xlabel("screw")
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(0, 105)
    ax.set_title("Simulated repeatability (MuJoCo, not hardware): balloons vs rigid clamp", fontsize=8)
    ax.legend(fontsize=7, ncol=4, loc="lower right")
    fig.savefig(REPO / "docs" / "img" / "fig_sr.png", dpi=200)
    (REPO / "docs" / "simulation.md").write_text("\n".join(lines))
    (REPO / "docs" / "simulation.json").write_text(json.dumps({"agreement": total, "experiments": exp}, indent=1) + "\n")
    print("wrote docs/simulation.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
