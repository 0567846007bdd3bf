"""Regression: stage counts and chosen configurations of every shared mesh (golden file).

The golden values are regenerated only by ``python scripts/regen_golden.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from golden import GOLDEN, cases, summarize

CASES = cases()


@pytest.mark.skipif(not CASES, reason="../shared/meshes is not beside the repository")
@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_case_matches_golden(case):
    golden = json.loads(GOLDEN.read_text())["cases"][case["name"]]
    got = summarize(case)
    assert got["counts"] == golden["counts"]
    assert got["chosen_n"] == golden["chosen_n"]
    assert got["holds_all"] == golden["holds_all"]
    for n, pts in golden["by_n"].items():
        if pts is None:
            assert got["by_n"][n] is None
        else:
            np.testing.assert_allclose(got["by_n"][n], pts, atol=1e-3)
