"""Balloon-hand catalogue: the suction cup and the module it sits on."""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from vacfix.errors import CupModelError
from vacfix.inputs.files import MAX_TEXT_BYTES, read_text
from vacfix.inputs.safeyaml import check_keys, did_you_mean, number, parse_text, short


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
    stiffness_normal_n_mm: float = 30.0
    """The judge's (and MuJoCo's) normal stiffness of one compressed balloon (N/mm); assumed: a
    balloon the tool has fully compressed, as the paper observes. Measure yours."""
    stiffness_tangential_n_mm: float = 15.0
    """Its tangential (shear) stiffness (N/mm); assumed, half the normal one."""
    module: dict[str, Any] | None = field(default=None, compare=False, hash=False)
    """The cup file's ``module:`` section (column and base solids, see
    :func:`vacfix.access.module_for_cup`, which checks it); None: SGB-10's."""

    def __post_init__(self) -> None:
        for key in ("radius_mm", "f_max_n", "footprint_mm", "base_size_mm", "stiffness_normal_n_mm", "stiffness_tangential_n_mm"):
            value = getattr(self, key)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise CupModelError(f"cup model {self.name!r}: {key} must be a positive number, got {value!r}")
        for key in ("base_height_mm", "stroke_mm"):
            value = getattr(self, key)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise CupModelError(f"cup model {self.name!r}: {key} must be a number >= 0, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view."""
        return asdict(self)


SGB10 = CupModel(name="sgb10", radius_mm=8.7, f_max_n=5.7)
"""CONVUM SGB-10 as in the paper: r = 8.7 mm, f_max = 5.7 N. The module
dimensions (footprint = the paper's 60 mm cell diagonal, 80 mm base height,
50 mm stroke, 50 mm base) and the stiffnesses (30 N/mm normal, 15 N/mm tangential: a
compressed balloon) are assumptions to be replaced by the user's own catalogue file where
they differ (docs/judge.md)."""

CATALOGUE: dict[str, CupModel] = {"sgb10": SGB10}


CUP_FILE_KEYS = tuple(CupModel.__dataclass_fields__)
NUMBER_KEYS = tuple(k for k in CUP_FILE_KEYS if k not in ("name", "module"))
LIMITS: dict[str, tuple[float, float, bool]] = {
    "radius_mm": (0.0, 500.0, True),
    "f_max_n": (0.0, 1e5, True),
    "footprint_mm": (0.0, 1e4, True),
    "base_height_mm": (0.0, 1e4, False),
    "stroke_mm": (0.0, 1e4, False),
    "base_size_mm": (0.0, 1e4, True),
    "stiffness_normal_n_mm": (0.0, 1e6, True),
    "stiffness_tangential_n_mm": (0.0, 1e6, True),
}
"""Per numeric field: (low, high, low is exclusive)."""


def _is_file_spec(key: str) -> bool:
    return Path(key).suffix.lower() in (".yaml", ".yml", ".json") or "/" in key or os.sep in key


def load_cup(spec: str | Path | CupModel) -> CupModel:
    """A catalogue entry by name, or the first entry of a user's YAML/JSON file.

    The file holds either one mapping with the :class:`CupModel` fields, or
    ``cups: [ {...}, ... ]`` (the first is used). Unknown keys, booleans or
    text for numbers, and values out of range are errors naming the field.

    Raises:
        CupModelError: naming the file, the field and the fix.
    """
    if isinstance(spec, CupModel):
        return spec
    key = str(spec)
    if key.lower() in CATALOGUE:
        return CATALOGUE[key.lower()]
    if not _is_file_spec(key) and not Path(key).exists():
        raise CupModelError(
            f"unknown cup model {key!r}{did_you_mean(key.lower(), CATALOGUE)}: use one of {', '.join(sorted(CATALOGUE))} "
            "or the path of a YAML file with name, radius_mm and f_max_n"
        )
    p = Path(key)
    text = read_text(p, "cup file", "--cup", CupModelError, MAX_TEXT_BYTES)
    data = parse_text(text, f"cup file '{p}'", "json" if p.suffix.lower() == ".json" else "yaml", CupModelError)
    return cup_from_dict(data, f"cup file '{p}'", default_name=p.stem)


def cup_from_dict(data: Any, source: str, default_name: str = "cup") -> CupModel:
    """Validate parsed cup data (one mapping, or ``cups: [...]``) into a :class:`CupModel`."""
    if isinstance(data, dict) and "cups" in data:
        check_keys(data, ("cups",), source, CupModelError)
        cups = data["cups"]
        if not isinstance(cups, list) or not cups:
            raise CupModelError(f"{source}: 'cups' must be a non-empty list of mappings, got {short(cups)}")
        data = cups[0]
        source = f"{source}, cups entry 0"
    if not isinstance(data, dict):
        raise CupModelError(f"{source}: expected a mapping with name, radius_mm and f_max_n, got {short(data)}")
    check_keys(data, CUP_FILE_KEYS, source, CupModelError)
    missing = [k for k in ("radius_mm", "f_max_n") if k not in data]
    if missing:
        raise CupModelError(f"{source}: missing {', '.join(missing)}: give the cup's suction radius (mm) and limit (N)")
    name = data.get("name", default_name)
    if not isinstance(name, (str, int)) or isinstance(name, bool) or not str(name).strip():
        raise CupModelError(f"{source}: name must be text, got {short(name)}")
    values: dict[str, Any] = {"name": str(name).strip()}
    for field_name, value in data.items():
        if field_name in ("name", "module"):
            continue
        lo, hi, lo_open = LIMITS[field_name]
        values[field_name] = number(value, source, field_name, CupModelError, lo=lo, hi=hi, lo_open=lo_open)
    module = data.get("module")
    if module is not None and not isinstance(module, dict):
        raise CupModelError(f"{source}: 'module' must be a mapping (column and base sizes, docs/access.md), got {short(module)}")
    # The section's keys and values are checked where the solids are built (vacfix.access.module_for_cup),
    # before any work: inputs/ knows nothing of the module's geometry.
    return CupModel(**values, module=None if module is None else dict(module))
