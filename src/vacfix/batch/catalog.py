"""A product catalogue: one row per part (YAML, CSV, or a folder of ``PART.stl`` + ``PART.screws.yaml`` pairs).

YAML::

    defaults:                 # optional, applied to every row (a row's own values win)
      time_limit_s: 2
    parts:                    # or the list of rows alone, at the top level
      - name: mouse
        mesh: meshes/mouse_bottom_shell.stl      # relative to the catalogue's folder
        screws: meshes/mouse.screws.yaml
        mass_kg: 0.1
        units: mm                                # mm | m | in | cm  [mm]
        up: +Z                                   # ±X ±Y ±Z          [+Z]
        com: [0, 0, 10]                          # posed frame, mm   [from the mesh]
        press_n: 20                              # any vacfix.Config field

CSV: a header row with the same names (``com`` as ``"x,y,z"`` or ``x y z``, ``transform`` as 16
numbers); an empty cell is "not given". A folder: every mesh file ``PART.EXT`` (EXT one of
:data:`MESH_EXTENSIONS`) beside a screw file ``PART.screws.yaml`` (``.yml``, ``.json``, ``.csv``);
the mass comes from the screw file's ``mass_kg`` or the mesh's volume.

What the table itself gets wrong (syntax, an unknown column, a bad value, two parts with one
name) is a :class:`CatalogError` naming the file, the row and the field, before any work. What a
row *points to* (a missing or broken mesh, a screw file with a bad entry) is that part's failure,
recorded when its task runs, so that one broken part does not stop the others.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vacfix.config import Config
from vacfix.errors import ConfigError
from vacfix.inputs.files import check_regular, read_text
from vacfix.inputs.safeyaml import check_keys, did_you_mean, number, parse_text, short

MESH_EXTENSIONS = (".stl", ".obj", ".ply", ".off", ".glb")
"""Mesh files a folder catalogue picks up."""
SCREW_SUFFIXES = (".screws.yaml", ".screws.yml", ".screws.json", ".screws.csv")
"""A folder catalogue's screw file for ``PART.stl`` is ``PART`` + one of these."""
UNITS = ("mm", "m", "in", "cm")
UP_AXES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
PART_KEYS = ("name", "mesh", "screws", "cup", "mass_kg", "units", "up", "com", "transform", "density_g_cm3")
"""A row's keys besides the parameters (the vacfix.Config fields)."""
PARAM_KEYS = tuple(f.name for f in dataclasses.fields(Config) if f.name != "extra")
"""Per-part parameters: every :class:`vacfix.Config` field."""
RESERVED = ("batch.json", "summary.csv", "index.html")
"""Names a part's folder may not take (the batch's own files)."""
MAX_PARTS = 100_000
_FOLDER_NAME = re.compile(r"[^A-Za-z0-9._+-]+")


class CatalogError(ConfigError):
    """The catalogue file is malformed; the message names the file, the row, the field and the fix."""


@dataclass(frozen=True)
class PartSpec:
    """One row of the catalogue: what the worker needs to plan the part (paths, not contents)."""

    name: str
    """The part's name as given (the row's ``name``, or the mesh file's stem)."""
    folder: str
    """Its folder under the batch's output folder (the name made file-name safe)."""
    mesh: str
    """Absolute path of the mesh file (read by the worker)."""
    screws: str | None
    """Absolute path of the screw file; None where a folder catalogue has none (the part fails)."""
    where: str
    """Where the row is, for messages: "catalogue 'c.yaml', part 3 ('mouse')"."""
    cup: str | None = None
    """Cup catalogue name or absolute path of a cup file; None: the run's default."""
    mass_kg: float | None = None
    units: str = "mm"
    up: str = "+Z"
    com: tuple[float, float, float] | None = None
    """(3,) mm, posed frame."""
    transform: tuple[float, ...] | None = None
    """16 numbers, row-major 4x4, posed mm frame."""
    density_g_cm3: float = 1.05
    params: tuple[tuple[str, Any], ...] = ()
    """Per-part :class:`vacfix.Config` fields (sorted by name): they override the run's parameters."""

    def config(self, base: Config) -> Config:
        """The run's parameters with this part's own values (CatalogError naming the row on a bad value)."""
        if not self.params:
            return base
        try:
            return base.replace(**dict(self.params))
        except (ConfigError, TypeError) as exc:
            raise CatalogError(f"{self.where}: {exc}: fix the value in the catalogue") from None

    @property
    def inputs(self) -> tuple[str, ...]:
        """The files the part reads (no output folder may hold one)."""
        files = [self.mesh] + ([self.screws] if self.screws else [])
        if self.cup and os.path.isabs(self.cup):
            files.append(self.cup)
        return tuple(files)


