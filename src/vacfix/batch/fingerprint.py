"""A part's inputs hash: whether its folder is up to date, and the part.json that records it.

The hash covers everything that changes a plan's folder: the mesh file's bytes, the screw
file's bytes, the cup (the catalogue entry's values, or the cup file's bytes), the pose and
mass (units, up, transform, mass, COM, density), every parameter of :class:`vacfix.Config`
(after the part's own values), whether the report is drawn, and the vacfix version. A part
whose folder's ``part.json`` holds the same hash is skipped. The worker computes it (it is the
one that reads the mesh), so a cluster's client never needs the mesh files.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vacfix.config import Config
from vacfix.errors import MeshError, PlanFileError, ScrewFileError

PART_FILE = "part.json"
"""The batch's record in each part folder: the inputs hash and how the part was planned."""
PART_SCHEMA = "vacfix.batch-part"
PART_SCHEMA_VERSION = 1
_CHUNK = 1 << 20


def file_sha256(path: str | Path, what: str, error: type[Exception]) -> str:
    """SHA-256 of a file's bytes, read in chunks (``error`` naming the file when it cannot be read)."""
    from vacfix.inputs.files import check_regular

    p = check_regular(path, what, "the catalogue", error,  # type: ignore[arg-type]
                      missing=f"{what} '{path}' not found: check the path in the catalogue (relative paths are from the "
                              "catalogue's folder; on a cluster every worker reads it at this path)")
    h = hashlib.sha256()
    try:
        with open(p, "rb") as fh:
            while chunk := fh.read(_CHUNK):
                h.update(chunk)
    except OSError as exc:
        raise error(f"cannot read {what} '{p}': {exc.strerror}") from None
    return h.hexdigest()


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True, default=str)


def _digest(value: Any) -> str:
    return hashlib.sha256(_canonical(value).encode()).hexdigest()


@dataclass(frozen=True)
class Fingerprint:
    """The inputs hash of one part and what went into it."""

    sha256: str
    """The hash of all components."""
    components: dict[str, Any]
    """Each input's own hash or value (mesh, screws, cup, pose, config, report, vacfix)."""

    def changed(self, previous: dict[str, Any] | None) -> list[str]:
        """Which components differ from a previous record's (for people: why a part is planned again)."""
        if not previous:
            return []
        out = [k for k in self.components if k != "config" and previous.get(k) != self.components[k]]
        old, new = previous.get("config"), self.components.get("config")
        if isinstance(old, dict) and isinstance(new, dict):
            out += sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        elif old != new:
            out.append("config")
        return out


def fingerprint(mesh: str, screws: str | None, cup: str, pose: dict[str, Any], config: Config, report: bool) -> Fingerprint:
    """The inputs hash of a part (reads the mesh, screw and cup files).

    Raises:
        MeshError, ScrewFileError, CupModelError: a file cannot be read (the part fails).
    """
    from vacfix import __version__
    from vacfix.inputs.cups import load_cup

    cup_model = load_cup(cup)
    components: dict[str, Any] = {
        "vacfix": __version__,
        "mesh": file_sha256(mesh, "mesh file", MeshError),
        "screws": file_sha256(screws, "screw file", ScrewFileError) if screws else None,
        "cup": _digest(cup_model.to_dict()),
        "pose": {k: (list(v) if isinstance(v, tuple) else v) for k, v in sorted(pose.items())},
        "config": {k: v for k, v in config.to_dict().items() if k != "extra"},
        "report": bool(report),
    }
    return Fingerprint(sha256=_digest(components), components=components)


def part_record(name: str, fp: Fingerprint, *, exit_code: int, time_s: float, peak_rss_mb: float, worker: str,
                finished_utc: str, timings: dict[str, float], message: str = "") -> dict[str, Any]:
    """part.json's content."""
    return {
        "schema": PART_SCHEMA,
        "schema_version": PART_SCHEMA_VERSION,
        "name": name,
        "inputs_sha256": fp.sha256,
        "inputs": fp.components,
        "exit_code": exit_code,
        "message": message,
        "time_s": round(time_s, 3),
        "peak_rss_mb": round(peak_rss_mb, 1),
        "worker": worker,
        "finished_utc": finished_utc,
        "timings_s": {k: round(v, 3) for k, v in timings.items()},
    }


@dataclass(frozen=True)
class PartFile:
    """A part folder's part.json, checked."""

    name: str
    inputs_sha256: str
    inputs: dict[str, Any]
    exit_code: int
    time_s: float
    peak_rss_mb: float
    worker: str
    finished_utc: str
    message: str = ""
    """The plan's headline when it was planned."""


def read_part_file(folder: Path) -> PartFile:
    """The part.json of a part folder.

    Raises:
        PlanFileError: missing, not JSON, or not a batch part record.
    """
    path = folder / PART_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PlanFileError(f"'{path}' not found: the folder was not written by vacfix batch") from None
    except (OSError, ValueError) as exc:
        raise PlanFileError(f"'{path}' cannot be read ({exc}): the part is planned again") from None
    if not isinstance(data, dict) or data.get("schema") != PART_SCHEMA or data.get("schema_version") != PART_SCHEMA_VERSION:
        raise PlanFileError(f"'{path}' is not a vacfix batch part record (schema {PART_SCHEMA} {PART_SCHEMA_VERSION})")
    try:
        return PartFile(name=str(data["name"]), inputs_sha256=str(data["inputs_sha256"]), inputs=dict(data["inputs"]),
                        exit_code=int(data["exit_code"]), time_s=float(data["time_s"]), peak_rss_mb=float(data["peak_rss_mb"]),
                        worker=str(data.get("worker", "")), finished_utc=str(data.get("finished_utc", "")),
                        message=str(data.get("message", "")))
    except (KeyError, TypeError, ValueError) as exc:
        raise PlanFileError(f"'{path}': field {exc} is missing or of the wrong type") from None
