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

The files are read here; the types (:class:`PartSpec`, :class:`Catalog`) are in
:mod:`vacfix.batch.parts` and a row's checks in :mod:`vacfix.batch.rows`, their
names importable from here too.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from vacfix.batch.parts import (
    PARAM_KEYS,
    PART_KEYS,
    RESERVED,
    UNITS,
    UP_AXES,
    Catalog,
    CatalogError,
    PartSpec,
)
from vacfix.batch.rows import check_unique, folder_name, merge, row_values, spec_of
from vacfix.inputs.files import check_regular, read_text
from vacfix.inputs.safeyaml import check_keys, did_you_mean, parse_text, short

__all__ = [
    "MAX_PARTS",
    "MESH_EXTENSIONS",
    "PARAM_KEYS",
    "PART_KEYS",
    "RESERVED",
    "SCREW_SUFFIXES",
    "UNITS",
    "UP_AXES",
    "Catalog",
    "CatalogError",
    "PartSpec",
    "catalog_of",
    "folder_name",
    "load_catalog",
]

MESH_EXTENSIONS = (".stl", ".obj", ".ply", ".off", ".glb")
"""Mesh files a folder catalogue picks up."""
SCREW_SUFFIXES = (".screws.yaml", ".screws.yml", ".screws.json", ".screws.csv")
"""A folder catalogue's screw file for ``PART.stl`` is ``PART`` + one of these."""
MAX_PARTS = 100_000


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
    parts = [spec_of(values, where) for values, where in rows]
    check_unique(parts, str(p))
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
        defaults = row_values(raw_defaults, p.parent, f"{src}, defaults", False)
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
        rows.append((merge(defaults, row_values(raw, p.parent, where, False)), where))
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
        rows.append((merge({}, row_values(raw, p.parent, where, True)), where))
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
    check_unique(parts, str(folder))
    return Catalog(source=str(folder), parts=tuple(parts), warnings=warnings)


def catalog_of(catalog: str | Path | Catalog | Iterable[PartSpec]) -> Catalog:
    """A Catalog from a path, a Catalog, or PartSpecs."""
    if isinstance(catalog, Catalog):
        return catalog
    if isinstance(catalog, (str, Path)):
        return load_catalog(catalog)
    parts = list(catalog)
    check_unique(parts, "<parts>")
    return Catalog(source="<parts>", parts=tuple(parts))
