"""The parts of a batch as the driver and the workers see them: :class:`PartSpec`, :class:`Catalog`, :class:`CatalogError`.

The catalogue's formats and how they are read are in :mod:`vacfix.batch.catalog`;
these types are importable from there too.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any

from vacfix.config import Config
from vacfix.errors import ConfigError

UNITS = ("mm", "m", "in", "cm")
UP_AXES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
PART_KEYS = ("name", "mesh", "screws", "cup", "mass_kg", "units", "up", "com", "transform", "density_g_cm3")
"""A row's keys besides the parameters (the vacfix.Config fields)."""
PARAM_KEYS = tuple(f.name for f in dataclasses.fields(Config) if f.name != "extra")
"""Per-part parameters: every :class:`vacfix.Config` field."""
RESERVED = ("batch.json", "summary.csv", "index.html")
"""Names a part's folder may not take (the batch's own files)."""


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
