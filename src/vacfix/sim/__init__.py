"""Dynamic check in MuJoCo (the optional ``[sim]`` extra).

* :mod:`vacfix.sim.scene`: the scene: the part on sprung balloon pads running
  the judge's physics; MJCF text.
* :mod:`vacfix.sim.run`: the one press-and-measure loop, the per-screw verdict,
  the plan check against the quasi-static models, video frames.
* :mod:`vacfix.sim.experiments`: the repeatability study and the rigid-clamp comparison.
* :mod:`vacfix.sim.montecarlo`: random draws from an uncertainty set, the fraction that hold per screw.

Importing this package does not import MuJoCo; building a :class:`Simulator` does.
"""

from vacfix.sim.experiments import clamp_scene, experiments, run_cycles
from vacfix.sim.montecarlo import Draws, MonteCarloResult, draw_members, monte_carlo, monte_carlo_plan
from vacfix.sim.run import (
    MODELS,
    PressLoad,
    Segment,
    Simulator,
    Trace,
    default_params,
    model_verdicts,
    render_frames,
    simulate_plan,
)
from vacfix.sim.scene import (
    MM,
    Scene,
    SimParams,
    inertia_from_mesh,
    require_mujoco,
    scene_from_contacts,
    scene_from_plan,
    scene_xml,
)

__all__ = [
    "MM",
    "MODELS",
    "Draws",
    "MonteCarloResult",
    "PressLoad",
    "Scene",
    "Segment",
    "SimParams",
    "Simulator",
    "Trace",
    "clamp_scene",
    "default_params",
    "draw_members",
    "experiments",
    "inertia_from_mesh",
    "model_verdicts",
    "monte_carlo",
    "monte_carlo_plan",
    "render_frames",
    "require_mujoco",
    "run_cycles",
    "scene_from_contacts",
    "scene_from_plan",
    "scene_xml",
    "simulate_plan",
]
