"""Shared fixtures: meshes built in code, and the shared real meshes."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml
from hypothesis import HealthCheck, settings

settings.register_profile("ci", derandomize=True, max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=300, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
os.environ.setdefault("VACFIX_WARMUP", "0")  # no background compiling beside the tests (tests/test_warmup.py turns it on)

REPO = Path(__file__).resolve().parents[1]
SHARED_MESHES = REPO.parent / "shared" / "meshes"


def box_at(lo, hi) -> trimesh.Trimesh:
    """Axis-aligned box from corner lo to corner hi."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi - lo, transform=trimesh.transformations.translation_matrix((lo + hi) / 2))


def hollow_box_with_wall() -> tuple[trimesh.Trimesh, list[tuple[np.ndarray, np.ndarray]]]:
    """A closed box with two cavities separated by an internal wall.

    Returns the mesh and the XY footprints (lo, hi) of the cavities: a ray
    through a cavity crosses four surfaces, elsewhere two.
    """
    outer = box_at([0, 0, 0], [40, 20, 10])
    cav_a = (np.array([2.0, 2.0, 2.0]), np.array([18.0, 18.0, 8.0]))
    cav_b = (np.array([22.0, 2.0, 2.0]), np.array([38.0, 18.0, 8.0]))
    parts = [outer]
    for lo, hi in (cav_a, cav_b):
        cav = box_at(lo, hi)
        cav.invert()
        parts.append(cav)
    mesh = trimesh.util.concatenate(parts)
    return mesh, [(cav_a[0][:2], cav_a[1][:2]), (cav_b[0][:2], cav_b[1][:2])]


def load_cases() -> list[dict]:
    path = SHARED_MESHES / "cases.yaml"
    if not path.exists():
        return []
    return yaml.safe_load(path.read_text())["cases"]


@pytest.fixture(scope="session")
def casing_part():
    from vacfix.examples import CASING_MASS_KG, CASING_MESH
    from vacfix.inputs.mesh import load_mesh

    return load_mesh(CASING_MESH, mass_kg=CASING_MASS_KG)


@pytest.fixture(scope="session")
def casing_record(casing_part):
    from vacfix.candidates import find_candidates

    return find_candidates(casing_part)


@pytest.fixture(autouse=True)
def _forget_signals():
    """A test that signals its own process leaves the signal record of vacfix.io.signals set; the next
    in-process run (which installs no handlers of its own, e.g. a batch) would then see that old Ctrl-C."""
    yield
    from vacfix.io import signals

    signals._received.clear()
    signals._delivered.clear()


@pytest.fixture
def fork_deliveries(monkeypatch):
    """Fork forced on (vacfix._forked.fork_allowed), and per Forked.result call whether the child delivered it
    (False: no child, or the parent did the child's share again after it failed). Set ``fork_allowed`` to
    ``lambda: False`` on ``vacfix._forked`` to compare with one process."""
    import vacfix._forked

    delivered: list[bool] = []
    real = vacfix._forked.Forked.result

    def spy(self):
        got = real(self)
        delivered.append(self.delivered)
        return got

    monkeypatch.setattr(vacfix._forked.Forked, "result", spy)
    monkeypatch.setattr(vacfix._forked, "fork_allowed", lambda: True)
    return delivered
