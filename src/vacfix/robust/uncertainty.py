"""What is not known exactly: the uncertainty set a robust plan must survive.

Defaults (every one a user can change on the command line or in a YAML file,
:func:`load_uncertainty`):

* the COM within a box of half-widths (10, 10, 5) mm about its nominal
  position (``com_shape="ellipsoid"``: the ellipsoid with those semi-axes);
* the mass within +- 20 %;
* the friction coefficient mu within [0.3, 0.7];
* both balloon stiffnesses scaled together by a factor in [0.7, 1.3], and
  their ratio k_t / k_n by a further factor in [0.7, 1.3];
* the press point within +- 1 mm along two directions in the plane normal to
  the screw axis (a shift along the axis changes nothing), and the press
  direction within a 5 deg cone about the axis;
* each module's magnetic base within +- 1 mm in x and y of where the cell
  sheet puts it.

How each one is handled (see :mod:`vacfix.robust.cases`): mass, COM, press
point and press direction enter the loads; mu and the common stiffness scale
enter the judge's parameters, where their worst value is exact; the
stiffness ratio and the placement change the fixture's stiffness, and are
sampled on a stated grid.

A file (YAML or JSON) holds any of the field names below at its top level, or
under a top-level ``uncertainty:`` key::

    com_mm: [10, 10, 5]
    com_shape: box          # or ellipsoid
    mass_rel: 0.2
    mu_range: [0.3, 0.7]
    press_cone_deg: 5
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vacfix.errors import ConfigError
from vacfix.inputs.files import MAX_TEXT_BYTES, read_text
from vacfix.inputs.safeyaml import check_keys, is_number, number, parse_text, short

GROUPS: tuple[str, ...] = ("mass", "com", "press_point", "press_direction", "mu", "stiffness", "stiffness_ratio", "placement")
"""The uncertain quantities, in the order reports list them."""

COM_SHAPES: tuple[str, ...] = ("box", "ellipsoid")


def _pair(value: Any, where: str, field: str, *, lo: float, hi: float, nominal: float | None, fix: str) -> tuple[float, float]:
    """Two numbers low <= high within [lo, hi] (containing ``nominal`` if given)."""
    if isinstance(value, (list, tuple)) and len(value) == 2:
        a = number(value[0], where, f"{field}[0]", ConfigError, lo=lo, hi=hi, fix=fix)
        b = number(value[1], where, f"{field}[1]", ConfigError, lo=lo, hi=hi, fix=fix)
    else:
        raise ConfigError(f"{where}: {field} must be two numbers [low, high], got {short(value)}: {fix}")
    if a > b:
        raise ConfigError(f"{where}: {field} must be [low, high] with low <= high, got [{a:g}, {b:g}]: {fix}")
    if nominal is not None and not a <= nominal <= b:
        raise ConfigError(f"{where}: {field} [{a:g}, {b:g}] must contain the nominal value {nominal:g}: {fix}")
    return (a, b)


def _count(value: Any, where: str, field: str, lo: int, hi: int, fix: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ConfigError(f"{where}: {field} must be a whole number from {lo} to {hi}, got {short(value)}: {fix}")
    return int(value)


@dataclass(frozen=True)
class UncertaintySet:
    """The tolerances a robust plan must hold for, with how finely each is discretised."""

    com_mm: tuple[float, float, float] = (10.0, 10.0, 5.0)
    """Half-widths (box) or semi-axes (ellipsoid) of the COM's region about its nominal position (mm, posed frame).
    Only x and y change the loads (gravity is vertical); z enters the 'moves' limit, which is measured at the COM."""
    com_shape: str = "box"
    """'box' or 'ellipsoid'."""
    mass_rel: float = 0.2
    """The mass lies within nominal x (1 +- this)."""
    mu_range: tuple[float, float] | None = (0.3, 0.7)
    """Friction coefficient of the balloon on the part, [low, high]; None: the plan's mu exactly."""
    stiffness_scale: tuple[float, float] = (0.7, 1.3)
    """Factor on both balloon stiffnesses (k_n and k_t together), [low, high], containing 1."""
    stiffness_ratio: tuple[float, float] = (0.7, 1.3)
    """Further factor on k_t alone (so on the ratio k_t / k_n), [low, high], containing 1."""
    press_point_mm: float = 1.0
    """The tool lands within +- this of the screw point along two directions normal to its axis (mm)."""
    press_cone_deg: float = 5.0
    """The tool pushes within this angle of the screw axis (degrees)."""
    placement_mm: float = 1.0
    """Each module's base lies within +- this of its planned x and y (mm)."""
    cone_sides: int = 8
    """Sides of the polygon circumscribing the press cone (its vertices are load cases): it overstates the cone's
    half-angle by 1 / cos(pi / sides) at its corners (8: 8 %; more: tighter, more load cases)."""
    ellipse_sides: int = 8
    """Sides of the polygon circumscribing the COM ellipse (com_shape 'ellipsoid')."""
    ratio_samples: int = 3
    """Stiffness-ratio factors sampled, evenly over stiffness_ratio (the nominal 1 is always added)."""
    placement_samples: int = 64
    """Most placement draws per configuration: every module at a corner of its +- placement_mm square
    (all 4^n combinations when they are fewer, else this many of them, seeded)."""
    polygon_directions: int = 32
    """Directions of the COM robustness polygon (top view)."""

    def __post_init__(self) -> None:
        where = "uncertainty set"
        com = self.com_mm
        if not isinstance(com, (list, tuple)) or len(com) != 3:
            raise ConfigError(f"{where}: com_mm must be three half-widths [x, y, z] in mm, got {short(com)}: e.g. com_mm: [10, 10, 5]")
        object.__setattr__(self, "com_mm", tuple(number(v, where, f"com_mm[{k}]", ConfigError, lo=0.0, hi=1e4, unit="mm",
                                                        fix="give the COM tolerance as [x, y, z] half-widths >= 0")
                                                 for k, v in enumerate(com)))
        if self.com_shape not in COM_SHAPES:
            raise ConfigError(f"{where}: com_shape must be one of {', '.join(COM_SHAPES)}, got {short(self.com_shape)}")
        number(self.mass_rel, where, "mass_rel", ConfigError, lo=0.0, hi=0.9,
               fix="give the mass tolerance as a fraction, e.g. mass_rel: 0.2 for +- 20 %")
        if self.mu_range is not None:
            object.__setattr__(self, "mu_range", _pair(self.mu_range, where, "mu_range", lo=0.0, hi=5.0, nominal=None,
                                                       fix="give the friction range as [low, high], e.g. mu_range: [0.3, 0.7]"))
        for name in ("stiffness_scale", "stiffness_ratio"):
            object.__setattr__(self, name, _pair(getattr(self, name), where, name, lo=1e-3, hi=1e3, nominal=1.0,
                                                 fix=f"give factors on the cup file's stiffness, e.g. {name}: [0.7, 1.3]"))
        for name, hi in (("press_point_mm", 100.0), ("placement_mm", 100.0)):
            number(getattr(self, name), where, name, ConfigError, lo=0.0, hi=hi, unit="mm", fix="give a tolerance in mm, e.g. 1")
        number(self.press_cone_deg, where, "press_cone_deg", ConfigError, lo=0.0, hi=30.0, unit="deg",
               fix="give the cone's half-angle in degrees, e.g. 5")
        _count(self.cone_sides, where, "cone_sides", 3, 64, "e.g. cone_sides: 4")
        _count(self.ellipse_sides, where, "ellipse_sides", 3, 64, "e.g. ellipse_sides: 8")
        _count(self.ratio_samples, where, "ratio_samples", 1, 33, "e.g. ratio_samples: 3")
        _count(self.placement_samples, where, "placement_samples", 1, 4096, "e.g. placement_samples: 64")
        _count(self.polygon_directions, where, "polygon_directions", 4, 720, "e.g. polygon_directions: 32")

    # --- views ---------------------------------------------------------------------

    @property
    def com_radius_mm(self) -> float:
        """Largest distance of a COM in the set from the nominal one (mm)."""
        return float(math.hypot(*self.com_mm)) if self.com_shape == "box" else float(max(self.com_mm))

    @property
    def is_nominal(self) -> bool:
        """Nothing is uncertain."""
        return self == nominal_set()

    def only(self, *groups: str) -> UncertaintySet:
        """The same set with every quantity outside ``groups`` at its nominal value (see :data:`GROUPS`)."""
        unknown = [g for g in groups if g not in GROUPS]
        if unknown:
            raise ConfigError(f"unknown uncertainty group(s) {', '.join(map(repr, unknown))}: the groups are {', '.join(GROUPS)}")
        keep = set(groups)
        changes: dict[str, Any] = {}
        if "com" not in keep:
            changes["com_mm"] = (0.0, 0.0, 0.0)
        if "mass" not in keep:
            changes["mass_rel"] = 0.0
        if "mu" not in keep:
            changes["mu_range"] = None
        if "stiffness" not in keep:
            changes["stiffness_scale"] = (1.0, 1.0)
        if "stiffness_ratio" not in keep:
            changes["stiffness_ratio"] = (1.0, 1.0)
        if "press_point" not in keep:
            changes["press_point_mm"] = 0.0
        if "press_direction" not in keep:
            changes["press_cone_deg"] = 0.0
        if "placement" not in keep:
            changes["placement_mm"] = 0.0
        return dataclasses.replace(self, **changes)

    def active(self) -> tuple[str, ...]:
        """The groups that are actually uncertain."""
        return tuple(g for g in GROUPS if self.only(g) != nominal_set(self))

    def ratio_grid(self) -> tuple[float, ...]:
        """The stiffness-ratio factors sampled (sorted, the nominal 1 included)."""
        lo, hi = self.stiffness_ratio
        values = {1.0}
        if hi > lo:
            k = self.ratio_samples
            values |= {lo + (hi - lo) * i / (k - 1) for i in range(k)} if k >= 2 else set()
        return tuple(sorted(values))

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view (plan.json's ``robust.uncertainty``)."""
        out = dataclasses.asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out

    def describe(self) -> str:
        """One line for people: what the plan must survive."""
        parts = []
        dx, dy, dz = self.com_mm
        if dx or dy or dz:
            parts.append(f"COM {'+-' if self.com_shape == 'box' else 'within an ellipsoid of'} ({dx:g}, {dy:g}, {dz:g}) mm")
        if self.mass_rel:
            parts.append(f"mass +-{100 * self.mass_rel:g} %")
        if self.mu_range is not None:
            parts.append(f"mu {self.mu_range[0]:g}-{self.mu_range[1]:g}")
        if self.stiffness_scale != (1.0, 1.0):
            parts.append(f"stiffness x{self.stiffness_scale[0]:g}-{self.stiffness_scale[1]:g}")
        if self.stiffness_ratio != (1.0, 1.0):
            parts.append(f"k_t/k_n x{self.stiffness_ratio[0]:g}-{self.stiffness_ratio[1]:g}")
        if self.press_point_mm:
            parts.append(f"press point +-{self.press_point_mm:g} mm")
        if self.press_cone_deg:
            parts.append(f"press direction within {self.press_cone_deg:g} deg")
        if self.placement_mm:
            parts.append(f"module placement +-{self.placement_mm:g} mm")
        return ", ".join(parts) if parts else "nothing uncertain"


def nominal_set(like: UncertaintySet | None = None) -> UncertaintySet:
    """The set with nothing uncertain (keeping ``like``'s sample counts)."""
    base = like or UncertaintySet()
    return dataclasses.replace(base, com_mm=(0.0, 0.0, 0.0), mass_rel=0.0, mu_range=None, stiffness_scale=(1.0, 1.0),
                               stiffness_ratio=(1.0, 1.0), press_point_mm=0.0, press_cone_deg=0.0, placement_mm=0.0)


FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(UncertaintySet))
"""The keys an uncertainty file may hold."""


