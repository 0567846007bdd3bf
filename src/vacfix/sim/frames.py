"""Video frames of one screw's press in MuJoCo, rendered offscreen (``vacfix simulate --video``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError
from vacfix.sim.press import PressLoad, Segment
from vacfix.sim.simulator import Simulator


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
