"""Reading one configuration of plan.json (its modules, its verdict per screw, its search) back into a Configuration."""

from __future__ import annotations

import math

import numpy as np

from vacfix.inputs.screws import Screw
from vacfix.io.plan_fields import _Fields
from vacfix.results import Configuration, ModelVerdict, Module, ScrewVerdict
from vacfix.search.exact import SearchOutcome


def _screw(f: _Fields, screws_by_id: dict[str, Screw], judge: str, n: int) -> ScrewVerdict:
    sid = f.str_("id")
    if sid not in screws_by_id:
        raise f.fail("id", f"names screw {sid!r}, which is not among inputs.screws")

    def verdict(key: str) -> ModelVerdict:
        v = f.obj(key)
        return ModelVerdict(v.bool_("holds"), v.num("threshold_n", none=math.inf), v.str_("limit"))

    return ScrewVerdict(
        screw=screws_by_id[sid], judge=judge, compliance=verdict("compliance"), lp=verdict("lp"), point=verdict("point"),
        cup_forces=f.array("cup_forces_n", (n,)), point_forces=f.array("point_forces_n", (n,)),
        residual_force=f.num("residual_force_n"), residual_moment=f.num("residual_moment_nmm"), in_equilibrium=f.bool_("in_equilibrium"),
        displacement_mm=f.num("displacement_mm"), tilt_deg=f.num("tilt_deg"),
    )


def _configuration(f: _Fields, key: int, screws: tuple[Screw, ...], judge: str, n_points: int) -> Configuration:
    n = f.int_("n", lo=1)
    if n != key:
        raise f.fail("n", f"is {n} but the entry is configurations.{key}")
    s = len(screws)
    idx = f.array("record_index", (n,))
    if np.any(idx < 0) or np.any(idx >= n_points) or np.any(idx != np.round(idx)):
        raise f.fail("record_index", f"must hold indices into the stage record's {n_points:,} points")
    srch = f.obj("search")
    counts = srch.get("counts")
    if not isinstance(counts, dict) or not all(isinstance(v, int) and not isinstance(v, bool) for v in counts.values()):
        raise srch.fail("counts", "must map names to integers")
    mods = []
    for k, m in enumerate(f.list_("modules")):
        mf = _Fields(m, f"{f.path}.modules[{k}]", f.source)
        normal = mf.array("normal", (3,))
        mods.append(Module(id=mf.int_("id", lo=1), x=mf.num("x_mm"), y=mf.num("y_mm"), contact_z=mf.num("contact_z_mm"),
                           normal=(float(normal[0]), float(normal[1]), float(normal[2])), tilt_deg=mf.num("tilt_deg"),
                           seat_flatness_mm=mf.num("seat_flatness_mm"), extension_mm=mf.num("extension_mm"), candidate=mf.int_("candidate", lo=0)))
    if len(mods) != n:
        raise f.fail("modules", f"has {len(mods)} entries for {n} modules")
    by_id = {x.id: x for x in screws}
    verdicts = tuple(_screw(_Fields(v, f"{f.path}.screws[{k}]", f.source), by_id, judge, n) for k, v in enumerate(f.list_("screws")))
    if [v.screw.id for v in verdicts] != [x.id for x in screws]:
        raise f.fail("screws", f"must list the {s} screws of inputs.screws in order")
    config = idx.astype(np.int64)
    access = f.data.get("access")
    if access is not None and not isinstance(access, dict):
        raise f.fail("access", "must be an object or null")
    return Configuration(
        n=n, record_index=config, points=f.array("points", (n, 3)), normals=f.array("normals", (n, 3)), margin=f.num("margin_mm"),
        table_z_mm=f.num("table_z_mm"), modules=tuple(mods), verdicts=verdicts,
        point_alpha=f.array("point_alpha", (s, n)), point_beta=f.array("point_beta", (s, n)),
        cup_alpha=f.array("cup_alpha", (s, n)), cup_beta=f.array("cup_beta", (s, n)),
        search=SearchOutcome(n=n, config=config, worst=srch.num("worst_n", none=math.inf), margin=srch.num("margin_mm"),
                             bound=srch.num("bound_n", none=math.inf), proven=srch.bool_("proven"), time_s=srch.num("time_s"),
                             counts=dict(counts)),
        access=access,
    )
