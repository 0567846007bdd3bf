"""What the golden regression file records for each shared mesh (shared by the test and the regenerating script)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from vacfix.config import Config
from vacfix.plan import plan

REPO = Path(__file__).resolve().parents[1]
MESHES = REPO.parent / "shared" / "meshes"
GOLDEN = REPO / "tests" / "data" / "golden_cases.json"
SETTINGS = {"search_budget": 200_000, "area_shortlist": 10}


def cases() -> list[dict[str, Any]]:
    path = MESHES / "cases.yaml"
    return yaml.safe_load(path.read_text())["cases"] if path.exists() else []


def summarize(case: dict[str, Any]) -> dict[str, Any]:
    result = plan(
        MESHES / case["file"], MESHES / case["screws"], units=case["units"], up=case["up"], mass_kg=case["mass_kg"],
        config=Config(area_shortlist=SETTINGS["area_shortlist"]), search_budget=SETTINGS["search_budget"],
    )
    chosen = result.chosen
    return {
        "counts": result.record.counts(),
        "chosen_n": result.chosen_n,
        "holds_all": result.holds_all,
        "points": chosen.points.round(4).tolist() if chosen is not None else None,
        "by_n": {str(n): (c.points.round(4).tolist() if c is not None else None) for n, c in result.by_n.items()},
    }
