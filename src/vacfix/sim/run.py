"""The press-and-measure loop, the per-screw verdict and the plan check.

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
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError
from vacfix.io.plan_file import PlanFile
from vacfix.results import Configuration
from vacfix.sim.scene import MM, Scene, SimParams, require_mujoco, ring_sphere_names, scene_from_plan, scene_xml

MODELS = ("compliance", "lp", "point")
"""The quasi-static models MuJoCo is compared with: the judge first."""


class Segment(NamedTuple):
    """One piece of a press profile: the press goes from the previous segment's
    end value (0 at the start) to ``press_n`` over ``duration_s``."""

    duration_s: float
    """Length of the segment (s)."""
    press_n: float
    """Press at the segment's end (N)."""
    torque_sign: float = 1.0
    """Multiplies the load's tool torque during the segment (0 = no torque)."""
    smooth: bool = False
    """Smoothstep (3 s^2 - 2 s^3) instead of a straight line: the press rate is 0
    at both ends, so the balloons' damping carries no load when the press is at
    its top and no mode rings at the corner."""


@dataclass(frozen=True)
class PressLoad:
    """Where and how the tool loads the part."""

    point_mm: NDArray[np.float64]
    """(3,) mm, world frame at the start of the press: the screw point (the tool
    contact), carried with the part from then on."""
    axis: NDArray[np.float64]
    """(3,) direction the tool pushes, world frame at the start (normalised)."""
    torque_nmm: float = 0.0
    """Tool torque about the axis (N·mm)."""

    def __post_init__(self) -> None:
        norm = float(np.linalg.norm(self.axis))
        if not (math.isfinite(norm) and norm > 0):
            raise ConfigError(f"press axis must be a non-zero vector, got {self.axis!r}")
        object.__setattr__(self, "axis", np.asarray(self.axis, float) / norm)
        object.__setattr__(self, "point_mm", np.asarray(self.point_mm, float).reshape(3))


class Pose(NamedTuple):
    """The part's pose."""

    com: NDArray[np.float64]
    """(3,) COM, m, world frame."""
    rot: NDArray[np.float64]
    """(3, 3) body rotation, world frame."""


