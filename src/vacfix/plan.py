"""The plan: the chosen configuration per n, module placement, per-screw verdicts.

``vacfix.plan(...)`` is the one call that does what ``vacfix plan`` does.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import NDArray

from vacfix.candidates import find_candidates
from vacfix.candidates.record import StageRecord
from vacfix.config import Config
from vacfix.errors import ConfigError, NoCandidates
from vacfix.inputs.cups import CupModel, load_cup
from vacfix.inputs.mesh import PosedMesh, load_mesh
from vacfix.inputs.screws import Screw, load_screws
from vacfix.models.area import AreaParams, AreaVerdict, evaluate_area
from vacfix.models.point import PointStatics, build_equilibrium, build_loads, solve_point_statics
from vacfix.search.constraints import cell_of, hull_margin
from vacfix.search.legacy import Candidates, SearchResult, search_best

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Module:
    """One balloon hand as the person setting up the cell places it."""

    id: int
    """Module number, 1-based, in the order of the configuration."""
    x: float
    """Table x of the cup axis (mm, posed frame)."""
    y: float
    """Table y of the cup axis (mm, posed frame)."""
    contact_z: float
    """Height of the contact point (mm, posed frame)."""
    normal: tuple[float, float, float]
    """Surface normal at the contact, into the part."""
    extension_mm: float
    """Actuator extension above its zero position (mm)."""
    in_stroke: bool
    """Whether the extension is within [0, stroke]."""
    candidate: int
    """Index of the contact in the stage record."""


@dataclass(frozen=True)
class ScrewVerdict:
    """One screw under one configuration, point model."""

    screw: Screw
    """The screw."""
    forces: NDArray[np.float64]
    """(n,) contact forces at the required press (N; negative = suction)."""
    threshold: float
    """Press force at which a contact first needs more than f_max (N); inf if never."""
    holds: bool
    """No contact overloaded at the required press (the paper's verdict)."""
    residual_force: float
    """|force residual| of the least-squares solution at the required press (N)."""
    residual_moment: float
    """|moment residual| at the required press (N·mm)."""
    in_equilibrium: bool
    """Residuals within tolerance: the point model's solution is a true equilibrium."""

    @property
    def worst_force(self) -> float:
        """Most negative (largest suction) contact force at the required press (N)."""
        return float(self.forces.min())

    @property
    def checked(self) -> bool:
        """Holds and is an equilibrium (the physically checked point verdict)."""
        return self.holds and self.in_equilibrium


@dataclass(frozen=True)
class Configuration:
    """The best configuration of n modules and everything known about it."""

    n: int
    """Number of modules."""
    record_index: NDArray[np.int64]
    """(n,) indices of the contacts in the stage record."""
    points: NDArray[np.float64]
    """(n, 3) contact points (mm)."""
    normals: NDArray[np.float64]
    """(n, 3) contact normals."""
    margin: float
    """Hull margin of the COM (mm, positive inside)."""
    modules: tuple[Module, ...]
    """Placement of each module."""
    verdicts: tuple[ScrewVerdict, ...]
    """One per screw, in screw-file order."""
    alpha: NDArray[np.float64]
    """(S, n) forces at zero press (N); forces(f) = alpha + f·beta."""
    beta: NDArray[np.float64]
    """(S, n) force per newton of press."""
    search: SearchResult
    """Counts from the search."""
    area: tuple[AreaVerdict, ...] = ()
    """Area-model verdicts, one per screw."""
    chosen_by: str = "point"
    """Which model picked this configuration among the candidates of its n."""

    @property
    def holds_all(self) -> bool:
        """Every screw held at the required press (point model)."""
        return all(v.holds for v in self.verdicts)

    @property
    def area_holds_all(self) -> bool:
        """Every screw held at the required press by some admissible distribution (area LP)."""
        return bool(self.area) and all(a.lp_holds for a in self.area)

    @property
    def area_worst_capacity(self) -> float:
        """Smallest LP press capacity over the screws (N)."""
        return min((a.lp.capacity if a.lp.feasible_at_zero else 0.0) for a in self.area) if self.area else 0.0

    def holds_all_by(self, model: str) -> bool:
        """Every screw held, by the named model."""
        return self.area_holds_all if model == "area" else self.holds_all

    @property
    def worst_threshold(self) -> float:
        """Smallest overload threshold over the screws (N)."""
        return min(v.threshold for v in self.verdicts)

    def forces(self, press: float | NDArray[np.float64]) -> NDArray[np.float64]:
        """(S, n) forces at a press, or (P, S, n) for an array of presses."""
        p = np.asarray(press, dtype=np.float64)
        if p.ndim == 0:
            return self.alpha + float(p) * self.beta
        return self.alpha[None] + p[:, None, None] * self.beta[None]


@dataclass(frozen=True)
class Plan:
    """The whole answer for one part."""

    part: PosedMesh
    """The posed part with its mass and COM."""
    screws: tuple[Screw, ...]
    """The screws, in file order."""
    cup: CupModel
    """The balloon-hand model."""
    config: Config
    """The parameters used."""
    record: StageRecord
    """Steps 1-3: every sampled point and its fate."""
    by_n: dict[int, Configuration | None]
    """Best configuration for each n searched (None where none passes the hull test)."""
    searches: dict[int, SearchResult]
    """Search counts for each n."""
    chosen_n: int | None
    """The n of the plan (fewest modules that hold every screw, else the best)."""
    table_z_mm: float
    """Height of the table plane used for the actuator extensions (mm)."""
    warnings: tuple[str, ...] = field(default_factory=tuple)
    """Everything the user should know."""

    @property
    def chosen(self) -> Configuration | None:
        """The chosen configuration."""
        return None if self.chosen_n is None else self.by_n[self.chosen_n]

    @property
    def holds_all(self) -> bool:
        """Whether the chosen configuration holds every screw, by the plan's model."""
        c = self.chosen
        return bool(c is not None and c.holds_all_by(self.config.model))


def _placement(points: NDArray[np.float64], normals: NDArray[np.float64], record_index: NDArray[np.int64], cup: CupModel, table_z: float) -> tuple[Module, ...]:
    modules = []
    for k in range(points.shape[0]):
        ext = float(points[k, 2] - table_z - cup.base_height_mm)
        modules.append(
            Module(
                id=k + 1,
                x=float(points[k, 0]),
                y=float(points[k, 1]),
                contact_z=float(points[k, 2]),
                normal=(float(normals[k, 0]), float(normals[k, 1]), float(normals[k, 2])),
                extension_mm=ext,
                in_stroke=bool(-1e-9 <= ext <= cup.stroke_mm + 1e-9),
                candidate=int(record_index[k]),
            )
        )
    return tuple(modules)


def evaluate_configuration(
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    part: PosedMesh,
    screws: Sequence[Screw],
    cup: CupModel,
    config: Config,
) -> tuple[PointStatics, tuple[ScrewVerdict, ...]]:
    """Point-model statics and verdicts of one configuration (n, 3) for every screw."""
    loads = build_loads(part.mass_kg, part.com, tuple(screws))
    a = build_equilibrium(points[None], normals[None], part.com)
    st = solve_point_statics(a, loads, cup.f_max_n, config.press_n)
    f = st.forces_at(config.press_n)[0]  # (S, n)
    verdicts = tuple(
        ScrewVerdict(
            screw=s,
            forces=f[k],
            threshold=float(st.threshold[0, k]),
            holds=bool(st.threshold[0, k] >= config.press_n and np.all(st.alpha[0, k] >= -cup.f_max_n)),
            residual_force=float(st.residual_force[0, k]),
            residual_moment=float(st.residual_moment[0, k]),
            in_equilibrium=bool(st.residual_force[0, k] <= config.residual_tol and st.residual_moment[0, k] <= config.residual_moment_tol),
        )
        for k, s in enumerate(screws)
    )
    return st, verdicts


def area_params(cup: CupModel, config: Config) -> AreaParams:
    """The area model's parameters from the cup and the config."""
    return AreaParams(
        radius=cup.radius_mm,
        f_max=cup.f_max_n,
        mu=config.mu,
        ring_points=config.ring_points,
        facets=config.friction_facets,
        k_normal=cup.stiffness_normal_n_mm,
        k_tangential=cup.stiffness_tangential_n_mm,
    )


def _area_key(verdicts: list[AreaVerdict], margin: float) -> tuple[bool, float, float]:
    holds = all(v.lp_holds for v in verdicts)
    worst = min((v.lp.capacity if v.lp.feasible_at_zero else 0.0) for v in verdicts)
    return (holds, worst, margin)


def _cells_message(cand: Candidates, n: int, side: float) -> str:
    n_cells = len({(int(a), int(b)) for a, b in cand.cells})
    return (
        f"no {n}-module configuration: the candidates occupy only {n_cells} cell(s) of {side:.1f} mm "
        f"(one module per cell), so at most {n_cells} modules fit at this spacing"
        if n_cells < n
        else f"no {n}-module configuration puts the COM inside the support region"
    )


def plan(
    mesh: str | Path | trimesh.Trimesh | PosedMesh,
    screws: str | Path | Sequence[Screw],
    *,
    config: Config | None = None,
    cup: str | Path | CupModel = "sgb10",
    units: str = "mm",
    up: str = "+Z",
    transform: NDArray[np.float64] | None = None,
    mass_kg: float | None = None,
    com: Sequence[float] | NDArray[np.float64] | None = None,
    density_g_cm3: float = 1.05,
    search_budget: int = 4_000_000,
    progress: Progress | None = None,
) -> Plan:
    """Plan the fixture for one part: Steps 1-4, statics and selection.

    Args:
        mesh: a mesh file, an in-memory mesh (file units), or an already posed part.
        screws: a screw file or a sequence of :class:`Screw`.
        config: parameters (paper defaults when None).
        cup: catalogue name, YAML file or :class:`CupModel`.
        units, up, transform, mass_kg, com, density_g_cm3: see :func:`vacfix.load_mesh`.
        search_budget: most configurations scored per n before candidates are thinned.
        progress: called with a message as each stage starts.

    Returns:
        The plan; ``plan.chosen`` is the configuration to deploy.
    """
    cfg = config or Config()
    say = progress or (lambda _m: None)
    cup_model = load_cup(cup)
    if isinstance(screws, (str, Path)):
        sf = load_screws(screws)
        screw_list = tuple(sf.screws)
        if mass_kg is None and sf.mass_kg is not None:
            mass_kg = sf.mass_kg
    else:
        screw_list = tuple(screws)
    if not screw_list:
        raise ConfigError("no screws given: pass --screws FILE with at least one screw")
    if isinstance(mesh, PosedMesh):
        part = mesh
    else:
        say(f"loading {mesh if not isinstance(mesh, trimesh.Trimesh) else 'mesh'}")
        com_arr = None if com is None else np.asarray(com, dtype=np.float64)
        part = load_mesh(mesh, units=units, up=up, transform=transform, mass_kg=mass_kg, com=com_arr, density_g_cm3=density_g_cm3)
    warnings = list(part.warnings)
    lo, hi = part.bounds
    span = np.maximum(hi - lo, 1e-9)
    for s in screw_list:
        if np.any(s.position < lo - 0.25 * span) or np.any(s.position > hi + 0.25 * span):
            warnings.append(
                f"screw {s.id!r} at {np.round(s.position, 1).tolist()} is far outside the part's bounding box: "
                "check that screw positions are in the posed frame (after --units/--up)"
            )

    record = find_candidates(part, cfg, cup_model, progress=say)
    idx = record.candidate_index
    if idx.size == 0:
        raise NoCandidates(
            f"{part.source}: no contact candidate survives Steps 1-3 ({', '.join(f'{k} {v:,}' for k, v in record.counts().items())}): "
            "the underside has no sealable, level region below the COM; check --up, or relax --theta/--seal-ratio/--delta"
        )
    cand = Candidates(
        points=record.points[idx],
        normals=record.normals[idx],
        cells=cell_of(record.points[idx, :2], lo[:2], cfg.cell_side_mm),
        record_index=idx,
    )
    loads = build_loads(part.mass_kg, part.com, screw_list)
    footprint = cfg.footprint_mm or cup_model.footprint_mm
    searches: dict[int, SearchResult] = {}
    for n in range(cfg.n_min, cfg.n_max + 1):
        say(f"step 4: searching {n}-module configurations over {idx.size:,} candidates")
        res = search_best(
            cand, n, part.com, loads, cup_model.radius_mm, cup_model.f_max_n, cfg.press_n,
            spacing=cfg.spacing, footprint=footprint, hull_rule=cfg.hull, budget=search_budget,
            grid_step=cfg.grid_mm, progress=say, shortlist=cfg.area_shortlist if cfg.model == "area" else 0,
        )
        searches[n] = res
        warnings.extend(res.messages)
        if res.config is None:
            warnings.append(_cells_message(cand, n, cfg.cell_side_mm) if cfg.spacing == "cells" else
                            f"no {n}-module configuration with modules at least {footprint:.0f} mm apart puts the COM inside the support region")

    params = area_params(cup_model, cfg)
    picked: dict[int, tuple[NDArray[np.int64], list[AreaVerdict] | None, float]] = {}
    for n, res in searches.items():
        if res.config is None:
            continue
        if cfg.model == "area":
            rows = res.shortlist if res.shortlist is not None and len(res.shortlist) else res.config[None]
            say(f"area model: re-evaluating {len(rows)} {n}-module configurations")
            best = None
            for row in rows:
                margin = float(hull_margin(part.com[:2], cand.points[row][None, :, :2], cup_model.radius_mm, cfg.hull)[0])
                verdicts = evaluate_area(cand.points[row], cand.normals[row], part.com, loads, params, cfg.press_n)
                key = _area_key(verdicts, margin)
                if best is None or key > best[0] or (key == best[0] and tuple(row) < tuple(best[1])):
                    best = (key, row, verdicts, margin)
            assert best is not None
            picked[n] = (best[1], best[2], best[3])
        else:
            picked[n] = (res.config, None, res.margin)

    def key_of(n: int) -> tuple[bool, float, float]:
        row, verdicts, margin = picked[n]
        if cfg.model == "area":
            assert verdicts is not None
            return _area_key(verdicts, margin)
        r = searches[n]
        return (r.holds_all, r.worst_threshold, r.margin)

    # Fewest modules that hold every screw; otherwise the best worst-screw threshold.
    chosen_n = next((n for n in sorted(picked) if key_of(n)[0]), None)
    if chosen_n is None and picked:
        chosen_n = max(picked, key=lambda n: (key_of(n)[1], key_of(n)[2], -n))

    if cfg.table_z_mm is not None:
        table_z = float(cfg.table_z_mm)
    elif chosen_n is not None:
        chosen_pts = cand.points[picked[chosen_n][0]]
        table_z = float(chosen_pts[:, 2].min() - cup_model.base_height_mm - cup_model.stroke_mm / 2)
    else:
        table_z = float(lo[2] - cup_model.base_height_mm - cup_model.stroke_mm / 2)

    by_n: dict[int, Configuration | None] = {}
    for n, res in searches.items():
        if n not in picked:
            by_n[n] = None
            continue
        row, verdicts_area, margin = picked[n]
        pts, nrm = cand.points[row], cand.normals[row]
        st, point_verdicts = evaluate_configuration(pts, nrm, part, screw_list, cup_model, cfg)
        if verdicts_area is None:
            verdicts_area = evaluate_area(pts, nrm, part.com, loads, params, cfg.press_n)
        rec_idx = cand.record_index[row]
        by_n[n] = Configuration(
            n=n,
            record_index=rec_idx,
            points=pts,
            normals=nrm,
            margin=margin,
            modules=_placement(pts, nrm, rec_idx, cup_model, table_z),
            verdicts=point_verdicts,
            alpha=st.alpha[0],
            beta=st.beta[0],
            search=res,
            area=tuple(verdicts_area),
            chosen_by=cfg.model,
        )
    chosen = by_n.get(chosen_n) if chosen_n is not None else None
    if chosen is not None:
        for m in chosen.modules:
            if not m.in_stroke:
                warnings.append(
                    f"module {m.id} needs an actuator extension of {m.extension_mm:.1f} mm, outside the "
                    f"0-{cup_model.stroke_mm:.0f} mm stroke: raise or lower the table (--table-z) or use a longer actuator"
                )
        if not chosen.holds_all_by(cfg.model):
            if cfg.model == "area":
                detail = ", ".join(
                    f"{v.screw.id} (an admissible distribution exists only up to {a.lp.capacity if a.lp.feasible_at_zero else 0.0:.2f} N)"
                    for v, a in zip(chosen.verdicts, chosen.area) if not a.lp_holds
                )
            else:
                detail = ", ".join(
                    f"{v.screw.id} (needs {-v.worst_force:.2f} N of suction > {cup_model.f_max_n:g} N; holds up to {v.threshold:.2f} N)"
                    for v in chosen.verdicts if not v.holds
                )
            warnings.append(
                f"no configuration of {cfg.n_min}-{cfg.n_max} modules holds every screw at {cfg.press_n:g} N ({cfg.model} model); "
                f"the best ({chosen.n} modules) fails screw(s) {detail}"
            )
        off = [v.screw.id for v in chosen.verdicts if v.holds and not v.in_equilibrium]
        if off:
            warnings.append(
                f"the point model's least-squares forces for screw(s) {', '.join(off)} are not an equilibrium "
                f"(residual above {cfg.residual_tol:g} N / {cfg.residual_moment_tol:g} N·mm): the paper's verdict 'holds' is not physically checked there"
            )
    return Plan(
        part=part,
        screws=screw_list,
        cup=cup_model,
        config=cfg,
        record=record,
        by_n=by_n,
        searches=searches,
        chosen_n=chosen_n,
        table_z_mm=table_z,
        warnings=tuple(warnings),
    )