def uncertainty_from_dict(data: Any, source: str = "uncertainty set", base: UncertaintySet | None = None) -> UncertaintySet:
    """An :class:`UncertaintySet` from parsed data: the given fields over ``base`` (default: the defaults).

    Raises:
        ConfigError: an unknown key (with the nearest known one), a wrong type or a value out of range, naming the field.
    """
    if isinstance(data, dict) and set(data) == {"uncertainty"}:
        data = data["uncertainty"]
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of uncertainty fields ({', '.join(FIELDS[:4])}, ...), got {short(data)}")
    check_keys(data, FIELDS, source, ConfigError)
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key in ("com_mm", "mu_range", "stiffness_scale", "stiffness_ratio"):
            if value is None and key == "mu_range":
                values[key] = None
                continue
            if not isinstance(value, (list, tuple)) or not all(is_number(v) for v in value):
                raise ConfigError(f"{source}: {key} must be a list of numbers, got {short(value)}")
            values[key] = tuple(value)
        else:
            values[key] = value
    try:
        return dataclasses.replace(base or UncertaintySet(), **values)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("uncertainty set", source, 1)) from None


def load_uncertainty(path: str | Path, base: UncertaintySet | None = None) -> UncertaintySet:
    """Read an uncertainty file (YAML or JSON; fields as in :class:`UncertaintySet`) over ``base``.

    Raises:
        ConfigError: naming the file, the field and the fix.
    """
    p = Path(path)
    text = read_text(p, "uncertainty file", "--uncertainty", ConfigError, MAX_TEXT_BYTES)
    source = f"uncertainty file '{p}'"
    data = parse_text(text, source, "json" if p.suffix.lower() == ".json" else "yaml", ConfigError)
    return uncertainty_from_dict(data, source, base)


