"""Screw annotation files: YAML, JSON or CSV.

YAML/JSON::

    mass_kg: 1.19            # optional: the part's mass, used when --mass is absent
    screws:
      - id: "0"
        position: [x, y, z]  # mm, screw head centre, posed frame
        axis: [0, 0, -1]     # direction the tool pushes; default -Z
        torque: 0.0          # N·mm about axis; default 0

CSV: a header row with ``id,x,y,z`` and optionally ``ax,ay,az`` and
``torque``; commas, semicolons or tabs between values (with semicolons or
tabs, a decimal comma is read as a decimal point); a byte-order mark is fine.

Every field is checked before anything is planned: unknown keys are errors
(with the nearest known key suggested), booleans and text are not numbers,
every number is finite and in range, ids are short printable text, and a
file holds at most :data:`MAX_SCREWS` screws (:data:`~vacfix.inputs.files.MAX_TEXT_BYTES`
bytes). A mass outside :data:`MASS_PLAUSIBLE_KG` draws a warning.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ScrewFileError
from vacfix.inputs.files import MAX_TEXT_BYTES, read_text
from vacfix.inputs.safeyaml import check_keys, closest, did_you_mean, number, parse_text, short, vector

MAX_SCREWS = 1000
"""Most screws in one file (each screw is judged for every configuration kept)."""
MANY_SCREWS = 50
"""Above this many screws, a warning says the plan will take minutes."""
COORD_LIMIT_MM = 1e6
"""Largest magnitude of a position or axis component (1 km)."""
TORQUE_LIMIT_NMM = 1e7
"""Largest tool torque magnitude (10 kN·m)."""
MASS_LIMIT_KG = 1e4
"""Largest mass accepted at all."""
MASS_PLAUSIBLE_KG = (0.005, 50.0)
"""Masses outside this range (kg) draw a warning: is the unit kg?"""
ID_MAX_CHARS = 100
"""Longest screw id."""

TOP_KEYS = ("screws", "mass_kg")
ENTRY_KEYS = ("id", "position", "axis", "torque")
CSV_COLUMNS = ("id", "x", "y", "z", "ax", "ay", "az", "torque")


@dataclass(frozen=True)
class Screw:
    """One screw the tool presses on."""

    id: str
    """Unique name of the screw."""
    position: NDArray[np.float64]
    """(3,) mm, screw head centre, posed frame."""
    axis: NDArray[np.float64]
    """(3,) unit vector, the direction the tool pushes."""
    torque: float = 0.0
    """Tool torque about ``axis`` (N·mm, right-hand rule)."""

    def __post_init__(self) -> None:
        if self.position.shape != (3,) or not np.all(np.isfinite(self.position)):
            raise ScrewFileError(f"screw {self.id!r}: position must be three finite numbers")
        norm = float(np.linalg.norm(self.axis)) if self.axis.shape == (3,) else 0.0
        if not (math.isfinite(norm) and abs(norm - 1.0) < 1e-9):
            raise ScrewFileError(f"screw {self.id!r}: axis must be a unit vector")
        if not math.isfinite(self.torque):
            raise ScrewFileError(f"screw {self.id!r}: torque must be a finite number")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view."""
        return {
            "id": self.id,
            "position": [float(v) for v in self.position],
            "axis": [float(v) for v in self.axis],
            "torque": float(self.torque),
        }


@dataclass(frozen=True)
class ScrewFile:
    """The contents of a screw annotation file."""

    screws: tuple[Screw, ...]
    """The screws, in file order."""
    mass_kg: float | None = None
    """Optional part mass stated in the file."""
    source: str = ""
    """Path it was read from."""
    warnings: tuple[str, ...] = ()
    """Things the user should know (an implausible mass, a long run ahead)."""


def mass_warning(mass_kg: float, where: str) -> str | None:
    """A warning for a mass outside :data:`MASS_PLAUSIBLE_KG`, else None."""
    lo, hi = MASS_PLAUSIBLE_KG
    if mass_kg < lo or mass_kg > hi:
        return (f"{where} is {mass_kg:g} kg, which is implausible for a part on balloon hands "
                f"({lo:g}-{hi:g} kg): is it in kg?")
    return None


def _screw_id(value: Any, where: str) -> str:
    if value is None or isinstance(value, bool) or not isinstance(value, (str, int)):
        raise ScrewFileError(f"{where}: id must be text or a whole number, got {short(value)}: give each screw a unique name")
    sid = str(value).strip()
    if not sid:
        raise ScrewFileError(f"{where}: missing 'id': give each screw a unique name")
    if len(sid) > ID_MAX_CHARS:
        raise ScrewFileError(f"{where}: id is {len(sid)} characters long (at most {ID_MAX_CHARS}): give a shorter name")
    if any(not ch.isprintable() for ch in sid):
        raise ScrewFileError(f"{where}: id {short(sid)} holds a line break or control character: give a one-line name")
    return sid


