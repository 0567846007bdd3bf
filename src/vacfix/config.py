"""All planning parameters in one frozen object, with the paper's defaults."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal

from vacfix.errors import ConfigError

G = 9.81
"""Gravitational acceleration, m/s^2 (so m·g is in N for m in kg)."""


@dataclass(frozen=True)
class Config:
    """Every parameter of the pipeline. Paper defaults in the field docs."""

    grid_mm: float = 2.0
    """Step 1.1: spacing of the vertical ray grid over the bounding box [2 mm]."""
    max_rays: int = 20_000_000
    """Cap on the number of grid rays; raise it for huge parts or fine grids."""
    k_neighbors: int = 50
    """Step 1.2: neighbourhood size for the SVD normals, including the point [50]."""
    knn_ties: Literal["index", "include"] = "include"
    """Step 1.2: points tied with the k-th nearest distance: ``"include"``
    all of them (default: the normal then depends only on the geometry, so a
    part turned 90 deg about Z gets the same normals), or ``"index"``: keep
    the lower point indices, exactly k (SPEC's literal rule)."""
    normal_neighbors: Literal["all", "visible"] = "all"
    """Step 1.2: neighbourhoods from all P0 points in 3D (paper), or, for the
    points visible from below, from the visible points only, so that a thin
    wall's other skin a few mm above does not tilt the underside normal."""
    theta_deg: float = 60.0
    """Step 1.3: largest inclination of the normal from +Z [60 deg]."""

    seal_rays: int = 60
    """Step 2: rays on the seal ring [60]."""
    seal_height_mm: float = 5.0
    """Step 2: a ring ray hits when its first intersection is within h of z_p [5 mm]."""
    seal_ratio: float = 0.9
    """Step 2: fraction of ring rays that must hit [0.9]."""
    seal_disk: bool = False
    """Step 2 option: also require every ray of a sunflower pattern over the cup
    disk to hit (catches holes smaller than the ring's gaps). Off in the paper."""
    seal_disk_rays: int = 64
    """Rays in the sunflower pattern when ``seal_disk`` is on."""

    continuity_delta_mm: float = 2.5
    """Step 3: largest |z_q - z_p| over the XY neighbourhood of radius r [2.5 mm]."""
    continuity_neighbors: Literal["p3", "visible"] = "p3"
    """Step 3: neighbours taken from P3 (paper, default) or from every point
    visible from below (stricter: also sees holes' and slots' floors)."""

    cell_diagonal_mm: float = 60.0
    """Step 4: diagonal d of the square cells [60 mm]; side d/sqrt(2)."""
    spacing: Literal["cells", "distance"] = "cells"
    """Step 4: one point per cell (paper) or pairwise XY distance >= footprint."""
    footprint_mm: float | None = None
    """Pairwise distance for ``spacing="distance"``; default: the cup's footprint."""
    n_min: int = 2
    """Fewest modules considered."""
    n_max: int = 3
    """Most modules considered [3; up to 4]."""
    hull: Literal["disks", "offsets"] = "disks"
    """Support region: convex hull of the contact disks, or the paper's ±r·n points."""

    press_n: float = 18.0
    """Required press force of the screwdriver [18 N]."""
    sweep_step_n: float = 0.5
    """Step of the press-force sweep for the force-evolution curves [0.5 N]."""
    residual_tol: float = 0.01
    """Force residual (N) of the point model's least squares above which its
    solution is not an equilibrium (the physically checked verdict)."""
    residual_moment_tol: float = 1.0
    """Moment residual (N·mm) above which the solution is not an equilibrium."""

    mu: float = 0.5
    """Coulomb friction coefficient of the balloon on the part [0.5]."""
    profile: Literal["default", "paper"] = "default"
    """``"default"``: the physical profile (cup-seat normals, the compliance
    model as the judge, reachability as a constraint). ``"paper"``: the
    paper's method (50-NN normals with the index tie rule, the point model as
    the judge)."""
    time_limit_s: float = 3.0
    """Search time limit (s). When it ends the search early, the plan gives the
    best configuration found and a proven bound on any other (the gap).
    0 runs the search to proof."""
    search_budget: int | None = None
    """Most tuples of k-d nodes each n-module search pops from its heap (None: no
    such limit). Unlike the time limit it stops the search at the same point on
    any machine, so a run with ``time_limit_s=0`` and a budget is reproducible;
    the plan states the gap either way."""
    move_tol_mm: float = 1.0
    """The judge's 'moves' limit: largest displacement of the COM under the
    press, measured from the pose settled under gravity (mm); also MuJoCo's."""
    tilt_tol_deg: float = 1.0
    """The judge's 'tilts' limit: largest rotation of the part under the
    press (degrees); also MuJoCo's."""

    table_z_mm: float | None = None
    """Height of the table plane in the posed frame; default: below the part so
    that the lowest planned contact sits at mid-stroke."""

    extra: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    """Free-form annotations echoed into plan.json (not used in computation)."""

    def __post_init__(self) -> None:
        positive = {
            "grid_mm": self.grid_mm,
            "seal_height_mm": self.seal_height_mm,
            "continuity_delta_mm": self.continuity_delta_mm,
            "cell_diagonal_mm": self.cell_diagonal_mm,
            "sweep_step_n": self.sweep_step_n,
        }
        for name, value in positive.items():
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be a positive number, got {value!r}")
        if not 3 <= self.k_neighbors <= 10_000:
            raise ConfigError(f"k_neighbors must be between 3 and 10000, got {self.k_neighbors}")
        if self.knn_ties not in ("index", "include"):
            raise ConfigError("knn_ties must be 'index' or 'include'")
        if self.normal_neighbors not in ("all", "visible"):
            raise ConfigError("normal_neighbors must be 'all' or 'visible'")
        if not 0 <= self.theta_deg <= 90:
            raise ConfigError(f"theta_deg must be within [0, 90], got {self.theta_deg}")
        if self.seal_rays < 3 or self.seal_disk_rays < 1:
            raise ConfigError("seal_rays must be >= 3 and seal_disk_rays >= 1")
        if not 0 < self.seal_ratio <= 1:
            raise ConfigError(f"seal_ratio must be in (0, 1], got {self.seal_ratio}")
        if self.continuity_neighbors not in ("p3", "visible"):
            raise ConfigError("continuity_neighbors must be 'p3' or 'visible'")
        if self.spacing not in ("cells", "distance"):
            raise ConfigError("spacing must be 'cells' or 'distance'")
        if self.hull not in ("disks", "offsets"):
            raise ConfigError("hull must be 'disks' or 'offsets'")
        if not 1 <= self.n_min <= self.n_max <= 4:
            raise ConfigError(f"need 1 <= n_min <= n_max <= 4, got n_min={self.n_min}, n_max={self.n_max}")
        if self.press_n < 0 or not math.isfinite(self.press_n):
            raise ConfigError(f"press_n must be >= 0, got {self.press_n}")
        if self.mu < 0 or not math.isfinite(self.mu):
            raise ConfigError(f"mu must be >= 0, got {self.mu}")
        if self.profile not in ("default", "paper"):
            raise ConfigError("profile must be 'default' or 'paper'")
        for name in ("time_limit_s", "move_tol_mm", "tilt_tol_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.move_tol_mm <= 0 or self.tilt_tol_deg <= 0:
            raise ConfigError("move_tol_mm and tilt_tol_deg must be positive")
        if self.search_budget is not None and (isinstance(self.search_budget, bool) or not isinstance(self.search_budget, int)
                                               or self.search_budget < 1):
            raise ConfigError(f"search_budget must be a whole number >= 1 or None, got {self.search_budget!r}")
        if self.max_rays < 1:
            raise ConfigError("max_rays must be >= 1")
        if self.footprint_mm is not None and not self.footprint_mm > 0:
            raise ConfigError("footprint_mm must be positive")

    @property
    def cell_side_mm(self) -> float:
        """Side of the square configuration cells, d / sqrt(2)."""
        return self.cell_diagonal_mm / math.sqrt(2.0)

    def replace(self, **changes: Any) -> Config:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON view of the parameters."""
        out = dataclasses.asdict(self)
        return out