FLAGS: dict[str, str] = {
    "com_mm": "--com-tol", "com_shape": "--com-shape", "mass_rel": "--mass-tol", "mu_range": "--mu-range",
    "stiffness_scale": "--stiffness-scale", "stiffness_ratio": "--stiffness-ratio", "press_point_mm": "--press-tol",
    "press_cone_deg": "--press-cone", "placement_mm": "--placement-tol", "cone_sides": "--cone-sides",
    "placement_samples": "--placement-samples",
}
"""The command-line flag proposed for each field (values as in the file: 'X,Y,Z' and 'LO,HI' lists split at commas)."""


def uncertainty_from_flags(values: dict[str, Any], base: UncertaintySet | None = None) -> UncertaintySet:
    """The set from command-line values (field name -> parsed value; None: not given) over ``base`` (a file's set, or the defaults).

    Raises:
        ConfigError: naming the flag (see :data:`FLAGS`) and the fix.
    """
    out = base or UncertaintySet()
    for key, value in values.items():
        if value is None:
            continue
        if key not in FIELDS:
            raise ConfigError(f"unknown uncertainty field {key!r}: the fields are {', '.join(FIELDS)}")
        flag = FLAGS.get(key, key)
        change: dict[str, Any] = {key: tuple(value) if isinstance(value, list) else value}
        try:
            out = dataclasses.replace(out, **change)
        except ConfigError as exc:
            message = str(exc).replace("uncertainty set: ", "", 1).replace(f"{key}", flag, 1)
            raise ConfigError(message) from None
    return out
