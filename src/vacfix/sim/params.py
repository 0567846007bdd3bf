"""The numerical choices of the MuJoCo scene and of the press runs (:class:`SimParams`), with documented defaults.

The physics (stiffness, radius, f_max, mass, inertia) comes from the plan;
what is here is how finely and how long MuJoCo simulates it, and what counts
as holding. Each field says why its default is what it is; :mod:`vacfix.sim.scene`
says what the scene models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from vacfix.errors import ConfigError


@dataclass(frozen=True)
class SimParams:
    """Numerical choices of the MuJoCo scene and of the press runs.

    The physics (stiffness, radius, f_max, mass, inertia) comes from the plan;
    mu and the tolerances default to the plan's config when
    :func:`vacfix.sim.simulate_plan` builds these parameters.
    """

    mu: float = 0.5
    """Friction coefficient balloon/part (the plan's ``config.mu``)."""
    ring_spheres: int = 12
    """Spheres on each pad's ring (the area model's ring has 12 points)."""
    centre_sphere: bool = False
    """Add a sphere at the ring's centre (it carries load but no moment, so the
    cup would peel before the judge's ring does; off by default)."""
    sphere_ratio: float = 0.1
    """Ring sphere radius as a fraction of the cup radius."""
    pad_mass_ratio: float = 0.02
    """Mass of each pad body as a fraction of the part's mass (a disk of the cup's
    radius; weight compensated). Numerical only, as the armature."""
    damping_ratio: float = 1.0
    """Damping ratio zeta of each pad DOF carrying its 1/n share of the part
    (:meth:`Scene.pad_damping`)."""
    armature_steps: float = 1.0
    """Armature of each pad joint = this x its damping x timestep, so that the
    implicit damping changes a pad's velocity by at most 1/this of itself per
    step. Lighter pads ring against their contacts in a limit cycle (measured
    on a 0.5 kg box on 3 cups: 6 µm peak to peak without armature, 5 µm at
    0.5 with a 1 % pad, none at 1)."""
    contact_impedance: float = 0.99
    """MuJoCo contact impedance d (solimp, constant): static contact stiffness
    scales with 1 / (1 - d)."""
    timestep: float = 0.0005
    """Simulation step (s). 0.5 ms gives over ten steps per period of the stiffest
    part mode of a light part (sqrt(n k_n / m) = 950 rad/s for 0.1 kg on 3 cups
    of 30 N/mm, less with the pads' armature); the contacts' time constant is
    2 steps."""
    noslip_iterations: int = 0
    """MuJoCo's no-slip solver passes. Off: with impratio 10 the soft friction
    creeps by 3 µm/s at 97 % of the slide limit (0.3 % of the 1 mm tolerance
    per second; ``tests/test_sim_known_answers.py`` bounds it), and no-slip
    passes would double the cost of a step."""
    solver_tolerance: float = 1e-12
    """MuJoCo's solver tolerance. At the default 1e-8 a ring sphere carrying a
    few nm of penetration near peel flickers out of contact (measured: open 17 %
    of steps at 99 % of the peel press); at 1e-12 it does not, and the solver
    needs fewer iterations (it warm-starts from a converged answer)."""
    impratio: float = 10.0
    """Friction-to-normal impedance ratio (elliptic cones): stiffer friction."""
    place_s: float = 0.5
    """The part is set down gently: an upward force at its COM cancels its weight
    at first and falls linearly to zero over this long (s). Dropped at once (0),
    a tall part on two cups rocks its rings open and closed while it settles and
    comes to rest with friction locked in (measured: twice the bending moment the
    springs alone give, and a seal lost at half the press); set down, it settles
    into the springs' state."""
    settle_s: float = 0.3
    """Shortest settling time under gravity with suction on before a press (s),
    counted after ``place_s``; the bundled example's 2- and 3-cup plans (30 N/mm)
    are still by then."""
    settle_max_s: float = 2.0
    """Longest settling time (s): settling goes on past ``settle_s`` until the part is still."""
    settle_speed_mm_s: float = 0.01
    """'Still': COM speed below this (mm/s) and rotation rate below this (deg/s) ..."""
    settle_window_s: float = 0.05
    """... throughout this long (s)."""
    ramp_s: float = 0.6
    """Ramp from 0 to the required press (s): quasi-static, the balloons'
    damping force (2 / omega_v) dF/dt is 0.2 N (1 % of 18 N) on the bundled
    example at 30 N/mm (omega_v = sqrt(n k_n / m), the vertical mode)."""
    hold_s: float = 0.3
    """Hold at the required press (s)."""
    tol_mm: float = 1.0
    """Displacement tolerance of the COM from the settled pose (mm)."""
    tol_deg: float = 1.0
    """Tilt tolerance from the settled pose (degrees)."""
    threshold_max_n: float = 80.0
    """Largest press of the threshold ramp (N)."""
    threshold_rate_n_s: float = 40.0
    """Press rate of the rough threshold ramp (N/s)."""
    threshold_refine_s: float = 1.5
    """Duration of the second, slow threshold ramp from 0 to just above the rough
    threshold (s; 0: no second ramp)."""
    adhesion: bool = True
    """Suction on (the vacuum actuators)."""
    suction: Literal["centre", "adhesion"] = "centre"
    """How the vacuum pulls: ``"centre"`` (default), f_max between pad and part at
    the cup's centre along its normal (a ``general`` actuator on a site pair);
    ``"adhesion"``, MuJoCo's adhesion actuator, which spreads f_max over the
    pad's touching contacts, so its resultant follows them (see the module
    docstring for why that is not the default)."""
    seal_loss: bool = True
    """A cup whose ring opens loses its vacuum for the rest of the run."""
    seal_loss_s: float = 0.005
    """How long a ring sphere must stay out of contact before the seal counts as
    lost (s; ignores single-step contact flicker)."""

    def __post_init__(self) -> None:
        checks = {
            "mu": self.mu >= 0, "ring_spheres": self.ring_spheres >= 3, "sphere_ratio": 0 < self.sphere_ratio < 0.5,
            "pad_mass_ratio": self.pad_mass_ratio > 0, "damping_ratio": self.damping_ratio >= 0,
            "contact_impedance": 0 < self.contact_impedance < 1, "timestep": self.timestep > 0,
            "noslip_iterations": self.noslip_iterations >= 0, "solver_tolerance": self.solver_tolerance > 0,
            "impratio": self.impratio >= 1, "place_s": self.place_s >= 0, "settle_s": self.settle_s >= 0, "settle_max_s": self.settle_max_s >= 0,
            "settle_speed_mm_s": self.settle_speed_mm_s > 0, "settle_window_s": self.settle_window_s >= 0,
            "ramp_s": self.ramp_s > 0, "hold_s": self.hold_s >= 0, "tol_mm": self.tol_mm > 0, "tol_deg": self.tol_deg > 0,
            "threshold_max_n": self.threshold_max_n > 0, "threshold_rate_n_s": self.threshold_rate_n_s > 0,
            "threshold_refine_s": self.threshold_refine_s >= 0,
            "seal_loss_s": self.seal_loss_s >= 0, "suction": self.suction in ("centre", "adhesion"),
        }
        bad = [k for k, ok in checks.items() if not (ok and (isinstance(getattr(self, k), str) or math.isfinite(float(getattr(self, k)))))]
        if bad:
            raise ConfigError(f"simulation parameters out of range: {', '.join(f'{k}={getattr(self, k)!r}' for k in bad)}")
