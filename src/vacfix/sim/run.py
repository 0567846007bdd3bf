"""The plan check in MuJoCo, and the press-and-measure loop, the per-screw verdict and the frames it runs on.

One loop (:meth:`Simulator.press`) drives every run: the press f·a applied
at the screw point along the screw axis, both following the part as it moves
(``xfrc_applied`` about the COM), the tool torque tau·a, a piecewise-linear
press profile, the cups' seals watched, and the part's displacement and tilt
measured from a reference pose (the pose settled under gravity with suction
on). The verdict, the dynamic threshold ramp, the repeatability cycles
(``vacfix.sim.experiments``) and the video frames all call it.

Timing (defaults of :class:`~vacfix.sim.scene.SimParams`): step 0.5 ms;
settle at least 0.3 s (until the part is still); the verdict ramps smoothly
to the required press in 0.6 s and holds it 0.3 s; the dynamic threshold (the
press at which the part first leaves the tolerances, 1 mm / 1 deg by default)
comes from a ramp at 40 N/s up to 80 N, refined by a 1.5 s ramp to just above
what it found.

The pieces live beside this module, which checks a whole plan
(:func:`simulate_plan`): :mod:`vacfix.sim.press` (the load, the profile, the
trace), :mod:`vacfix.sim.simulator` (:class:`Simulator`, the loop) and
:mod:`vacfix.sim.frames` (video frames); every name stays importable from here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.io.plan_file import PlanFile
from vacfix.results import Configuration
from vacfix.sim.frames import render_frames
from vacfix.sim.params import SimParams
from vacfix.sim.press import Pose, PressLoad, Segment, Trace, rotation_vector
from vacfix.sim.scene import scene_from_plan
from vacfix.sim.simulator import Simulator

MODELS = ("compliance", "lp", "point")
"""The quasi-static models MuJoCo is compared with: the judge first."""


Verdicts = dict[str, dict[str, tuple[bool, float | None]]]
"""screw id -> model name -> (holds, threshold N or None = never/unknown)."""


def model_verdicts(config: Configuration) -> Verdicts:
    """The quasi-static verdicts of one configuration, per screw and model (holds, threshold or None for never)."""
    out: Verdicts = {}
    for v in config.verdicts:
        out[str(v.screw.id)] = {name: (bool(getattr(v, name).holds), _num(getattr(v, name).threshold)) for name in MODELS}
    return out


def _num(v: Any) -> float | None:
    return None if v is None or not math.isfinite(float(v)) else float(v)


def _round(v: float, digits: int) -> float | None:
    return None if not math.isfinite(v) else round(v, digits)


def default_params(plan: PlanFile) -> SimParams:
    """SimParams with the plan's friction and the judge's tolerances."""
    cfg = plan.config
    return SimParams(mu=float(cfg.mu), tol_mm=float(cfg.move_tol_mm), tol_deg=float(cfg.tilt_tol_deg))


def simulate_plan(plan: PlanFile, params: SimParams | None = None, screw_ids: list[str] | None = None,
                  mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None, n_values: list[int] | None = None) -> dict[str, Any]:
    """Per configuration and screw: MuJoCo's verdict and threshold beside each quasi-static model's.

    Returns:
        ``params``, ``press_n``, ``configurations`` (n -> rows), ``agreement``
        and ``model_holds_mujoco_fails``. A row has ``id``, ``mujoco_holds``,
        ``mujoco_threshold_n`` (None: never up to the ramp's end),
        ``max_displacement_mm``, ``max_tilt_deg``, ``seal_lost``, ``blew_up``, ``settled``, ``models``
        (name -> holds, threshold_n, agrees) and, flat for older readers,
        ``point_*``, ``compliance_*`` and ``area_holds`` / ``area_capacity_n``
        (the LP). ``agreement`` has ``pairs`` and per model the rows with a
        verdict, the agreeing ones and the percentage (``models``), plus
        ``point`` and ``area`` (the LP) counts for older readers.
        ``model_holds_mujoco_fails`` lists every row where a model says
        "holds" at the required press and MuJoCo fails.
    """
    p = params or default_params(plan)
    press = float(plan.config.press_n)
    out: dict[str, Any] = {"params": dict(p.__dict__), "press_n": press, "configurations": {}}
    ns = n_values or [n for n, v in plan.configurations.items() if v is not None]
    total = 0
    counts = {m: {"pairs": 0, "agree": 0} for m in MODELS}
    false_holds: list[dict[str, Any]] = []
    for n in ns:
        cfg = plan.configurations.get(n)
        if cfg is None:
            continue
        sim = Simulator(scene_from_plan(plan, n, mesh), p)
        verdicts = model_verdicts(cfg)
        rows = []
        for s in plan.screws:
            sid = str(s.id)
            if screw_ids and sid not in screw_ids:
                continue
            v = sim.verdict(np.asarray(s.position, float), np.asarray(s.axis, float), float(s.torque), press)
            row = _screw_row(sid, v, verdicts.get(sid, {}))
            for name, m in row["models"].items():
                counts[name]["pairs"] += 1
                counts[name]["agree"] += int(m["agrees"])
                if m["holds"] and not row["mujoco_holds"]:
                    false_holds.append({"n": n, "id": sid, "model": name, "model_threshold_n": m["threshold_n"],
                                        "mujoco_threshold_n": row["mujoco_threshold_n"],
                                        "max_displacement_mm": row["max_displacement_mm"], "max_tilt_deg": row["max_tilt_deg"],
                                        "seal_lost": v["seal_lost"]})
            total += 1
            rows.append(row)
        out["configurations"][str(n)] = rows
    out["agreement"] = {
        "pairs": total,
        "models": {m: {**c, "percent": round(100.0 * c["agree"] / c["pairs"], 1) if c["pairs"] else None} for m, c in counts.items()},
        "point": counts["point"]["agree"],
        "area": counts["lp"]["agree"],
        "compliance": counts["compliance"]["agree"],
    }
    out["model_holds_mujoco_fails"] = false_holds
    return out


def _screw_row(sid: str, v: dict[str, Any], verdicts: dict[str, tuple[bool, float | None]]) -> dict[str, Any]:
    """One screw's row of :func:`simulate_plan`: MuJoCo's verdict (``v``, :meth:`Simulator.verdict`) beside each
    model's (``verdicts``: model name -> holds, threshold), and the flat ``point_*`` / ``compliance_*`` / ``area_*``
    keys for older readers."""
    mj_holds = bool(v["holds"])
    row: dict[str, Any] = {
        "id": sid,
        "mujoco_holds": mj_holds,
        "mujoco_threshold_n": _round(v["threshold_n"], 3),
        "max_displacement_mm": round(v["max_displacement_mm"], 4),
        "max_tilt_deg": round(v["max_tilt_deg"], 4),
        "seal_lost": v["seal_lost"],
        "blew_up": v["blew_up"],
        "settled": v["settled"],
        "models": {},
    }
    for name in MODELS:
        mv = verdicts.get(name)
        if mv is None:
            continue
        holds, thr = mv
        row["models"][name] = {"holds": holds, "threshold_n": thr, "agrees": holds == mj_holds}
    for name, (hk, tk) in (("point", ("point_holds", "point_threshold_n")), ("compliance", ("compliance_holds", "compliance_threshold_n")),
                           ("lp", ("area_holds", "area_capacity_n"))):
        m = row["models"].get(name)
        row[hk], row[tk] = (m["holds"], m["threshold_n"]) if m else (None, None)
    return row


__all__ = [
    "MODELS",
    "Pose",
    "PressLoad",
    "Segment",
    "Simulator",
    "Trace",
    "Verdicts",
    "default_params",
    "model_verdicts",
    "render_frames",
    "rotation_vector",
    "simulate_plan",
]
