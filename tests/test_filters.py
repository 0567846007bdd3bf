"""Each filter on a shape whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from vacfix.candidates import find_candidates
from vacfix.candidates.filters import filter_continuity, filter_seal
from vacfix.candidates.raycast import VerticalRayCaster
from vacfix.candidates.record import KEPT, STAGES
from vacfix.config import Config
from vacfix.inputs.mesh import load_mesh


def dome(radius=50.0):
    """A spherical cap resting on its flat face, turned over: a dome whose underside curves."""
    sphere = trimesh.creation.icosphere(5, radius=radius)
    return sphere


@pytest.mark.parametrize("theta", [30.0, 45.0, 60.0])
def test_inclination_keeps_exactly_points_within_theta(theta):
    part = load_mesh(dome(), mass_kg=1.0)
    record = find_candidates(part, Config(theta_deg=theta))
    angle = np.degrees(np.arccos(np.clip(record.normals[:, 2], -1, 1)))
    kept = record.dropped_at != STAGES.index("inclination")
    np.testing.assert_array_equal(kept, angle <= theta)
    np.testing.assert_allclose(record.inclination_deg, angle)


def test_visibility_keeps_exactly_the_lowest_hit(casing_record):
    r = casing_record
    past_vis = r.dropped_at > STAGES.index("visibility")
    dropped_vis = r.dropped_at == STAGES.index("visibility")
    lowest = np.zeros(r.n_points, bool)
    # Lowest hit of each ray computed independently from the z values.
    order = np.lexsort((r.points[:, 2], r.ray))
    first = np.r_[True, r.ray[order][1:] != r.ray[order][:-1]]
    lowest[order[first]] = True
    incl_ok = r.dropped_at != STAGES.index("inclination")
    np.testing.assert_array_equal(past_vis, incl_ok & lowest)
    np.testing.assert_array_equal(dropped_vis, incl_ok & ~lowest)


def test_below_com_is_strict(casing_record):
    r = casing_record
    support = r.in_set("P_support")
    assert np.all(r.points[support, 2] < r.com[2])
    dropped = r.dropped_by("below_com")
    assert np.all(r.points[dropped, 2] >= r.com[2])


def test_seal_ring_on_plate_with_hole():
    plate = _plate_with_square_hole()
    caster = VerticalRayCaster(plate.vertices, plate.faces)
    r = 8.7
    points = np.array([[0.0, 0.0, 0.0], [7.5, 0.0, 0.0], [20.0, 20.0, 0.0], [12.0, 0.0, 0.0]])
    keep, ratio, disk_ok = filter_seal(caster, points, r, 60, 5.0, 0.9, disk_rays=64)
    # Centre over the 6 x 6 mm hole: the ring (r = 8.7) sits on solid plate, but the disk test sees the hole.
    assert ratio[0] == 1.0 and not disk_ok[0] and not keep[0]
    # Ring passing through the hole: some rays miss.
    assert ratio[1] < 0.9 and not keep[1]
    assert ratio[2] == 1.0 and keep[2] and disk_ok[2]
    assert keep[3]  # the ring clears the hole (12 - 8.7 > 3 mm half-width)


def _plate_with_square_hole():
    """A 1 mm-thick 60 x 60 mm plate with a 6 x 6 mm square hole at the origin."""
    xs = np.arange(-30.0, 31.0, 3.0)
    quads = []
    for x0, x1 in zip(xs[:-1], xs[1:]):
        for y0, y1 in zip(xs[:-1], xs[1:]):
            if -3 <= x0 < 3 and -3 <= y0 < 3:
                continue
            quads.append((x0, x1, y0, y1))
    v, f = [], []
    for x0, x1, y0, y1 in quads:
        for z in (0.0, 1.0):
            base = len(v)
            v += [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
            f += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return trimesh.Trimesh(np.array(v), np.array(f), process=True)


def test_continuity_rejects_a_step_and_not_a_flat():
    x, y = np.meshgrid(np.arange(-20.0, 20.1, 1.0), np.arange(-20.0, 20.1, 1.0))
    z = np.where(x.ravel() > 5, 3.0, 0.0)
    pts = np.column_stack([x.ravel(), y.ravel(), z])
    keep, max_dz = filter_continuity(pts, pts, 8.7, 2.5)
    dist_to_step = np.abs(pts[:, 0] - 5.5)
    near = dist_to_step < 8.7 - 0.5
    far = dist_to_step > 8.7 + 0.5
    assert not keep[near].any()
    assert keep[far].all()
    np.testing.assert_allclose(max_dz[near], 3.0)
    # A tilted plane steeper than delta / r fails everywhere; a gentle one passes.
    for slope, ok in ((0.2, True), (0.4, False)):
        p = np.column_stack([x.ravel(), y.ravel(), slope * x.ravel()])
        assert filter_continuity(p, p, 8.7, 2.5)[0].all() == ok


def test_stage_counts_never_increase(casing_record):
    counts = list(casing_record.counts().values())
    assert counts == sorted(counts, reverse=True)
    assert counts[-1] == len(casing_record.candidate_index)
    assert (casing_record.dropped_at == KEPT).sum() == counts[-1]


def test_why_explains_each_stage(casing_record):
    r = casing_record
    for stage in list(STAGES):
        idx = np.flatnonzero(r.dropped_by(stage))
        assert idx.size, f"the example should exercise the {stage} filter"
        assert "dropped by" in r.why(idx[0])
    assert "kept" in r.why(r.candidate_index[0])
