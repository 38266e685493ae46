"""The problem files in examples/ are valid, and msd3/msd4 are the ZOH of their models."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from selftrig.scenarios import load
from selftrig.systems.problem import zero_order_hold

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.name)
def test_example_problem_file_parses(path: Path) -> None:
    """Every examples/*.toml is a valid problem file with an initial state."""
    sc = load(str(path))
    assert sc.x0 and sc.methods


def test_msd3_is_the_zoh_of_its_continuous_model() -> None:
    """msd3.toml's A, B are the zero-order hold (T = 0.2) of the model in its header."""
    m, k, c, tau = 1.0, 1.0, 0.4, 0.5
    A = [[0, 1, 0], [-k / m, -c / m, 1 / m], [0, 0, -1 / tau]]
    B = [[0, 0], [0, 1 / m], [1 / tau, 0]]
    Ad, Bd = zero_order_hold(A, B, 0.2)
    seg = load(str(EXAMPLES / "msd3.toml")).segments[0]
    np.testing.assert_allclose(seg.A, Ad, atol=5e-7)
    np.testing.assert_allclose(seg.B, Bd, atol=5e-7)


def test_msd4_is_the_zoh_of_its_continuous_model() -> None:
    """msd4.toml's A, B are the zero-order hold (T = 0.2) of the two-mass model."""
    m1, m2, k1, k2, c1, c2 = 1.0, 0.5, 1.0, 0.6, 0.3, 0.2
    A = [[0, 1, 0, 0], [-(k1 + k2) / m1, -(c1 + c2) / m1, k2 / m1, c2 / m1],
         [0, 0, 0, 1], [k2 / m2, c2 / m2, -k2 / m2, -c2 / m2]]
    B = [[0, 0], [1 / m1, 0], [0, 0], [0, 1 / m2]]
    Ad, Bd = zero_order_hold(A, B, 0.2)
    seg = load(str(EXAMPLES / "msd4.toml")).segments[0]
    np.testing.assert_allclose(seg.A, Ad, atol=5e-7)
    np.testing.assert_allclose(seg.B, Bd, atol=5e-7)