def rotation_vector(r: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3,) axis * angle (rad) of a rotation matrix."""
    angle = math.acos(max(-1.0, min(1.0, (float(np.trace(r)) - 1.0) / 2.0)))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    s = math.sin(angle)
    if s < 1e-9:
        return w / 2.0  # small angle: the skew part is the rotation vector
    return w * (angle / (2.0 * s))


@dataclass(frozen=True)
class Trace:
    """One simulated press, sampled every step."""

    press: NDArray[np.float64]
    """(T,) applied press (N)."""
    displacement_mm: NDArray[np.float64]
    """(T,) COM displacement from the reference pose (mm); inf once the simulation blew up."""
    tilt_deg: NDArray[np.float64]
    """(T,) rotation from the reference pose (degrees)."""
    time_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """(T,) time since the press started (s)."""
    offset_mm: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """(3,) COM displacement at the end, world frame (mm)."""
    rotation_rad: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """(3,) rotation vector at the end (rotation · reference^T), world frame (rad)."""
    seal_lost_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    """(n,) time into the press each cup lost its seal (s; 0 = before it), nan = still sealed."""

    def exceeds(self, tol_mm: float, tol_deg: float) -> NDArray[np.bool_]:
        """(T,) samples where the part is out of tolerance."""
        return np.asarray(~((self.displacement_mm < tol_mm) & (self.tilt_deg < tol_deg)))

    def first_exceed_press(self, tol_mm: float, tol_deg: float) -> float:
        """The press at the first out-of-tolerance sample (N), inf if none."""
        bad = np.flatnonzero(self.exceeds(tol_mm, tol_deg))
        return float(self.press[bad[0]]) if bad.size else math.inf


class Simulator:
    """A compiled scene that runs presses."""

    def __init__(self, scene: Scene, params: SimParams | None = None) -> None:
        mj = require_mujoco()
        self.mj = mj
        self.scene = scene
        self.params = params or SimParams()
        self.model = mj.MjModel.from_xml_string(scene_xml(scene, self.params))
        self.data = mj.MjData(self.model)
        self.body = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, "part")
        self.n_cups = scene.n_cups
        # geom id -> the cup whose ring sphere it is (-1: not a ring sphere)
        self._ring_cup = np.full(self.model.ngeom, -1, dtype=np.int64)
        for j in range(self.n_cups):
            for name in ring_sphere_names(j, self.params):
                self._ring_cup[mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_GEOM, name)] = j
        self._open_steps = np.zeros(self.n_cups, dtype=np.int64)
        self._n_ring_total = self.n_cups * self.params.ring_spheres + (self.n_cups if self.params.centre_sphere else 0)
        self.sealed = np.ones(self.n_cups, dtype=bool)
        """(n,) cups still holding their vacuum."""
        self.seal_lost_at_s = np.full(self.n_cups, math.nan)
        """(n,) simulated time (since the reset) each cup lost its seal, nan = sealed."""
        self.time_s = 0.0
        """Simulated time since the reset (s)."""
        self.settle_steps = 0
        """Steps the last :meth:`settle` took."""
        self.settled = False
        """Whether the part came to rest in the last :meth:`settle` (else it was still
        moving after ``settle_max_s``: e.g. tipping over under gravity alone)."""
        self.reset()

    def reset(self) -> None:
        """Back to the initial state (springs at rest, suction on if enabled)."""
        self.mj.mj_resetData(self.model, self.data)
        self.data.ctrl[: self.n_cups] = 1.0 if self.params.adhesion else 0.0
        self.data.ctrl[self.n_cups :] = self.scene.extra_ctrl
        self._open_steps[:] = 0
        self.sealed[:] = True
        self.seal_lost_at_s[:] = math.nan
        self.time_s = 0.0
        self.mj.mj_forward(self.model, self.data)

    def pose(self) -> Pose:
        """The part's current pose."""
        return Pose(self.data.xipos[self.body].copy(), self.data.xmat[self.body].reshape(3, 3).copy())

    def part_speed(self) -> tuple[float, float]:
        """The part's COM speed (mm/s) and angular speed (deg/s) now."""
        d = self.data
        dof = self.model.jnt_dofadr[self.model.body_jntadr[self.body]]
        v, w_local = d.qvel[dof : dof + 3], d.qvel[dof + 3 : dof + 6]  # free joint: origin velocity (world), angular (body)
        w = d.xmat[self.body].reshape(3, 3) @ w_local
        v_com = v + np.cross(w, d.xipos[self.body] - d.xpos[self.body])
        return float(np.linalg.norm(v_com)) / MM, math.degrees(float(np.linalg.norm(w)))

    def settle(self) -> Pose:
        """Reset, let the part settle under gravity with suction on, and return the settled pose.

        Sets the part down over ``place_s`` (its weight taken off at first, then
        handed to the balloons linearly), runs ``settle_s``, then on until the part has stayed slower than
        ``settle_speed_mm_s`` (and ``settle_speed_mm_s`` deg/s) for
        ``settle_window_s``, at most ``settle_max_s`` in all. The seals are not
        watched while settling (the contacts form in the first steps).
        """
        p = self.params
        self.reset()
        n_place = int(round(p.place_s / p.timestep))
        n_min = n_place + int(round(p.settle_s / p.timestep))
        n_max = max(n_min, n_place + int(round(p.settle_max_s / p.timestep)))
        n_window = max(1, int(round(p.settle_window_s / p.timestep)))
        weight = float(self.model.body_mass[self.body]) * -float(self.model.opt.gravity[2])
        lift = self.data.xfrc_applied[self.body]  # a view: force at the COM, world frame
        quiet = 0
        k = 0
        while k < n_max:
            lift[2] = weight * (1.0 - k / n_place) if k < n_place else 0.0
            self.mj.mj_step(self.model, self.data)
            k += 1
            if k >= n_min - n_window:
                lin, ang = self.part_speed()
                quiet = quiet + 1 if (lin < p.settle_speed_mm_s and ang < p.settle_speed_mm_s) else 0
                if k >= n_min and quiet >= n_window:
                    break
        lift[2] = 0.0
        self.time_s = k * p.timestep
        self.settle_steps = k
        self.settled = quiet >= n_window
        self.mj.mj_forward(self.model, self.data)
        return self.pose()

    def ring_contacts(self) -> NDArray[np.int64]:
        """(n,) number of each cup's ring spheres touching the part now."""
        con = self.data.contact
        if self.n_cups == 0 or len(con.dist) == 0:
            return np.zeros(self.n_cups, dtype=np.int64)
        touching = con.dist < 0
        geom = con.geom[touching]  # (c, 2)
        cup = np.maximum(self._ring_cup[geom[:, 0]], self._ring_cup[geom[:, 1]])
        return np.bincount(cup[cup >= 0], minlength=self.n_cups)[: self.n_cups]

    def _watch_seals(self) -> None:
        """Switch a cup's vacuum off for the rest of the run once its ring has been open for ``seal_loss_s``
        (with ``seal_loss``), or once no ring sphere touches at all (always: the cup is off the part)."""
        p = self.params
        if not (p.adhesion and self.n_cups):
            return
        if self.data.ncon >= self._n_ring_total and not np.any(self._open_steps):
            return  # every ring sphere touches (contacts exist only when touching): nothing to check
        touching = self.ring_contacts()
        is_open = touching < p.ring_spheres if p.seal_loss else touching == 0
        self._open_steps = np.where(is_open, self._open_steps + 1, 0)
        lost = self.sealed & (self._open_steps * p.timestep >= p.seal_loss_s - 1e-12)
        if np.any(lost):
            self.sealed &= ~lost
            self.seal_lost_at_s[lost] = self.time_s
            self.data.ctrl[: self.n_cups] = np.where(self.sealed, 1.0, 0.0)

    def press(self, load: PressLoad, profile: Sequence[Segment | tuple[float, float] | tuple[float, float, float]],
              reference: Pose | None = None, on_step: Callable[[int], None] | None = None) -> Trace:
        """Drive the part from its current state through a press profile: the one press-and-measure loop.

        Args:
            load: the screw point, axis and tool torque (the point is fixed to the
                part where it is now and follows it; so does the axis).
            profile: segments (duration s, press at its end N[, torque sign]).
            reference: pose the displacement and tilt are measured from
                (default: the current pose).
            on_step: called after every step with the step index (e.g. to render).

        Returns:
            The trace, sampled every step, with the seals lost during the press.
        """
        mj, m, d, p = self.mj, self.model, self.data, self.params
        segments = [Segment(*s) for s in profile]
        now = self.pose()
        ref = reference if reference is not None else now
        s_local = now.rot.T @ (load.point_mm * MM - now.com)  # the tool's contact point in the part's frame
        a_local = now.rot.T @ load.axis
        tau = load.torque_nmm * MM  # N·m
        steps = [max(1, int(round(s.duration_s / p.timestep))) for s in segments]
        total = int(sum(steps))
        press_log = np.empty(total)
        disp_log = np.empty(total)
        tilt_log = np.empty(total)
        t0 = self.time_s
        f_prev, k_all = 0.0, 0
        xipos, xmat, xfrc = d.xipos[self.body], d.xmat[self.body], d.xfrc_applied[self.body]  # views, updated in place
        ref_com, ref_rot = ref.com, ref.rot.reshape(9)
        for seg, n_steps in zip(segments, steps):
            for k in range(n_steps):
                frac = (k + 1) / n_steps
                f = f_prev + (seg.press_n - f_prev) * (frac * frac * (3.0 - 2.0 * frac) if seg.smooth else frac)
                rot = xmat.reshape(3, 3)
                a = rot @ a_local
                r = rot @ s_local  # COM -> tool point
                fx, fy, fz = f * a
                tq = seg.torque_sign * tau
                xfrc[:] = (fx, fy, fz, r[1] * fz - r[2] * fy + tq * a[0], r[2] * fx - r[0] * fz + tq * a[1], r[0] * fy - r[1] * fx + tq * a[2])
                mj.mj_step(m, d)
                self.time_s += p.timestep
                self._watch_seals()
                disp = math.sqrt(float(np.sum((xipos - ref_com) ** 2))) / MM
                cos = (float(np.dot(ref_rot, xmat)) - 1.0) / 2.0  # (trace(ref^T rot) - 1) / 2
                if not (math.isfinite(disp) and math.isfinite(cos)):  # the simulation blew up: the part is gone
                    disp, tilt = math.inf, 180.0
                else:
                    tilt = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
                press_log[k_all], disp_log[k_all], tilt_log[k_all] = f, disp, tilt
                k_all += 1
                if on_step is not None:
                    on_step(k_all - 1)
            f_prev = seg.press_n
        com, rot = xipos.copy(), xmat.reshape(3, 3).copy()
        d.xfrc_applied[self.body] = 0.0
        lost_at = np.maximum(self.seal_lost_at_s - t0, 0.0)  # 0: lost before this press
        finite = np.all(np.isfinite(com)) and np.all(np.isfinite(rot))
        offset = (com - ref.com) / MM if finite else np.full(3, math.inf)
        rotvec = rotation_vector(rot @ ref.rot.T) if finite else np.full(3, math.nan)
        return Trace(press=press_log, displacement_mm=disp_log, tilt_deg=tilt_log, time_s=np.arange(1, total + 1, dtype=np.float64) * p.timestep,
                     offset_mm=offset, rotation_rad=rotvec, seal_lost_s=lost_at)

    def run(self, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], torque_nmm: float, profile: list[tuple[float, float]],
            jitter_mm: NDArray[np.float64] | None = None, torque_sign: list[float] | None = None) -> Trace:
        """Settle, then follow a press profile [(duration s, press at its end N), ...] (measured from the settled pose)."""
        ref = self.settle()
        point = np.asarray(screw_mm, float) + (np.asarray(jitter_mm, float) if jitter_mm is not None else 0.0)
        signs = torque_sign or [1.0] * len(profile)
        segs = [Segment(float(dur), float(f), float(sg)) for (dur, f), sg in zip(profile, signs)]
        return self.press(PressLoad(point, np.asarray(axis, float), float(torque_nmm)), segs, ref)

    def threshold(self, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], torque: float) -> float:
        """The dynamic threshold: the press at which the part first leaves tolerance (N), inf if not up to
        ``threshold_max_n``.

        A ramp at ``threshold_rate_n_s`` finds it roughly (late by the lag of the
        softest mode, (2 / omega) x rate: 1.8 N for a 2-cup part rocking on its
        bending springs at 45 rad/s); a second ramp from 0 to 1.05 times that
        over ``threshold_refine_s`` finds it within (2 / omega) / threshold_refine_s
        of itself (3 % there).
        """
        p = self.params
        rough = self.run(screw_mm, axis, torque, [(p.threshold_max_n / p.threshold_rate_n_s, p.threshold_max_n)])
        first = rough.first_exceed_press(p.tol_mm, p.tol_deg)
        if not math.isfinite(first) or p.threshold_refine_s <= 0:
            return first
        top = min(1.05 * first, p.threshold_max_n)
        fine = self.run(screw_mm, axis, torque, [(p.threshold_refine_s, top)])
        refined = fine.first_exceed_press(p.tol_mm, p.tol_deg)
        return refined if math.isfinite(refined) else first

    def hold(self, load: PressLoad, press: float) -> dict[str, Any]:
        """Settle, ramp smoothly to the required press and hold it: did the part stay put?

        Returns:
            ``holds``, ``max_displacement_mm`` (largest finite), ``max_tilt_deg``,
            ``seal_lost`` (1-based cups whose seal opened), ``blew_up`` (the
            simulation diverged: the part counts as gone), ``settled`` (the part
            came to rest under gravity before the press).
        """
        p = self.params
        ref = self.settle()
        settled = self.settled
        tr = self.press(load, [Segment(p.ramp_s, press, smooth=True), Segment(p.hold_s, press)], ref)
        finite = np.isfinite(tr.displacement_mm)
        moved = float(np.max(tr.displacement_mm[finite], initial=0.0))
        tilted = float(tr.tilt_deg.max())
        holds = bool(np.all(finite) and moved < p.tol_mm and tilted < p.tol_deg)
        lost = [int(j) + 1 for j in np.flatnonzero(np.isfinite(tr.seal_lost_s))]
        return {"holds": holds, "max_displacement_mm": moved, "max_tilt_deg": tilted, "seal_lost": lost,
                "blew_up": not bool(np.all(finite)), "settled": settled}

    def verdict(self, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], torque: float, press: float) -> dict[str, Any]:
        """:meth:`hold` at the required press, then the dynamic threshold.

        Returns:
            :meth:`hold`'s keys and ``threshold_n`` (inf: never within the
            threshold ramp; if the part did not settle, a threshold near 0 means
            it was already on its way out).
        """
        out = self.hold(PressLoad(np.asarray(screw_mm, float), np.asarray(axis, float), float(torque)), press)
        out["threshold_n"] = self.threshold(screw_mm, axis, torque)
        return out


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
                mv = verdicts.get(sid, {}).get(name)
                if mv is None:
                    continue
                holds, thr = mv
                row["models"][name] = {"holds": holds, "threshold_n": thr, "agrees": holds == mj_holds}
                counts[name]["pairs"] += 1
                counts[name]["agree"] += int(holds == mj_holds)
                if holds and not mj_holds:
                    false_holds.append({"n": n, "id": sid, "model": name, "model_threshold_n": thr,
                                        "mujoco_threshold_n": row["mujoco_threshold_n"],
                                        "max_displacement_mm": row["max_displacement_mm"], "max_tilt_deg": row["max_tilt_deg"],
                                        "seal_lost": v["seal_lost"]})
            for name, (hk, tk) in (("point", ("point_holds", "point_threshold_n")), ("compliance", ("compliance_holds", "compliance_threshold_n")),
                                   ("lp", ("area_holds", "area_capacity_n"))):
                mv = row["models"].get(name)
                row[hk], row[tk] = (mv["holds"], mv["threshold_n"]) if mv else (None, None)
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