def make_screw(entry: Any, where: str) -> Screw:
    """Validate one entry (a mapping) into a :class:`Screw`; ``where`` names it in errors."""
    if not isinstance(entry, dict):
        raise ScrewFileError(f"{where}: expected a mapping with id and position, got {short(entry)}")
    check_keys(entry, ENTRY_KEYS, where, ScrewFileError)
    if "position" not in entry:
        raise ScrewFileError(f"{where}: missing 'position': give [x, y, z] in mm")
    if "id" not in entry:
        raise ScrewFileError(f"{where}: missing 'id': give each screw a unique name")
    sid = _screw_id(entry["id"], where)
    pos = _vector(entry["position"], where, "position", "give [x, y, z] in mm")
    axis = _vector(entry["axis"] if entry.get("axis") is not None else [0.0, 0.0, -1.0], where, "axis",
                   "give the push direction, e.g. [0, 0, -1]")
    norm = float(np.linalg.norm(axis))
    if norm < 1e-9:
        raise ScrewFileError(f"{where}: axis is the zero vector: give the push direction, e.g. [0, 0, -1]")
    torque_raw = entry.get("torque")
    torque = 0.0 if torque_raw is None else _torque(torque_raw, where)
    return Screw(id=sid, position=pos, axis=axis / norm, torque=torque)


def _vector(value: Any, where: str, what: str, fix: str) -> NDArray[np.float64]:
    if isinstance(value, (list, tuple)) and len(value) == 3 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        if not all(math.isfinite(float(v)) for v in value):
            raise ScrewFileError(f"{where}: {what} has a NaN or infinite value {short(list(value))}: {fix}")
    if isinstance(value, (list, tuple)) and len(value) != 3:
        raise ScrewFileError(f"{where}: {what} must be three numbers, got {short(value)}: {fix}")
    return np.array(vector(value, where, what, ScrewFileError, limit=COORD_LIMIT_MM, fix=fix), dtype=np.float64)


def _torque(value: Any, where: str) -> float:
    if isinstance(value, float) and not math.isfinite(value):
        raise ScrewFileError(f"{where}: torque must be finite (N·mm), got {short(value)}")
    return number(value, where, "torque", ScrewFileError, lo=-TORQUE_LIMIT_NMM, hi=TORQUE_LIMIT_NMM, unit="N·mm",
                  fix="give the tool torque in N·mm, or leave it out")


# --- CSV --------------------------------------------------------------------------------


def _csv_number(text: str | None, decimal_comma: bool, where: str, column: str) -> float:
    raw = (text or "").strip()
    value = raw.replace(",", ".") if decimal_comma else raw
    try:
        v = float(value)
    except ValueError:
        raise ScrewFileError(f"{where}: column {column} must be a number, got {short(raw)}") from None
    return number(v, where, column, ScrewFileError, lo=-COORD_LIMIT_MM if column != "torque" else -TORQUE_LIMIT_NMM,
                  hi=COORD_LIMIT_MM if column != "torque" else TORQUE_LIMIT_NMM)


def _parse_csv(text: str, source: str) -> dict[str, Any]:
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise ScrewFileError(f"screw file '{source}' is empty: give a header id,x,y,z and one row per screw")
    first = lines[0]
    delimiter = max((",", ";", "\t"), key=first.count) if any(d in first for d in ",;\t") else ","
    reader = csv.reader(io.StringIO("\n".join(lines)), delimiter=delimiter)
    header = [h.strip().lower() for h in next(reader)]
    for name in header:
        if name not in CSV_COLUMNS:
            if all(_is_float(h) for h in header[1:]) and len(header) >= 4:
                raise ScrewFileError(f"screw file '{source}': the first row {short(first)} is data, not a header: "
                                     "add the header row id,x,y,z (optional ax,ay,az,torque)")
            raise ScrewFileError(f"screw file '{source}': unknown column {short(name)}{did_you_mean(name, CSV_COLUMNS)} in "
                                 f"the header {short(first)}: the columns are id,x,y,z and optionally ax,ay,az,torque")
    missing = [c for c in ("id", "x", "y", "z") if c not in header]
    if missing:
        raise ScrewFileError(f"screw file '{source}': the header {short(first)} has no column {', '.join(missing)}: "
                             "a CSV screw file needs the header columns id,x,y,z (optional ax,ay,az,torque)")
    if len(set(header)) != len(header):
        raise ScrewFileError(f"screw file '{source}': the header {short(first)} names a column twice")
    axis_cols = [c for c in ("ax", "ay", "az") if c in header]
    if axis_cols and len(axis_cols) != 3:
        raise ScrewFileError(f"screw file '{source}': give all three axis columns ax,ay,az, or none")
    decimal_comma = delimiter != ","
    screws: list[dict[str, Any]] = []
    for k, values in enumerate(reader):
        where = f"screw file '{source}', row {k + 1}"
        if len(values) > len(header):
            raise ScrewFileError(f"{where}: {len(values)} values but the header has {len(header)} columns: "
                                 f"quote ids that hold a '{delimiter}'")
        row = dict(zip(header, (v.strip() for v in values)))
        if len(screws) >= MAX_SCREWS:
            raise _too_many(source, len(lines) - 1)
        entry: dict[str, Any] = {
            "id": row.get("id", ""),
            "position": [_csv_number(row.get(c), decimal_comma, where, c) for c in ("x", "y", "z")],
        }
        if axis_cols and any(row.get(c, "") != "" for c in axis_cols):
            entry["axis"] = [_csv_number(row.get(c), decimal_comma, where, c) for c in axis_cols]
        if row.get("torque", "") != "":
            entry["torque"] = _csv_number(row.get("torque"), decimal_comma, where, "torque")
        screws.append(entry)
    return {"screws": screws}


