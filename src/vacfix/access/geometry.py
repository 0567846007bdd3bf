"""What a module, the table and the screwdriver occupy: the solids the collision checks use.

A module (a balloon hand) stands on the table and is, from the table up:

- the magnetic **base**, an axis-aligned box ``base_x x base_y x base_height``
  centred under the cup, from the table plane up;
- the actuator **column**, a vertical cylinder (``column_radius_mm``) or box
  (``column_box_mm``) from the base up to the underside of the cup;
- the **cup**, a cylinder of ``cup_radius_mm`` and ``cup_height_mm`` (compressed),
  whose face is at the contact.

The column's length follows from the planned extension, so every piece is a
vertical prism whose top depends only on the contact (cup, column) or on the
table height (base). That is what lets the checks be exact per candidate.

The screwdriver is a cylinder along the screw axis behind the screw point
(optionally a thinner bit in front of the body), the table an axis-aligned
rectangle in the posed frame (unbounded by default).

Defaults for the SGB-10 module are *assumptions*: the paper gives the suction
radius (8.7 mm) and limit (5.7 N) only. Replace them with your module's
drawing in the ``module:`` section of a cup file.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from vacfix.errors import ConfigError, CupModelError
from vacfix.inputs.cups import CupModel
from vacfix.inputs.files import MAX_TEXT_BYTES, read_text
from vacfix.inputs.safeyaml import check_keys, number, parse_text, short


class ModuleGeometryError(CupModelError):
    """The ``module:`` section of a cup file is malformed or inconsistent."""


def _positive(owner: str, name: str, value: object, allow_zero: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        raise ModuleGeometryError(f"{owner}: {name} must be a {'number >= 0' if allow_zero else 'positive number'}, got {value!r}")


@dataclass(frozen=True)
class ModuleGeometry:
    """The solids of one balloon-hand module (mm). Defaults: the assumed SGB-10 module."""

    cup_radius_mm: float = 10.0
    """Outer radius of the cup body (mm). Assumed: Ø20 mm, a little wider than the 8.7 mm suction radius."""
    cup_height_mm: float = 15.0
    """Height of the cup when compressed, from its face down to the column (mm). Assumed."""
    cup_compliance_mm: float = 5.0
    """How far below the contact the balloon's face may meet the surface inside the cup's
    radius (mm): the paper's 'short vertical distance' h of the seal test."""
    column_radius_mm: float | None = 12.5
    """Radius of a round actuator column (mm); None when the column is a box. Assumed: Ø25 mm."""
    column_box_mm: tuple[float, float] | None = None
    """(x, y) sides of a box column (mm), axis-aligned; None when the column is round."""
    base_box_mm: tuple[float, float, float] = (50.0, 50.0, 30.0)
    """(x, y, height) of the magnetic base (mm), axis-aligned, centred under the cup. Assumed:
    the 50 mm base of the cup catalogue, 30 mm high."""
    zero_height_mm: float = 80.0
    """Height of the cup's face above the table at zero extension (mm); the cup catalogue's
    ``base_height_mm``."""
    stroke_mm: float = 50.0
    """Actuator stroke (mm): extensions 0 .. stroke are reachable."""
    clearance_mm: float = 1.0
    """Gap kept between a module and the part, the tool or the other modules' solids (mm)."""
    base_gap_mm: float = 0.0
    """Gap kept between two magnetic bases (mm); 0: they may touch."""

    def __post_init__(self) -> None:
        owner = "module geometry"
        for name in ("cup_radius_mm", "cup_height_mm", "zero_height_mm"):
            _positive(owner, name, getattr(self, name))
        for name in ("cup_compliance_mm", "stroke_mm", "clearance_mm", "base_gap_mm"):
            _positive(owner, name, getattr(self, name), allow_zero=True)
        if (self.column_radius_mm is None) == (self.column_box_mm is None):
            raise ModuleGeometryError(f"{owner}: give the column either a radius (column_radius_mm) or a box (column_box_mm), not "
                                      f"{'both' if self.column_radius_mm is not None else 'neither'}")
        if self.column_radius_mm is not None:
            _positive(owner, "column_radius_mm", self.column_radius_mm)
        if self.column_box_mm is not None:
            if len(self.column_box_mm) != 2:
                raise ModuleGeometryError(f"{owner}: column_box_mm must be [x, y], got {self.column_box_mm!r}")
            for v in self.column_box_mm:
                _positive(owner, "column_box_mm", v)
        if len(self.base_box_mm) != 3:
            raise ModuleGeometryError(f"{owner}: base_box_mm must be [x, y, height], got {self.base_box_mm!r}")
        for v in self.base_box_mm:
            _positive(owner, "base_box_mm", v)
        half = min(self.base_box_mm[0], self.base_box_mm[1]) / 2
        # Column and cup inside the base's footprint: then two bases that do not overlap
        # keep their columns and cups apart too, and the pairwise rule is the bases' alone.
        if self.column_half_extent > half + 1e-9 or self.cup_radius_mm > half + 1e-9:
            raise ModuleGeometryError(
                f"{owner}: the column (half-width {self.column_half_extent:g} mm) and the cup (radius {self.cup_radius_mm:g} mm) "
                f"must fit inside the base's footprint (half-width {half:g} mm)")
        if self.base_box_mm[2] + self.cup_height_mm > self.zero_height_mm + 1e-9:
            raise ModuleGeometryError(
                f"{owner}: base height {self.base_box_mm[2]:g} mm + cup height {self.cup_height_mm:g} mm exceed the cup's height "
                f"at zero extension ({self.zero_height_mm:g} mm): no room for the column")

    @property
    def column_half_extent(self) -> float:
        """Largest XY distance of the column's outline from its axis along x or y (mm)."""
        if self.column_radius_mm is not None:
            return float(self.column_radius_mm)
        assert self.column_box_mm is not None
        return 0.5 * max(self.column_box_mm)

    @property
    def base_half(self) -> tuple[float, float]:
        """Half sides (x, y) of the base (mm)."""
        return 0.5 * self.base_box_mm[0], 0.5 * self.base_box_mm[1]

    @property
    def base_height(self) -> float:
        """Height of the base box above the table (mm)."""
        return float(self.base_box_mm[2])

    @property
    def base_pitch(self) -> tuple[float, float]:
        """Two bases overlap iff |dx| < pitch_x and |dy| < pitch_y (mm): the sides plus the gap."""
        return self.base_box_mm[0] + self.base_gap_mm, self.base_box_mm[1] + self.base_gap_mm

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view (plan.json's ``inputs.module``)."""
        out = asdict(self)
        out["column_shape"] = "round" if self.column_radius_mm is not None else "box"
        for key in ("column_box_mm", "base_box_mm"):
            if out[key] is not None:
                out[key] = [float(v) for v in out[key]]
        return out


SGB10_MODULE = ModuleGeometry()
"""The SGB-10 module as vacfix assumes it (see the field docs): Ø20 x 15 mm cup (compressed),
Ø25 mm column, 50 x 50 x 30 mm magnetic base, cup face 80 mm above the table at zero
extension, 50 mm stroke, 1 mm clearance."""


MODULE_KEYS = ("cup_radius_mm", "cup_height_mm", "cup_compliance_mm", "column_radius_mm", "column_box_mm", "base_box_mm",
               "zero_height_mm", "stroke_mm", "clearance_mm", "base_gap_mm")
"""Keys of a cup file's ``module:`` section."""

_LIMIT_MM = 1e4


def module_for_cup(cup: CupModel, section: Any = None, source: str = "module") -> ModuleGeometry:
    """The module geometry for a cup: its ``module:`` section over the SGB-10 defaults.

    The cup catalogue already holds the base side (``base_size_mm``), the height at zero
    extension (``base_height_mm``) and the stroke (``stroke_mm``): they are taken from
    the cup unless the section gives them, and a section that contradicts the cup is
    an error.

    Raises:
        ModuleGeometryError: naming the source, the field and the fix.
    """
    if section is None:
        section = {}
    if not isinstance(section, dict):
        raise ModuleGeometryError(f"{source}: 'module' must be a mapping of {', '.join(MODULE_KEYS)}, got {short(section)}")
    check_keys(section, MODULE_KEYS, source, ModuleGeometryError)
    values: dict[str, Any] = {
        "base_box_mm": (float(cup.base_size_mm), float(cup.base_size_mm), SGB10_MODULE.base_height),
        "zero_height_mm": float(cup.base_height_mm),
        "stroke_mm": float(cup.stroke_mm),
    }
    for key, value in section.items():
        if key in ("column_box_mm", "base_box_mm"):
            n = 2 if key == "column_box_mm" else 3
            if value is None and key == "column_box_mm":
                values[key] = None
                continue
            if not isinstance(value, (list, tuple)) or len(value) != n:
                raise ModuleGeometryError(f"{source}: {key} must be a list of {n} numbers (mm), got {short(value)}")
            values[key] = tuple(number(v, source, key, ModuleGeometryError, lo=0.0, hi=_LIMIT_MM, lo_open=True, unit="mm") for v in value)
        elif key == "column_radius_mm" and value is None:
            values[key] = None
        else:
            zero_ok = key in ("cup_compliance_mm", "stroke_mm", "clearance_mm", "base_gap_mm")
            values[key] = number(value, source, key, ModuleGeometryError, lo=0.0, hi=_LIMIT_MM, lo_open=not zero_ok, unit="mm")
    if "column_box_mm" in section and "column_radius_mm" not in section:
        values["column_radius_mm"] = None  # a box column replaces the default round one
    stroke = float(values["stroke_mm"])
    if "stroke_mm" in section and not math.isclose(stroke, cup.stroke_mm):
        raise ModuleGeometryError(f"{source}: stroke_mm {stroke:g} contradicts the cup's stroke_mm {cup.stroke_mm:g}: give it once")
    if "zero_height_mm" in section and not math.isclose(float(values["zero_height_mm"]), cup.base_height_mm):
        raise ModuleGeometryError(f"{source}: zero_height_mm {values['zero_height_mm']:g} contradicts the cup's base_height_mm "
                                  f"{cup.base_height_mm:g} (the cup's face above the table at zero extension): give it once")
    return ModuleGeometry(**values)


def load_module(path: str | Path, cup: CupModel) -> ModuleGeometry:
    """The ``module:`` section of a cup YAML/JSON file (one mapping or ``cups: [...]``, first entry).

    A file without a ``module:`` section gives the SGB-10 defaults, with the cup's base,
    height and stroke.
    """
    p = Path(path)
    text = read_text(p, "cup file", "--cup", ModuleGeometryError, MAX_TEXT_BYTES)
    data = parse_text(text, f"cup file '{p}'", "json" if p.suffix.lower() == ".json" else "yaml", ModuleGeometryError)
    source = f"cup file '{p}'"
    if isinstance(data, dict) and isinstance(data.get("cups"), list) and data["cups"]:
        data = data["cups"][0]
        source += ", cups entry 0"
    section = data.get("module") if isinstance(data, dict) else None
    return module_for_cup(cup, section, f"{source}, module")


# --- the table ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Table:
    """The table's usable rectangle in the posed frame (mm); unbounded by default."""

    x0: float = -math.inf
    y0: float = -math.inf
    x1: float = math.inf
    y1: float = math.inf

    def __post_init__(self) -> None:
        for name in ("x0", "y0", "x1", "y1"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
                raise ConfigError(f"table: {name} must be a number, got {v!r}")
        if not (self.x0 < self.x1 and self.y0 < self.y1):
            raise ConfigError(f"--table X0,Y0,X1,Y1 needs X0 < X1 and Y0 < Y1, got {self.x0:g},{self.y0:g},{self.x1:g},{self.y1:g}")

    @property
    def bounded(self) -> bool:
        """Any side is finite."""
        return any(math.isfinite(v) for v in (self.x0, self.y0, self.x1, self.y1))

    def to_dict(self) -> dict[str, Any]:
        """plan.json's ``inputs.table``: the rectangle, null for an unbounded side."""
        return {k: (float(v) if math.isfinite(v) else None) for k, v in (("x0", self.x0), ("y0", self.y0), ("x1", self.x1), ("y1", self.y1))}


def parse_table(text: str) -> Table:
    """``--table X0,Y0,X1,Y1`` (mm, posed frame) as a :class:`Table`.

    Raises:
        ConfigError: naming the flag and the expected form.
    """
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 4:
        raise ConfigError(f"--table wants four numbers X0,Y0,X1,Y1 (mm, posed frame), got {text!r}")
    values = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise ConfigError(f"--table wants four numbers X0,Y0,X1,Y1 (mm, posed frame), got {p!r} in {text!r}") from None
        if not math.isfinite(v):
            raise ConfigError(f"--table: every corner coordinate must be finite, got {p!r}")
        values.append(v)
    return Table(*values)


# --- the screwdriver -----------------------------------------------------------------------


@dataclass(frozen=True)
class ToolSpec:
    """The screwdriver: coaxial cylinders along the screw axis, behind the screw point (mm)."""

    diameter_mm: float = 30.0
    """Diameter of the screwdriver's body (mm)."""
    length_mm: float = 150.0
    """Length of the body (mm), from where the bit ends."""
    bit_diameter_mm: float = 6.0
    """Diameter of the bit in front of the body (mm); used only when bit_length_mm > 0."""
    bit_length_mm: float = 0.0
    """Length of the bit (mm); 0: the body reaches the screw (the default, a plain cylinder)."""
    tip_mm: float = 1.0
    """The first mm behind the screw point, where the tip meets the screw head and the
    surface it sits on: not an obstacle."""
    clearance_mm: float = 0.0
    """Radial gap the tool needs from the part (mm): a screw is reachable when the
    tool's clearance is at least this."""

    def __post_init__(self) -> None:
        for name in ("diameter_mm", "length_mm", "bit_diameter_mm"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ConfigError(f"tool: {name} must be a positive number (mm), got {v!r}")
        for name in ("bit_length_mm", "tip_mm", "clearance_mm"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(f"tool: {name} must be a number >= 0 (mm), got {v!r}")
        if self.tip_mm >= self.bit_length_mm + self.length_mm:
            raise ConfigError(f"tool: tip_mm {self.tip_mm:g} must be shorter than the tool ({self.bit_length_mm + self.length_mm:g} mm)")

    def segments(self) -> tuple[tuple[float, float, float], ...]:
        """((t0, t1, radius), ...) of the cylinders, t = distance behind the screw point along the axis."""
        out = []
        if self.bit_length_mm > 0 and self.bit_length_mm > self.tip_mm:
            out.append((self.tip_mm, self.bit_length_mm, 0.5 * self.bit_diameter_mm))
        start = max(self.tip_mm, self.bit_length_mm)
        out.append((start, self.bit_length_mm + self.length_mm, 0.5 * self.diameter_mm))
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """plan.json's ``inputs.tool``."""
        return asdict(self)


@dataclass(frozen=True)
class AccessSettings:
    """Everything the access checks need beyond the part and the screws: one object to pass."""

    module: ModuleGeometry = field(default_factory=ModuleGeometry)
    table: Table = field(default_factory=Table)
    tool: ToolSpec = field(default_factory=ToolSpec)
    constrain: bool = True
    """In the default profile the collisions are constraints of the search; False plans
    collision-blind (as the paper profile always does) and only reports them (``--no-access``)."""

    def to_dict(self) -> dict[str, Any]:
        return {"module": self.module.to_dict(), "table": self.table.to_dict(), "tool": self.tool.to_dict(),
                "constrain": self.constrain}
