"""What the golden regression file records for the example and each shared mesh (shared by the test and the script).

Both profiles' stage counts; the paper profile's best two-module configuration (its plan on
every part, proven optimal, and the one vacfix 0.1's exact search chose); the default profile's
best two-module configuration and, on the example, its plan (three modules, proven).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

import vacfix
from vacfix.candidates import find_candidates
from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import load_mesh
from vacfix.pipeline import plan, profile_config

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
GOLDEN = REPO / "tests" / "data" / "golden_cases.json"
CUP = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)


def cases() -> list[dict[str, Any]]:
    out = [{"name": "example", "file": str(CASING_MESH), "screws": str(CASING_SCREWS), "units": "mm", "up": "+Z", "mass_kg": CASING_MASS_KG}]
    path = MESHES / "cases.yaml"
    if path.exists():
        for c in yaml.safe_load(path.read_text())["cases"]:
            out.append({**c, "file": str(MESHES / c["file"]), "screws": str(MESHES / c["screws"])})
    return out


def summarize(case: dict[str, Any]) -> dict[str, Any]:
    part = load_mesh(case["file"], units=case["units"], up=case["up"], mass_kg=case["mass_kg"])
    out: dict[str, Any] = {}
    for profile in ("default", "paper"):
        cfg = profile_config(vacfix.Config(profile=profile))
        out[f"counts_{profile}"] = find_candidates(part, cfg, CUP).counts()
        two = plan(part, case["screws"], cup=CUP, config=vacfix.Config(profile=profile, n_min=2, n_max=2, time_limit_s=0))
        c = two.by_n[2]
        out[f"best2_{profile}"] = {"record_index": c.record_index.tolist(), "worst_n": round(c.worst_threshold, 4) if c.worst_threshold < 1e30 else None,
                                   "holds": c.holds_all} if c is not None else None
    if case["name"] == "example":
        full = plan(part, case["screws"], cup=CUP, config=vacfix.Config(time_limit_s=0))
        c = full.chosen
        out["plan_default"] = {"n": full.chosen_n, "record_index": c.record_index.tolist(), "worst_n": round(c.worst_threshold, 4),
                               "holds": full.holds_all} if c is not None else None
    return out
