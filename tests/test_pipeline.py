"""The pipeline's choices: profiles, reach as a constraint, plain words when nothing is admissible."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import vacfix
from vacfix.inputs.cups import CupModel
from vacfix.inputs.screws import Screw
from vacfix.pipeline import plan

CUP = CupModel(name="t", radius_mm=8.7, f_max_n=5.7, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
DOWN = np.array([0.0, 0.0, -1.0])


def _box(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))


def stepped_plate(step: float) -> trimesh.Trimesh:
    """A 160 x 100 mm plate whose left half's underside is `step` mm below the right half's."""
    left = _box([-80, -50, -step], [0, 50, 10])
    right = _box([0, -50, 0], [80, 50, 10])
    return trimesh.util.concatenate([left, right])


def test_reach_is_a_constraint_and_the_plan_says_why_nothing_is_admissible():
    """Every configuration that puts the COM inside its support needs both levels; the stroke covers only one."""
    short = CupModel(name="short", radius_mm=8.7, f_max_n=5.7, stroke_mm=5.0, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
    screws = [Screw("a", np.array([0.0, 0.0, 10.0]), DOWN)]
    p = plan(stepped_plate(20.0), screws, mass_kg=0.4, com=[0.0, 0.0, 5.0], cup=short, config=vacfix.Config(time_limit_s=5))
    assert all(c is None for c in p.by_n.values())
    assert any("stroke" in w and "span" in w for w in p.warnings)
    # with a long enough stroke the same part is planned, and every module is within it
    long = CupModel(name="long", radius_mm=8.7, f_max_n=5.7, stroke_mm=50.0, stiffness_normal_n_mm=30.0, stiffness_tangential_n_mm=15.0)
    q = plan(stepped_plate(20.0), screws, mass_kg=0.4, com=[0.0, 0.0, 5.0], cup=long, config=vacfix.Config(time_limit_s=5))
    assert q.chosen is not None
    for m in q.chosen.modules:
        assert -1e-9 <= m.extension_mm <= long.stroke_mm + 1e-9


def test_no_chosen_module_is_outside_its_stroke_on_the_example(casing_part):
    from vacfix.examples import CASING_SCREWS

    p = plan(casing_part, CASING_SCREWS, cup=CUP, config=vacfix.Config(time_limit_s=3))
    for c in p.by_n.values():
        assert c is not None
        for m in c.modules:
            assert 0.0 <= m.extension_mm <= CUP.stroke_mm
        z = [m.contact_z for m in c.modules]
        assert max(z) - min(z) <= CUP.stroke_mm


def test_too_few_cells_is_said_plainly():
    part = _box([-20, -20, 0], [20, 20, 10])
    p = plan(part, [Screw("a", np.array([0.0, 0.0, 10.0]), DOWN)], mass_kg=0.1, cup=CUP, config=vacfix.Config(time_limit_s=2))
    assert p.by_n[3] is None
    assert any("cell" in w and "at most" in w for w in p.warnings)


@pytest.mark.parametrize("profile", ["default", "paper"])
def test_both_profiles_report_all_three_models(casing_part, profile):
    from vacfix.examples import CASING_SCREWS

    p = plan(casing_part, CASING_SCREWS, cup=CUP, config=vacfix.Config(profile=profile, time_limit_s=2, n_max=2))
    c = p.by_n[2]
    assert c is not None and p.judge == ("point" if profile == "paper" else "compliance")
    for v in c.verdicts:
        assert v.judge == p.judge
        assert v.verdict is (v.point if profile == "paper" else v.compliance)
        assert v.compliance.threshold <= v.lp.threshold * (1 + 1e-7) + 1e-7  # the LP bounds the judge


def test_a_flat_part_under_light_screws_gets_a_configuration_before_any_proof():
    """Every bound 'never fails': best-first alone expanded 370,000 node tuples without reaching a
    leaf; the seed's lattice enumeration gives it a configuration at once."""
    import trimesh

    from vacfix.config import Config
    from vacfix.inputs.screws import Screw
    from vacfix.pipeline import plan

    box = trimesh.creation.box(extents=(200, 140, 30))
    box.apply_translation([0, 0, 15])
    down = np.array([0, 0, -1.0])
    screws = [Screw("a", np.array([0.0, 0.0, 30.0]), down), Screw("b", np.array([-40.0, 10.0, 30.0]), down)]
    p = plan(box, screws, mass_kg=0.5, config=Config(grid_mm=5.0, n_min=3, n_max=3, time_limit_s=0, search_budget=2_000))
    s = p.searches[3]
    assert s.config is not None and s.worst >= 18.0
    assert p.by_n[3] is not None and p.by_n[3].holds_all
    assert not any("no admissible" in w or "support region" in w for w in p.warnings)
