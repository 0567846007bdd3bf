"""Balloon-hand catalogue: the suction cup and the module it sits on."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

from vacfix.errors import CupModelError


@dataclass(frozen=True)
class CupModel:
    """One balloon-hand module: the cup, its actuator and its magnetic base."""

    name: str
    """Catalogue name."""
    radius_mm: float
    """Suction radius r of the cup (mm)."""
    f_max_n: float
    """Suction limit: the largest pull one cup holds (N)."""
    footprint_mm: float = 60.0
    """Smallest centre-to-centre XY distance between two modules (mm)."""
    base_height_mm: float = 80.0
    """Height of the cup's contact face above the table at zero extension (mm)."""
    stroke_mm: float = 50.0
    """Actuator stroke: extensions from 0 to this are reachable (mm)."""
    base_size_mm: float = 50.0
    """Side of the square magnetic base, for the cell sheet (mm)."""
    stiffness_normal_n_mm: float = 2.0
    """Area model: normal stiffness of the compressed balloon (N/mm)."""
    stiffness_tangential_n_mm: float = 1.0
    """Area model: tangential (shear) stiffness of the balloon (N/mm)."""

    def __post_init__(self) -> None:
        for key in ("radius_mm", "f_max_n", "footprint_mm", "base_size_mm", "stiffness_normal_n_mm", "stiffness_tangential_n_mm"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise CupModelError(f"cup model {self.name!r}: {key} must be a positive number, got {value!r}")
        for key in ("base_height_mm", "stroke_mm"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise CupModelError(f"cup model {self.name!r}: {key} must be a number >= 0, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view."""
        return asdict(self)


SGB10 = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7)
"""CONVUM SGB-10 as in the paper: r = 8.7 mm, f_max = 5.7 N. The module
dimensions (footprint = the paper's 60 mm cell diagonal, 80 mm base height,
50 mm stroke, 50 mm base) and the stiffnesses are assumptions to be replaced
by the user's own catalogue file where they differ."""

CATALOGUE: dict[str, CupModel] = {"sgb10": SGB10}


def load_cup(spec: str | Path | CupModel) -> CupModel:
    """A catalogue entry by name, or the first entry of a user's YAML file.

    The YAML file holds either one mapping with the :class:`CupModel` fields,
    or ``cups: [ {...}, ... ]`` (the first is used).
    """
    if isinstance(spec, CupModel):
        return spec
    key = str(spec)
    if key.lower() in CATALOGUE:
        return CATALOGUE[key.lower()]
    p = Path(key)
    if p.suffix.lower() not in (".yaml", ".yml", ".json") or not p.exists():
        raise CupModelError(
            f"unknown cup model {key!r}: use one of {', '.join(sorted(CATALOGUE))} "
            "or the path of a YAML file with name, radius_mm and f_max_n"
        )
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise CupModelError(f"cup file '{p}' cannot be read: {str(exc).splitlines()[0]}") from None
    if isinstance(data, dict) and "cups" in data:
        data = (data["cups"] or [None])[0]
    if not isinstance(data, dict):
        raise CupModelError(f"cup file '{p}': expected a mapping with name, radius_mm and f_max_n")
    fields = set(CupModel.__dataclass_fields__)
    unknown = sorted(set(data) - fields)
    if unknown:
        raise CupModelError(f"cup file '{p}': unknown keys {unknown}; valid keys are {sorted(fields)}")
    missing = [k for k in ("radius_mm", "f_max_n") if k not in data]
    if missing:
        raise CupModelError(f"cup file '{p}': missing {missing}")
    data.setdefault("name", p.stem)
    try:
        return CupModel(**data)
    except TypeError as exc:
        raise CupModelError(f"cup file '{p}': {exc}") from None
