"""Reading plan.json's optional ``robustness`` section (:class:`vacfix.robust.plan.Robustness`), checked."""

from __future__ import annotations

import math

import numpy as np

from vacfix.errors import ConfigError
from vacfix.inputs.screws import Screw
from vacfix.io.plan_fields import _Fields
from vacfix.results import Configuration
from vacfix.robust.plan import MODES, Robustness
from vacfix.robust.polygon import ComPolygon
from vacfix.robust.uncertainty import GROUPS, uncertainty_from_dict
from vacfix.robust.worst import RobustAssessment, RobustScrew


def _press(f: _Fields, key: str) -> float:
    """A press (N) that may be null ('never')."""
    v = f.get(key)
    if v is None:
        return math.inf
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise f.fail(key, f"must be a press >= 0 in N or null ('never'), got {v!r:.60}")
    return float(v)


def _polygon(f: _Fields | None) -> ComPolygon | None:
    if f is None:
        return None
    dirs = f.array("directions", (None, 2))
    radius = f.array("radius_mm", (dirs.shape[0],), none=math.inf)
    if np.any(radius < 0):
        raise f.fail("radius_mm", "must hold distances >= 0")
    others = f.str_("others")
    if others not in ("worst", "nominal"):
        raise f.fail("others", "must be 'worst' or 'nominal'")
    return ComPolygon(com_xy=f.array("com_xy_mm", (2,)), directions=dirs, radius_mm=radius, com_scale=_press(f, "com_scale"),
                      others=others, tol_mm=f.num("tol_mm"))


def _assessment(f: _Fields, screws: tuple[Screw, ...]) -> RobustAssessment:
    try:
        uset = uncertainty_from_dict(f.obj("uncertainty").data, "uncertainty")
    except ConfigError as exc:
        raise f.fail("uncertainty", f"is not valid ({str(exc)[:160]})") from None
    kind = f.str_("judge")
    if kind not in ("compliance", "point"):
        raise f.fail("judge", "must be 'compliance' or 'point'")
    press = f.num("press_n")
    rows = []
    for k, x in enumerate(f.list_("screws")):
        sf = _Fields(x, f"{f.path}.screws[{k}]", f.source)
        by = sf.obj("by_group_n")
        if any(g not in GROUPS for g in by.data):
            raise sf.fail("by_group_n", f"names a group outside {', '.join(GROUPS)}")
        rows.append(RobustScrew(id=sf.str_("id"), nominal_n=_press(sf, "nominal_threshold_n"), nominal_limit=sf.str_("nominal_limit"),
                                worst_n=_press(sf, "worst_threshold_n"), worst_limit=sf.str_("worst_limit"), upper_n=_press(sf, "worst_found_n"),
                                driver=sf.str_("driver"), by_group={g: _press(by, g) for g in by.data}, worst_case=dict(sf.obj("worst_case").data),
                                press_n=press))
    if [r.id for r in rows] != [s.id for s in screws]:
        raise f.fail("screws", f"must list the {len(screws)} screws of inputs.screws in order")
    notes = f.list_("notes")
    if not all(isinstance(t, str) for t in notes):
        raise f.fail("notes", "must be a list of text")
    return RobustAssessment(kind=kind, press_n=press, uncertainty=uset, screws=tuple(rows), samples=dict(f.obj("samples").data),
                            polygon=_polygon(f.opt_obj("polygon")), polygon_nominal=_polygon(f.opt_obj("polygon_nominal")),
                            time_s=f.num("time_s"), notes=tuple(notes))


def _n_key(f: _Fields, key: str) -> int:
    if not (isinstance(key, str) and key.isdigit() and 1 <= int(key) <= 4):
        raise f.fail(key, "is not a number of modules (1-4)")
    return int(key)


def _opt_n(f: _Fields, key: str) -> int | None:
    v = f.get(key)
    if v is not None and (isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4):
        raise f.fail(key, f"must be a number of modules (1-4) or null, got {v!r:.60}")
    return v


def read_robustness(top: _Fields, screws: tuple[Screw, ...], configs: dict[int, Configuration | None]) -> Robustness | None:
    """plan.json's optional ``robustness`` section, checked (None when the file has none)."""
    if top.data.get("robustness") is None:
        return None
    f = top.obj("robustness")
    mode = f.str_("mode")
    if mode not in MODES:
        raise f.fail("mode", f"must be one of {', '.join(MODES)}")
    try:
        uset = uncertainty_from_dict(f.obj("uncertainty").data, "uncertainty")
    except ConfigError as exc:
        raise f.fail("uncertainty", f"is not valid ({str(exc)[:160]})") from None
    cf = f.obj("configurations")
    assessments: dict[int, RobustAssessment | None] = {}
    for key, value in cf.data.items():
        n = _n_key(cf, key)
        if n not in configs:
            raise cf.fail(key, "names a configuration the plan does not have")
        assessments[n] = None if value is None else _assessment(_Fields(value, f"{cf.path}.{key}", cf.source), screws)
    chosen_n = _opt_n(f, "chosen_n")
    nominal = None
    points = None
    nf = f.opt_obj("nominal")
    if nf is not None:
        nominal = _assessment(nf, screws)
        if nf.get("points") is not None:
            points = nf.array("points", (None, 3))
    searches = f.obj("searches")
    for key in searches.data:
        _n_key(searches, key)
        searches.obj(key)
    messages = f.list_("messages")
    if not all(isinstance(t, str) for t in messages):
        raise f.fail("messages", "must be a list of text")
    return Robustness(uncertainty=uset, mode=mode, assessments=assessments, chosen_n=chosen_n, robust_n=_opt_n(f, "robust_n"),
                      nominal_n=_opt_n(f, "nominal_n"), nominal=nominal, nominal_points=points, messages=tuple(messages),
                      searches={int(k): dict(v) for k, v in searches.data.items()}, time_s=f.num("time_s"))