@dataclass(frozen=True)
class Catalog:
    """The parts of a batch, in catalogue order."""

    source: str
    """The catalogue file or folder."""
    parts: tuple[PartSpec, ...]
    warnings: tuple[str, ...] = field(default_factory=tuple)
    """Things the user should know (a folder's screw files without a mesh, ...)."""

    def config_of(self, base: Config) -> dict[str, Config]:
        """Every part's parameters (by folder), checked before any work."""
        return {p.folder: p.config(base) for p in self.parts}


# --- values ---------------------------------------------------------------------------------


_DEFAULTS = Config()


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
    if not isinstance(value, str) or not value.strip():
        raise CatalogError(f"{where}: {key} must be a file path, got {short(value)}")
    p = Path(os.path.expanduser(value.strip()))
    return os.path.abspath(p if p.is_absolute() else base / p)


def folder_name(name: str) -> str:
    """The part's folder: its name with anything but letters, digits and ``._+-`` as '_'."""
    safe = _FOLDER_NAME.sub("_", name.strip())[:100].lstrip(".")
    return safe or "_"


def _row(raw: dict[str, Any], base: Path, where: str, from_csv: bool) -> dict[str, Any]:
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


def _spec(values: dict[str, Any], where: str) -> PartSpec:
    if "mesh" not in values:
        raise CatalogError(f"{where}: no mesh: give each part its mesh file (mesh: path/to/part.stl)")
    name = values.get("name") or Path(values["mesh"]).stem
    params = tuple(sorted(values["params"].items()))
    kw = {k: values[k] for k in ("cup", "mass_kg", "units", "up", "com", "transform", "density_g_cm3") if k in values}
    return PartSpec(name=name, folder=folder_name(name), mesh=values["mesh"], screws=values.get("screws"),
                    where=f"{where} ({short(name)})", params=params, **kw)


def _merge(defaults: dict[str, Any], row: dict[str, Any]) -> dict[str, Any]:
    out = {**defaults, **row}
    out["params"] = {**defaults.get("params", {}), **row.get("params", {})}
    return out


def _unique(parts: list[PartSpec], source: str) -> None:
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


# --- files ----------------------------------------------------------------------------------


def load_catalog(path: str | Path) -> Catalog:
    """Read a catalogue: a YAML/JSON or CSV file, or a folder of mesh + screw-file pairs.

    Raises:
        CatalogError: naming the file, the row, the field and the fix.
    """
    p = Path(path)
    if p.is_dir():
        return _folder_catalog(p)
    check_regular(p, "catalogue", "CATALOG", CatalogError,
                  missing=f"catalogue '{p}' not found: give a YAML or CSV catalogue, or a folder of PART.stl + PART.screws.yaml")
    text = read_text(p, "catalogue", "CATALOG", CatalogError, limit=64 << 20)
    ext = p.suffix.lower()
    if ext == ".csv":
        rows = _csv_rows(text, p)
    elif ext in (".yaml", ".yml", ".json"):
        rows = _yaml_rows(text, p, ext)
    else:
        raise CatalogError(f"catalogue '{p}' has the extension '{ext or '(none)'}': give a .yaml, .yml, .json or .csv "
                           "file, or a folder of PART.stl + PART.screws.yaml pairs")
    if not rows:
        raise CatalogError(f"catalogue '{p}' lists no parts: add one row per part (mesh, screws, ...)")
    if len(rows) > MAX_PARTS:
        raise CatalogError(f"catalogue '{p}' lists {len(rows):,} parts; a batch takes at most {MAX_PARTS:,}: split it")
    parts = [_spec(values, where) for values, where in rows]
    _unique(parts, str(p))
    return Catalog(source=str(p), parts=tuple(parts))


