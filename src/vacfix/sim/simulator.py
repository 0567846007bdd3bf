"""The compiled scene that runs presses (:class:`Simulator`): settling, the one press-and-measure loop, the seals,
the per-screw verdict and the dynamic threshold (:mod:`vacfix.sim.run` says how they are timed)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.sim.mjcf import ring_sphere_names, scene_xml
from vacfix.sim.params import SimParams
from vacfix.sim.press import Pose, PressLoad, Segment, Trace, rotation_vector
from vacfix.sim.scene import MM, Scene, require_mujoco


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
