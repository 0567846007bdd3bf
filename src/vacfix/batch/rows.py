"""One catalogue row checked: each value read as its field's type, the part's folder name, the PartSpec.

YAML rows come as typed values, CSV rows as text; both go through :func:`row_values`,
whose :class:`~vacfix.batch.parts.CatalogError` names the file, the row and the field.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from vacfix.batch.parts import PARAM_KEYS, PART_KEYS, RESERVED, UNITS, UP_AXES, CatalogError, PartSpec
from vacfix.config import Config
from vacfix.errors import ConfigError
from vacfix.inputs.safeyaml import check_keys, number, short

_FOLDER_NAME = re.compile(r"[^A-Za-z0-9._+-]+")
_DEFAULTS = Config()
"""The defaults of every parameter: their types say how a row's value is read."""


def _kind(name: str) -> str:
    """'float', 'int', 'bool', 'str' or 'float?' (may be None): how a parameter's value is read."""
    if name in ("footprint_mm", "table_z_mm"):
        return "float?"
    value = getattr(_DEFAULTS, name)
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    return "str"


def _from_text(text: str, kind: str, where: str, key: str) -> Any:
    """A CSV cell as the parameter's type."""
    t = text.strip()
    if kind == "bool":
        low = t.lower()
        if low in ("true", "yes", "1", "on"):
            return True
        if low in ("false", "no", "0", "off"):
            return False
        raise CatalogError(f"{where}: {key} must be true or false, got {short(text)}")
    if kind == "str":
        return t
    try:
        v = float(t)
    except ValueError:
        raise CatalogError(f"{where}: {key} must be a number, got {short(text)}") from None
    return v