def _is_float(text: str) -> bool:
    try:
        float(text.replace(",", "."))
    except ValueError:
        return False
    return True


def _too_many(source: str, n: int) -> ScrewFileError:
    return ScrewFileError(f"screw file '{source}' holds {n:,} screws; vacfix plans at most {MAX_SCREWS:,} per run "
                          "(each is judged on every configuration): split the file")


# --- files ------------------------------------------------------------------------------


def load_screws(path: str | Path) -> ScrewFile:
    """Read and validate a screw file (YAML, JSON or CSV by extension).

    Raises:
        ScrewFileError: naming the file, the entry and the fix.
    """
    p = Path(path)
    text = read_text(p, "screw file", "--screws", ScrewFileError, MAX_TEXT_BYTES)
    if not text.strip():
        raise ScrewFileError(f"screw file '{p}' is empty: see the format in the README")
    ext = p.suffix.lower()
    if ext == ".csv":
        data: Any = _parse_csv(text, str(p))
    else:
        data = parse_text(text, f"screw file '{p}'", "json" if ext == ".json" else "yaml", ScrewFileError)
    return parse_screws(data, str(p))


def parse_screws(data: Any, source: str = "<screws>") -> ScrewFile:
    """Validate already-parsed screw data (a mapping with ``screws``, or a list)."""
    if isinstance(data, list):
        data = {"screws": data}
    if not isinstance(data, dict) or "screws" not in data:
        hint = ""
        if isinstance(data, dict):
            near = next((k for k in data if closest(str(k), TOP_KEYS) == "screws"), None)
            if near is not None:
                hint = f" (it has {short(near)}: did you mean 'screws'?)"
        raise ScrewFileError(f"screw file '{source}' has no 'screws' list{hint}: see the format in the README")
    check_keys(data, TOP_KEYS, f"screw file '{source}'", ScrewFileError)
    entries = data["screws"]
    if not isinstance(entries, list) or not entries:
        raise ScrewFileError(f"screw file '{source}': 'screws' must be a non-empty list, got {short(entries)}")
    if len(entries) > MAX_SCREWS:
        raise _too_many(source, len(entries))
    screws = []
    seen: dict[str, int] = {}
    for k, entry in enumerate(entries):
        where = f"screw file '{source}', entry {k}"
        if isinstance(entry, dict) and isinstance(entry.get("id"), (str, int)) and not isinstance(entry.get("id"), bool):
            where += f" (id {short(str(entry['id']))})"
        screw = make_screw(entry, where)
        if screw.id in seen:
            raise ScrewFileError(
                f"{where}: duplicate id {screw.id!r} (also entry {seen[screw.id]}): give each screw a unique id"
            )
        seen[screw.id] = k
        screws.append(screw)
    warnings: list[str] = []
    mass = data.get("mass_kg")
    if mass is not None:
        mass = number(mass, f"screw file '{source}'", "mass_kg", ScrewFileError, lo=0.0, lo_open=True, hi=MASS_LIMIT_KG,
                      unit="kg", fix="give the part's mass in kg")
        w = mass_warning(mass, f"the mass_kg in '{source}'")
        if w:
            warnings.append(w)
    if len(screws) > MANY_SCREWS:
        warnings.append(f"{len(screws)} screws in '{source}': every screw is judged on every configuration kept, "
                        "so the plan may take minutes (about a second per screw)")
    return ScrewFile(screws=tuple(screws), mass_kg=mass, source=source, warnings=tuple(warnings))
