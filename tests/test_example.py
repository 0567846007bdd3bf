"""The bundled casing: each underside feature is rejected by the stage SPEC assigns."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from vacfix.candidates.record import KEPT, STAGES
from vacfix.config import Config
from vacfix.examples import CASING_MESH, CASING_SCREWS, casing_features
from vacfix.inputs.screws import load_screws

F = casing_features()
R = 8.7


def rect_distance(xy, x, y):
    dx = np.maximum(np.maximum(x[0] - xy[:, 0], xy[:, 0] - x[1]), 0)
    dy = np.maximum(np.maximum(y[0] - xy[:, 1], xy[:, 1] - y[1]), 0)
    return np.hypot(dx, dy)


def inside(xy, x, y, inset=0.0):
    return (xy[:, 0] > x[0] + inset) & (xy[:, 0] < x[1] - inset) & (xy[:, 1] > y[0] + inset) & (xy[:, 1] < y[1] - inset)


def stage_of(record, mask):
    return set(np.asarray(record.dropped_at[mask]).tolist())


def test_example_is_what_the_issue_asks(casing_part):
    ext = casing_part.mesh.extents
    assert 190 < ext[0] < 210 and 110 < ext[1] < 130 and 55 < ext[2] < 70
    assert casing_part.watertight
    screws = load_screws(CASING_SCREWS)
    assert [s.id for s in screws.screws] == [str(i) for i in range(9)]
    assert screws.mass_kg == pytest.approx(1.19)


def test_holes_rejected_by_seal(casing_record):
    r = casing_record
    xy, low = r.points[:, :2], r.hit_order == 0
    for hole in F["holes"]:
        d = np.hypot(*(xy - hole["center"]).T)
        # Rays up through the hole meet the inside of the top first: not below the COM.
        through = low & (d < hole["radius"] - 0.2)
        assert through.any()
        assert stage_of(r, through) == {STAGES.index("below_com")}
        assert np.all(r.points[through, 2] > 40)
        # Points whose seal ring runs across the hole fail the seal.
        ring_crosses = low & (np.abs(d - R) < 1.0)
        assert ring_crosses.sum() > 10
        assert stage_of(r, ring_crosses) == {STAGES.index("seal")}


def test_slot_rejected_by_continuity(casing_record):
    r = casing_record
    xy, low = r.points[:, :2], r.hit_order == 0
    s = F["slot"]
    floor = low & inside(xy, s["x"], s["y"], 0.5)
    assert floor.sum() > 20
    assert stage_of(r, floor) == {STAGES.index("continuity")}
    # Its floor is depth above the surrounding surface, and within the seal height.
    assert np.nanmin(r.max_dz[floor]) >= s["depth"] - 0.5
    near = low & (rect_distance(xy, s["x"], s["y"]) < R - 2 * np.sqrt(2))
    assert not np.any(r.dropped_at[near] == KEPT)


def test_emboss_rejected_by_continuity(casing_record):
    r = casing_record
    xy, low = r.points[:, :2], r.hit_order == 0
    for pocket in F["emboss"]:
        floor = low & inside(xy, pocket["x"], pocket["y"], 0.3)
        assert floor.sum() >= 4
        assert stage_of(r, floor) == {STAGES.index("continuity")}
        near = low & (rect_distance(xy, pocket["x"], pocket["y"]) < R - 2 * np.sqrt(2))
        assert not np.any(r.dropped_at[near] == KEPT)


def _rib_tip(rib):
    hw = rib["tip_width"] / 2
    if rib["axis"] == "y":
        return [rib["at"] - hw, rib["at"] + hw], [rib["from"], rib["to"]]
    return [rib["from"], rib["to"]], [rib["at"] - hw, rib["at"] + hw]


def test_ribs_rejected_by_continuity(casing_record):
    r = casing_record
    xy, low = r.points[:, :2], r.hit_order == 0
    for rib in F["ribs"]:
        x, y = _rib_tip(rib)
        on = low & inside(xy, x, y)
        assert on.sum() > 20
        assert STAGES.index("continuity") in stage_of(r, on)
        assert KEPT not in stage_of(r, on)
        near = low & (rect_distance(xy, x, y) < R - 2 * np.sqrt(2))
        assert not np.any(r.dropped_at[near] == KEPT)


def bowl_normal_error(record):
    """Degrees between each candidate's normal and the analytic bowl normal."""
    idx = record.candidate_index
    pts = record.points[idx]
    # The SVD normals follow the analytic bowl z = 8 (x/100)^2 + 5 (y/60)^2.
    gx, gy = 16 * pts[:, 0] / 100**2, 10 * pts[:, 1] / 60**2
    analytic = np.column_stack([-gx, -gy, np.ones(len(pts))])
    analytic /= np.linalg.norm(analytic, axis=1, keepdims=True)
    err = np.degrees(np.arccos(np.clip(np.sum(analytic * record.normals[idx], axis=1), -1, 1)))
    on_bowl = np.abs(pts[:, 2] - (8 * (pts[:, 0] / 100) ** 2 + 5 * (pts[:, 1] / 60) ** 2)) < 0.05
    assert on_bowl.mean() > 0.95
    return err[on_bowl]


def test_smooth_bowl_keeps_candidates(casing_record):
    # Far from every feature, the curved underside is good support.
    assert len(casing_record.candidate_index) > 500
    assert np.all(casing_record.points[casing_record.candidate_index, 2] < casing_record.com[2])
    # The paper's 3D neighbourhoods (k = 50 on a 2 mm grid reach ~8 mm) take in
    # the cavity floor 6 mm above the underside, which tilts the normals.
    err = bowl_normal_error(casing_record)
    assert np.median(err) > 2.0


def test_visible_neighbourhoods_give_true_normals(casing_part):
    from vacfix.candidates import find_candidates

    record = find_candidates(casing_part, Config(normal_neighbors="visible"))
    err = bowl_normal_error(record)
    assert np.median(err) < 0.2
    assert np.percentile(err, 95) < 2.0


def test_visible_neighbours_are_stricter(casing_part, casing_record):
    from vacfix.candidates import find_candidates

    strict = find_candidates(casing_part, Config(continuity_neighbors="visible"))
    assert strict.counts()["P3"] == casing_record.counts()["P3"]
    kept_strict = set(strict.candidate_index.tolist())
    assert kept_strict <= set(casing_record.candidate_index.tolist())
    assert len(kept_strict) < len(casing_record.candidate_index)


def test_seal_disk_is_stricter(casing_part, casing_record):
    from vacfix.candidates import find_candidates

    strict = find_candidates(casing_part, Config(seal_disk=True))
    assert strict.counts()["P3"] <= casing_record.counts()["P3"]
    assert set(strict.candidate_index.tolist()) <= set(np.flatnonzero(casing_record.in_set("P3")).tolist())


@pytest.mark.skipif(importlib.util.find_spec("manifold3d") is None, reason="manifold3d (the [dev] extra) regenerates the example")
def test_example_regenerates_identically(tmp_path):
    import trimesh

    from vacfix.examples import build_casing

    build_casing.write(tmp_path)
    shipped = trimesh.load(CASING_MESH)
    fresh = trimesh.load(tmp_path / "casing.stl")
    np.testing.assert_allclose(np.sort(fresh.vertices, axis=0), np.sort(shipped.vertices, axis=0), atol=1e-6)
    assert (tmp_path / "casing.screws.yaml").read_text() == CASING_SCREWS.read_text()
