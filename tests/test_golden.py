"""Regression: stage counts and chosen configurations (golden file, regenerated only by scripts/regen_golden.py).

The paper profile's two-module optimum must also be the configuration vacfix 0.1's exact search chose
(``paper_v01`` in the golden file, recorded from that version with ``knn_ties="index"``).
"""

from __future__ import annotations

import json

import pytest

from golden import GOLDEN, cases, summarize

CASES = cases()


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_case_matches_golden(case):
    golden = json.loads(GOLDEN.read_text())["cases"][case["name"]]
    got = summarize(case)
    for profile in ("default", "paper"):
        assert got[f"counts_{profile}"] == golden[f"counts_{profile}"]
        want = golden[f"best2_{profile}"]
        have = got[f"best2_{profile}"]
        assert (want is None) == (have is None)
        if want is not None:
            assert have["record_index"] == want["record_index"]
            assert have["holds"] == want["holds"]
            assert have["worst_n"] == pytest.approx(want["worst_n"], rel=1e-6) if want["worst_n"] is not None else have["worst_n"] is None
    if "plan_default" in golden:
        assert got["plan_default"] == golden["plan_default"]
    v01 = golden.get("paper_v01")
    if v01 is not None:
        assert got["best2_paper"]["record_index"] == v01["2"]
        assert got["counts_paper"] == v01["counts"]
