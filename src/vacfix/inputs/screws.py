"""Screw annotation files: YAML, JSON or CSV.

YAML/JSON::

    mass_kg: 1.19            # optional: the part's mass, used when --mass is absent
    screws:
      - id: "0"
        position: [x, y, z]  # mm, screw head centre, posed frame
        axis: [0, 0, -1]     # direction the tool pushes; default -Z
        torque: 0.0          # N·mm about axis; default 0

CSV: a header row with ``id,x,y,z`` and optionally ``ax,ay,az`` and ``torque``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from vacfix.errors import ScrewFileError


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


def _vector(value: Any, where: str, what: str, fix: str) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ScrewFileError(f"{where}: {what} must be three numbers, got {value!r}: {fix}") from None
    if arr.shape != (3,):
        raise ScrewFileError(f"{where}: {what} must be three numbers, got {value!r}: {fix}")
    if not np.all(np.isfinite(arr)):
        raise ScrewFileError(f"{where}: {what} has a NaN or infinite value {value!r}: {fix}")
    return arr


def make_screw(entry: Any, where: str) -> Screw:
    """Validate one entry (a mapping) into a :class:`Screw`; ``where`` names it in errors."""
    if not isinstance(entry, dict):
        raise ScrewFileError(f"{where}: expected a mapping with id and position, got {entry!r}")
    if "position" not in entry:
        raise ScrewFileError(f"{where}: missing 'position': give [x, y, z] in mm")
    if "id" not in entry or entry["id"] is None or str(entry["id"]).strip() == "":
        raise ScrewFileError(f"{where}: missing 'id': give each screw a unique name")
    sid = str(entry["id"])
    pos = _vector(entry["position"], where, "position", "give [x, y, z] in mm")
    axis = _vector(entry.get("axis", [0.0, 0.0, -1.0]), where, "axis", "give the push direction, e.g. [0, 0, -1]")
    norm = float(np.linalg.norm(axis))
    if norm < 1e-9:
        raise ScrewFileError(f"{where}: axis is the zero vector: give the push direction, e.g. [0, 0, -1]")
    torque_raw = entry.get("torque", 0.0)
    try:
        torque = float(torque_raw if torque_raw is not None else 0.0)
    except (TypeError, ValueError):
        raise ScrewFileError(f"{where}: torque must be a number (N·mm), got {torque_raw!r}") from None
    if not math.isfinite(torque):
        raise ScrewFileError(f"{where}: torque must be finite (N·mm), got {torque_raw!r}")
    return Screw(id=sid, position=pos, axis=axis / norm, torque=torque)


def _parse_csv(text: str, source: str) -> dict[str, Any]:
    reader = csv.DictReader(io.StringIO(text))
    fields = [f.strip().lower() for f in (reader.fieldnames or [])]
    need = {"id", "x", "y", "z"}
    if not need.issubset(fields):
        raise ScrewFileError(f"{source}: a CSV screw file needs the header columns id,x,y,z (optional ax,ay,az,torque)")
    screws = []
    for row in reader:
        row = {k.strip().lower(): (v.strip() if isinstance(v, str) else v) for k, v in row.items() if k}
        entry: dict[str, Any] = {"id": row.get("id"), "position": [row.get("x"), row.get("y"), row.get("z")]}
        if row.get("ax") not in (None, ""):
            entry["axis"] = [row.get("ax"), row.get("ay"), row.get("az")]
        if row.get("torque") not in (None, ""):
            entry["torque"] = row.get("torque")
        screws.append(entry)
    return {"screws": screws}


def load_screws(path: str | Path) -> ScrewFile:
    """Read and validate a screw file (YAML, JSON or CSV by extension).

    Raises:
        ScrewFileError: naming the file, the entry and the fix.
    """
    p = Path(path)
    if not p.exists():
        raise ScrewFileError(f"screw file '{p}' not found: check the path given to --screws")
    if p.is_dir():
        raise ScrewFileError(f"'{p}' is a folder: --screws takes a YAML, JSON or CSV file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScrewFileError(f"cannot read screw file '{p}': {exc}") from None
    ext = p.suffix.lower()
    try:
        if ext == ".csv":
            data: Any = _parse_csv(text, str(p))
        elif ext == ".json":
            data = json.loads(text)
        else:
            data = yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ScrewFileError(f"screw file '{p}' is not valid {ext.lstrip('.').upper() or 'YAML'}: {first}") from None
    return parse_screws(data, str(p))


def parse_screws(data: Any, source: str = "<screws>") -> ScrewFile:
    """Validate already-parsed screw data (a mapping with ``screws``, or a list)."""
    if isinstance(data, list):
        data = {"screws": data}
    if not isinstance(data, dict) or "screws" not in data:
        raise ScrewFileError(f"screw file '{source}' has no 'screws' list: see the format in the README")
    entries = data["screws"]
    if not isinstance(entries, list) or not entries:
        raise ScrewFileError(f"screw file '{source}': 'screws' must be a non-empty list")
    screws = []
    seen: dict[str, int] = {}
    for k, entry in enumerate(entries):
        where = f"screw file '{source}', entry {k}"
        if isinstance(entry, dict) and "id" in entry:
            where += f" (id {entry['id']!r})"
        screw = make_screw(entry, where)
        if screw.id in seen:
            raise ScrewFileError(
                f"{where}: duplicate id {screw.id!r} (also entry {seen[screw.id]}): give each screw a unique id"
            )
        seen[screw.id] = k
        screws.append(screw)
    mass = data.get("mass_kg")
    if mass is not None:
        try:
            mass = float(mass)
        except (TypeError, ValueError):
            raise ScrewFileError(f"screw file '{source}': mass_kg must be a number") from None
        if not (math.isfinite(mass) and mass > 0):
            raise ScrewFileError(f"screw file '{source}': mass_kg must be positive, got {mass}")
    return ScrewFile(screws=tuple(screws), mass_kg=mass, source=source)