def _yaml_rows(text: str, p: Path, ext: str) -> list[tuple[dict[str, Any], str]]:
    src = f"catalogue '{p}'"
    data = parse_text(text, src, "json" if ext == ".json" else "yaml", CatalogError)
    defaults: dict[str, Any] = {}
    if isinstance(data, dict):
        check_keys(data, ("parts", "defaults"), src, CatalogError)
        if "parts" not in data:
            raise CatalogError(f"{src} has no 'parts' list: list one mapping per part under 'parts:'")
        raw_defaults = data.get("defaults") or {}
        if not isinstance(raw_defaults, dict):
            raise CatalogError(f"{src}: 'defaults' must be a mapping of part keys and parameters, got {short(raw_defaults)}")
        for key in ("name", "mesh"):
            if key in raw_defaults:
                raise CatalogError(f"{src}, defaults: '{key}' is different for every part: give it in each row")
        defaults = _row(raw_defaults, p.parent, f"{src}, defaults", False)
        data = data["parts"]
    if not isinstance(data, list):
        raise CatalogError(f"{src}: the parts must be a list of mappings (one per part), got {short(data)}")
    rows = []
    for k, raw in enumerate(data):
        where = f"{src}, part {k + 1}"
        if isinstance(raw, str):  # a bare mesh path
            raw = {"mesh": raw}
        if not isinstance(raw, dict):
            raise CatalogError(f"{where}: expected a mapping (mesh: ..., screws: ...), got {short(raw)}")
        rows.append((_merge(defaults, _row(raw, p.parent, where, False)), where))
    return rows


def _csv_rows(text: str, p: Path) -> list[tuple[dict[str, Any], str]]:
    src = f"catalogue '{p}'"
    sample = text[:4096]
    try:
        dialect: Any = csv.Sniffer().sniff(sample, delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    reader = csv.reader(io.StringIO(text), dialect)
    try:
        table = [row for row in reader if any(c.strip() for c in row)]
    except csv.Error as exc:
        raise CatalogError(f"{src} is not valid CSV: {exc}") from None
    if not table:
        raise CatalogError(f"{src} is empty: give a header row (name,mesh,screws,mass_kg,...) and one row per part")
    header = [h.strip() for h in table[0]]
    known = PART_KEYS + PARAM_KEYS
    for k, h in enumerate(header):
        if h not in known:
            raise CatalogError(f"{src}, header column {k + 1}: unknown column {short(h)}{did_you_mean(h, known)}; "
                               f"the columns are {', '.join(PART_KEYS)} and any vacfix.Config field")
    dupes = sorted({h for h in header if header.count(h) > 1})
    if dupes:
        raise CatalogError(f"{src}: the header names {', '.join(dupes)} twice: keep one column each")
    if "mesh" not in header:
        raise CatalogError(f"{src}: no 'mesh' column: the header needs at least mesh (and screws)")
    rows = []
    for k, cells in enumerate(table[1:], start=2):
        where = f"{src}, line {k}"
        if len(cells) > len(header):
            raise CatalogError(f"{where}: {len(cells)} cells for {len(header)} columns: quote values that hold the "
                               "delimiter (\"x,y,z\")")
        raw = dict(zip(header, cells))
        rows.append((_merge({}, _row(raw, p.parent, where, True)), where))
    return rows


def _folder_catalog(folder: Path) -> Catalog:
    src = f"catalogue folder '{folder}'"
    try:
        names = sorted(os.listdir(folder))
    except OSError as exc:
        raise CatalogError(f"cannot read {src}: {exc.strerror}: check the path") from None
    lower = {n.lower(): n for n in names}
    parts: list[PartSpec] = []
    used: set[str] = set()
    for n in names:
        stem, ext = os.path.splitext(n)
        if ext.lower() not in MESH_EXTENSIONS or n.startswith(".") or not (folder / n).is_file():
            continue
        screws = next((lower[(stem + s).lower()] for s in SCREW_SUFFIXES if (stem + s).lower() in lower), None)
        if screws is not None:
            used.add(screws)
        parts.append(PartSpec(name=stem, folder=folder_name(stem), mesh=os.path.abspath(folder / n),
                              screws=os.path.abspath(folder / screws) if screws else None, where=f"{src}, '{n}'"))
    if not parts:
        raise CatalogError(f"{src} holds no mesh files ({', '.join(MESH_EXTENSIONS)}): put PART.stl + PART.screws.yaml "
                           "pairs there, or give a YAML or CSV catalogue")
    orphans = [n for n in names if n.lower().endswith(SCREW_SUFFIXES) and n not in used]
    warnings = tuple(f"{src}: '{n}' has no mesh beside it (expected {n.split('.screws.')[0]}.stl): it is not planned"
                     for n in orphans)
    _unique(parts, str(folder))
    return Catalog(source=str(folder), parts=tuple(parts), warnings=warnings)


def catalog_of(catalog: str | Path | Catalog | Iterable[PartSpec]) -> Catalog:
    """A Catalog from a path, a Catalog, or PartSpecs."""
    if isinstance(catalog, Catalog):
        return catalog
    if isinstance(catalog, (str, Path)):
        return load_catalog(catalog)
    parts = list(catalog)
    _unique(parts, "<parts>")
    return Catalog(source="<parts>", parts=tuple(parts))