def _param(value: Any, key: str, where: str, from_csv: bool) -> Any:
    """A Config field's value, checked for its type."""
    kind = _kind(key)
    if from_csv and isinstance(value, str):
        value = _from_text(value, kind.rstrip("?"), where, key)
    if kind == "bool":
        if not isinstance(value, bool):
            raise CatalogError(f"{where}: {key} must be true or false, got {short(value)}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise CatalogError(f"{where}: {key} must be text, got {short(value)}")
        return value
    if value is None and kind == "float?":
        return None
    v = number(value, where, key, CatalogError)
    if kind == "int":
        if not float(v).is_integer():
            raise CatalogError(f"{where}: {key} must be a whole number, got {v:g}")
        return int(v)
    return v


def _numbers(value: Any, n: int, where: str, key: str, what: str) -> tuple[float, ...]:
    """n finite numbers from a list (YAML) or a string "x,y,z" / "x y z" (CSV)."""
    if isinstance(value, str):
        parts = [p for p in re.split(r"[,;\s]+", value.strip()) if p]
        try:
            value = [float(p) for p in parts]
        except ValueError:
            raise CatalogError(f"{where}: {key} must be {n} numbers ({what}), got {short(value)}") from None
    if isinstance(value, list) and n == 16 and len(value) == 4 and all(isinstance(r, list) for r in value):
        value = [v for r in value for v in r]  # a 4x4 matrix as rows
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise CatalogError(f"{where}: {key} must be {n} numbers ({what}), got {short(value)}")
    return tuple(number(v, where, f"{key}[{k}]", CatalogError, lo=-1e6, hi=1e6) for k, v in enumerate(value))


def _path(value: Any, base: Path, where: str, key: str) -> str:
    """An absolute path (relative ones from the catalogue's folder)."""
    if not isinstance(value, str) or not value.strip():
        raise CatalogError(f"{where}: {key} must be a file path, got {short(value)}")
    p = Path(os.path.expanduser(value.strip()))
    return os.path.abspath(p if p.is_absolute() else base / p)


def folder_name(name: str) -> str:
    """The part's folder: its name with anything but letters, digits and ``._+-`` as '_'."""
    safe = _FOLDER_NAME.sub("_", name.strip())[:100].lstrip(".")
    return safe or "_"


def row_values(raw: dict[str, Any], base: Path, where: str, from_csv: bool) -> dict[str, Any]:
    """A row's checked values (keys as in PartSpec; parameters under 'params')."""
    check_keys(raw, PART_KEYS + PARAM_KEYS, where, CatalogError)
    out: dict[str, Any] = {}
    params: dict[str, Any] = {}
    for key, value in raw.items():
        if from_csv and isinstance(value, str) and not value.strip():
            continue  # an empty cell: not given
        if value is None and key not in ("footprint_mm", "table_z_mm"):
            continue
        if key == "name":
            if not isinstance(value, (str, int)) or isinstance(value, bool) or not str(value).strip():
                raise CatalogError(f"{where}: name must be text, got {short(value)}")
            out["name"] = str(value).strip()
        elif key in ("mesh", "screws"):
            out[key] = _path(value, base, where, key)
        elif key == "cup":
            if not isinstance(value, str) or not value.strip():
                raise CatalogError(f"{where}: cup must be a catalogue name (sgb10) or a cup file's path, got {short(value)}")
            v = value.strip()
            looks_like_file = Path(v).suffix.lower() in (".yaml", ".yml", ".json") or "/" in v or os.sep in v
            out["cup"] = _path(v, base, where, key) if looks_like_file else v
        elif key == "mass_kg":
            out[key] = number(float(value) if from_csv and _is_float(value) else value, where, key, CatalogError,
                              lo=0, lo_open=True, hi=1e4, unit="kg", fix="give the part's mass in kg")
        elif key == "density_g_cm3":
            out[key] = number(float(value) if from_csv and _is_float(value) else value, where, key, CatalogError,
                              lo=0, lo_open=True, hi=100, unit="g/cm³", fix="e.g. 1.05 for ABS")
        elif key == "units":
            if value not in UNITS:
                raise CatalogError(f"{where}: units must be one of {', '.join(UNITS)}, got {short(value)}")
            out[key] = value
        elif key == "up":
            axis = str(value).strip().upper() if isinstance(value, str) else value
            axis = axis if not isinstance(axis, str) or axis[:1] in "+-" else "+" + axis
            if axis not in UP_AXES:
                raise CatalogError(f"{where}: up must be one of {' '.join(UP_AXES)} (which of the file's axes points up), "
                                   f"got {short(value)}")
            out[key] = axis
        elif key == "com":
            out[key] = _numbers(value, 3, where, key, "X, Y, Z in mm, posed frame")
        elif key == "transform":
            out[key] = _numbers(value, 16, where, key, "a 4x4 matrix, row-major")
        else:
            params[key] = _param(value, key, where, from_csv)
    if params:
        try:
            _DEFAULTS.replace(**params)
        except (ConfigError, TypeError) as exc:
            raise CatalogError(f"{where}: {exc}: fix the value in the catalogue") from None
    out["params"] = params
    return out


def _is_float(value: Any) -> bool:
    if not isinstance(value, str):
        return False
    try:
        float(value)
    except ValueError:
        return False
    return True


def spec_of(values: dict[str, Any], where: str) -> PartSpec:
    """The PartSpec of a checked row (CatalogError when it names no mesh)."""
    if "mesh" not in values:
        raise CatalogError(f"{where}: no mesh: give each part its mesh file (mesh: path/to/part.stl)")
    name = values.get("name") or Path(values["mesh"]).stem
    params = tuple(sorted(values["params"].items()))
    kw = {k: values[k] for k in ("cup", "mass_kg", "units", "up", "com", "transform", "density_g_cm3") if k in values}
    return PartSpec(name=name, folder=folder_name(name), mesh=values["mesh"], screws=values.get("screws"),
                    where=f"{where} ({short(name)})", params=params, **kw)


def merge(defaults: dict[str, Any], row: dict[str, Any]) -> dict[str, Any]:
    """A row over the catalogue's defaults (the row's own values and parameters win)."""
    out = {**defaults, **row}
    out["params"] = {**defaults.get("params", {}), **row.get("params", {})}
    return out


def check_unique(parts: list[PartSpec], source: str) -> None:
    """CatalogError if two parts would share a folder, or one would take a name of the batch's own files."""
    seen: dict[str, PartSpec] = {}
    for p in parts:
        key = p.folder.lower()  # case-insensitive file systems would merge them
        if key in seen:
            other = seen[key]
            same = "the name" if other.name == p.name else f"the folder name '{p.folder}'"
            raise CatalogError(f"{p.where} and {other.where} share {same}: give each part of '{source}' its own name")
        if key in RESERVED:
            raise CatalogError(f"{p.where}: the name '{p.name}' is taken by the batch's own {p.folder}: rename the part")
        seen[key] = p
