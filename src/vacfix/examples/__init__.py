"""The bundled example: a procedural appliance casing (see ``build_casing``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent

CASING_MESH = HERE / "casing.stl"
"""The casing mesh, mm, posed (+Z up), watertight."""
CASING_SCREWS = HERE / "casing.screws.yaml"
"""Nine screws (ids 0-8) on the boss tops, with the part's mass (1.19 kg)."""
CASING_FEATURES = HERE / "casing.features.json"
"""Where the underside features (holes, slot, emboss, ribs) are."""
CASING_MASS_KG = 1.19
"""The mass the paper's Table I implies (every 3P row sums to m·g + 18 N)."""


def casing_features() -> dict[str, Any]:
    """The feature positions written by ``build_casing``."""
    data: dict[str, Any] = json.loads(CASING_FEATURES.read_text())
    return data
