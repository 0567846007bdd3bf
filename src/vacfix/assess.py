"""All three models on one configuration: the verdicts a plan reports for each screw."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vacfix import _warmup
from vacfix.config import Config
from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.models.compliance import ComplianceParams, evaluate
from vacfix.models.loads import LoadCases
from vacfix.models.lp import lp_bounds
from vacfix.models.point import candidate_columns, point_cases
from vacfix.results import ModelVerdict, ScrewVerdict
from vacfix.search.key import holds


def compliance_params(cup: CupModel, config: Config) -> ComplianceParams:
    """The judge's parameters from the cup file and the config."""
    return ComplianceParams(
        radius=cup.radius_mm,
        f_max=cup.f_max_n,
        mu=config.mu,
        k_normal=cup.stiffness_normal_n_mm,
        k_tangential=cup.stiffness_tangential_n_mm,
        move_tol_mm=config.move_tol_mm,
        tilt_tol_deg=config.tilt_tol_deg,
    )


def _per_screw_min(values: NDArray[np.float64], screw: NDArray[np.int64], n_screws: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Worst value of each screw's load cases, and which load case it is."""
    best = np.full(n_screws, np.inf)
    which = np.full(n_screws, -1, dtype=np.int64)
    for k, s in enumerate(screw.tolist()):
        if which[s] < 0 or values[k] < best[s]:
            best[s] = values[k]
            which[s] = k
    return best, which


def assess(
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    com: NDArray[np.float64],
    screws: Sequence[Screw],
    loads: LoadCases,
    cup: CupModel,
    config: Config,
) -> tuple[tuple[ScrewVerdict, ...], dict[str, NDArray[np.float64]]]:
    """Per-screw verdicts of one configuration by the compliance judge, the LP bound and the point model.

    Returns:
        The verdicts, and the affine force coefficients for the curves:
        'point_alpha', 'point_beta', 'cup_alpha', 'cup_beta', each (S, n).
    """
    _warmup.wait("report")
    press = config.press_n
    n = points.shape[0]
    judge = "point" if config.profile == "paper" else "compliance"
    comp = evaluate(points, normals, com, loads.w0, loads.w1, compliance_params(cup, config))
    c_thr, c_case = _per_screw_min(comp.threshold, loads.screw, loads.n_screws)

    cols = candidate_columns(points, normals, com)
    out = np.zeros((loads.n_cases, 3))
    forces = np.zeros((loads.n_cases, 2, n))
    point_cases(cols, np.arange(n, dtype=np.int64), np.zeros(n), -loads.w0, -loads.w1, np.arange(loads.n_cases, dtype=np.int64),
                cup.f_max_n, -math.inf, out=out, record=True, f_out=forces)
    p_thr, p_case = _per_screw_min(out[:, 0], loads.screw, loads.n_screws)

    lp = lp_bounds(points, normals, com, loads.w0, loads.w1, cup.radius_mm, cup.f_max_n, config.mu)
    lp_cap = np.array([b.capacity if b.feasible_at_zero else 0.0 for b in lp])
    l_thr, _ = _per_screw_min(lp_cap, loads.screw, loads.n_screws)

    a = cols.T  # (6, n)
    verdicts = []
    for s, screw in enumerate(screws):
        kc, kp = int(c_case[s]), int(p_case[s])
        f = forces[kp, 0] + press * forces[kp, 1]
        residual = a @ f + (loads.w0[kp] + press * loads.w1[kp])
        disp, tilt = comp.motion(kc, press)
        pj = int(out[kp, 2])
        verdicts.append(ScrewVerdict(
            screw=screw,
            judge=judge,
            compliance=ModelVerdict(bool(holds(c_thr[s], press)), float(c_thr[s]), comp.limit_text(kc)),
            lp=ModelVerdict(bool(holds(l_thr[s], press)), float(l_thr[s]), "no admissible distribution" if l_thr[s] <= 0 else ""),
            point=ModelVerdict(bool(holds(p_thr[s], press)), float(p_thr[s]),
                               f"overload at contact {pj + 1}" if math.isfinite(p_thr[s]) and pj >= 0 else ""),
            cup_forces=comp.cup_forces(kc, press),
            point_forces=f,
            residual_force=float(np.linalg.norm(residual[:3])),
            residual_moment=float(np.linalg.norm(residual[3:])),
            in_equilibrium=bool(np.linalg.norm(residual[:3]) <= config.residual_tol and np.linalg.norm(residual[3:]) <= config.residual_moment_tol),
            displacement_mm=disp,
            tilt_deg=tilt,
        ))
    first = [int(c_case[s]) for s in range(len(screws))]
    curves = {
        "point_alpha": np.array([forces[int(p_case[s]), 0] for s in range(len(screws))]),
        "point_beta": np.array([forces[int(p_case[s]), 1] for s in range(len(screws))]),
        "cup_alpha": np.array([comp.wrench0[k, :, 2] for k in first]),
        "cup_beta": np.array([comp.wrench1[k, :, 2] for k in first]),
    }
    return tuple(verdicts), curves
