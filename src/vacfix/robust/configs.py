"""A plan's configurations over the uncertainty set: each assessed, the chosen one with its COM polygons.

:func:`assess_configurations` shares the work with a forked child when a second core is free
(:class:`vacfix._forked.Forked`): the chosen (or largest) configuration here, the others and the polygons
there; the record is the same either way.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from vacfix.config import Config
from vacfix.inputs.cups import CupModel
from vacfix.inputs.mesh import PosedMesh
from vacfix.inputs.screws import Screw
from vacfix.robust.polygon import POLYGON_NOTE, ComPolygon, com_polygons
from vacfix.robust.uncertainty import UncertaintySet
from vacfix.robust.worst import RobustAssessment, assess_robust


def judge_kind(config: Config) -> str:
    """The judge a config's profile plans by: the point model (paper) or the compliance model."""
    return "point" if config.profile == "paper" else "compliance"


def assess_one(c: Any, plan: Any, uset: UncertaintySet, seed: int) -> RobustAssessment | None:
    """One configuration (of the plan's part, screws, cup and config) over the set, without polygons."""
    if c is None:
        return None
    return assess_robust(c.points, c.normals, plan.part.com, plan.part.mass_kg, plan.screws, plan.cup, plan.config, uset,
                         polygon=False, seed=seed)


def assess_configurations(configs: dict[int, Any], plan: Any, uset: UncertaintySet, seed: int,
                          polygons_of: int | None = None) -> dict[int, RobustAssessment | None]:
    """Each configuration over the set, configuration ``polygons_of`` with its COM polygons.

    Configuration ``polygons_of`` (else the largest, the costliest) is assessed here; the others and the
    polygons on a forked child when a second core is free (:class:`vacfix._forked.Forked`: the same result,
    here, without one)."""
    from vacfix._forked import Forked

    present = [k for k, c in configs.items() if c is not None]
    mine = polygons_of if polygons_of in present else max(present, default=None)
    poly_c = configs.get(polygons_of) if polygons_of is not None else None

    def theirs() -> tuple[dict[int, RobustAssessment | None], Polygons | None]:
        by = {k: assess_one(c, plan, uset, seed) for k, c in configs.items() if k != mine}
        return by, (None if poly_c is None else polygons(poly_c, plan, uset))

    with Forked(theirs, allowed=None if len(present) > 1 or poly_c is not None else False) as other:
        by = {} if mine is None else {mine: assess_one(configs[mine], plan, uset, seed)}
        their_by, poly = other.result()
    by |= their_by
    out = {k: by[k] for k in configs}
    if polygons_of is not None and poly is not None and (a := out.get(polygons_of)) is not None:
        out[polygons_of] = add_polygons(a, poly)
    return out


class Polygons(NamedTuple):
    """A configuration's COM robustness polygons and the seconds they took."""

    polygon: ComPolygon
    """The other quantities at their worst."""
    nominal: ComPolygon
    """The other quantities nominal."""
    seconds: float


def polygons(c: Any, plan: Any, uset: UncertaintySet) -> Polygons:
    """Configuration c's (of the plan's part, screws, cup and config) COM polygons and the seconds they took."""
    return polygons_of(c.points, c.normals, plan.part, plan.screws, plan.cup, plan.config, uset)


def polygons_of(points: NDArray[np.float64], normals: NDArray[np.float64], part: PosedMesh, screws: Sequence[Screw], cup: CupModel,
                config: Config, uset: UncertaintySet) -> Polygons:
    """The COM polygons (others at their worst, others nominal) and the seconds they took."""
    from vacfix.assess import compliance_params

    t0 = time.perf_counter()
    poly, poly_nominal = com_polygons(judge_kind(config), points, normals, part.com, part.mass_kg, screws,
                                      params=compliance_params(cup, config), f_max=cup.f_max_n, press_n=config.press_n, uset=uset)
    return Polygons(poly, poly_nominal, time.perf_counter() - t0)


def add_polygons(a: RobustAssessment, poly: Polygons) -> RobustAssessment:
    """The assessment with its COM polygons."""
    samples = {**a.samples, "polygon_directions": a.uncertainty.polygon_directions}
    return dataclasses.replace(a, polygon=poly.polygon, polygon_nominal=poly.nominal, samples=samples, notes=(*a.notes, POLYGON_NOTE),
                               time_s=a.time_s + poly.seconds)


def with_polygons(a: RobustAssessment, points: NDArray[np.float64], normals: NDArray[np.float64], part: PosedMesh,
                  screws: Sequence[Screw], cup: CupModel, config: Config) -> RobustAssessment:
    """The assessment with its COM robustness polygons (others at their worst, others nominal)."""
    return add_polygons(a, polygons_of(points, normals, part, screws, cup, config, a.uncertainty))
