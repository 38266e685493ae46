"""Fixtures of the simulation tests."""

from __future__ import annotations

import pytest
from sim_helpers import K_LQR, FeedbackController, example1

from selftrig.systems import Problem


@pytest.fixture
def problem() -> Problem:
    """Example 1 data, horizon 20, from x0 = (2, 1) where the fake LQR controller is safe."""
    return example1(x0=(2.0, 1.0))


@pytest.fixture
def controller() -> FeedbackController:
    """LQR gain of Example 1, held two steps."""
    return FeedbackController(K_LQR, hold=2)
