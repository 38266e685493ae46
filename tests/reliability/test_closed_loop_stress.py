"""Closed loops from states on and near the facets of X*_0 never violate and never refuse."""

from __future__ import annotations

import pytest
from stress import stress


def test_stress_closed_loops_default() -> None:
    """About 400 checked steps on random 2-3 state, 1-3 input systems: 0 violations/refusals."""
    counts = stress(400, seed=1, max_horizon=8)
    assert counts.runs > 0 and counts.steps >= 400
    assert counts.violations == 0, counts.failures
    assert counts.refusals == 0, counts.failures


@pytest.mark.slow
def test_stress_closed_loops_many() -> None:
    """The docs/reliability.md figure: >= 10^5 steps, 0 violations, 0 refusals."""
    counts = stress(100_000, seed=2, starts=6, max_horizon=12)
    assert counts.violations == 0, counts.failures
    assert counts.refusals == 0, counts.failures