def render_frames(sim: Simulator, screw_mm: NDArray[np.float64], axis: NDArray[np.float64], press: float, folder: Path,
                  n_frames: int = 24, size: tuple[int, int] = (480, 360)) -> list[Path]:
    """PNG frames of one screw's ramp and hold, rendered offscreen (the verdict's press).

    Raises:
        ConfigError: when no OpenGL context can be made (set MUJOCO_GL=egl or osmesa).
    """
    import matplotlib.pyplot as plt

    mj = sim.mj
    try:
        renderer = mj.Renderer(sim.model, height=size[1], width=size[0])
    except Exception as exc:  # no display, no EGL/OSMesa
        raise ConfigError(f"no OpenGL context for offscreen rendering ({exc}); set MUJOCO_GL=egl or MUJOCO_GL=osmesa") from None
    p = sim.params
    ref = sim.settle()
    folder.mkdir(parents=True, exist_ok=True)
    cam = mj.MjvCamera()
    cam.lookat[:] = ref.com
    spread = float(np.max(np.ptp(sim.scene.contacts, axis=0))) if sim.n_cups else 0.05
    cam.distance = 4.0 * spread + 0.15
    cam.elevation, cam.azimuth = -25.0, 120.0
    total = int(round(p.ramp_s / p.timestep)) + int(round(p.hold_s / p.timestep))
    every = max(1, total // n_frames)
    paths: list[Path] = []

    def grab(k: int) -> None:
        if k % every == 0:
            renderer.update_scene(sim.data, camera=cam)
            path = folder / f"frame_{len(paths):03d}.png"
            plt.imsave(path, renderer.render())
            paths.append(path)

    try:
        sim.press(PressLoad(np.asarray(screw_mm, float), np.asarray(axis, float)), [Segment(p.ramp_s, press, smooth=True), Segment(p.hold_s, press)],
                  ref, on_step=grab)
    finally:
        renderer.close()
    return paths
