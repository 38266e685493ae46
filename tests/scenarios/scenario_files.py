"""Shared problem-file text for the scenario tests (a small double integrator, N = 5)."""

from __future__ import annotations

import tomllib
from typing import Any

from problem_texts import tiny_problem
from selftrig.scenarios import Scenario, parse_scenario

TINY = tiny_problem("tiny", 5, '[comparison]\nmethods = ["algorithm1-exact"]\n')

TIME_VARYING = """\
name = "tv"

[problem]
horizon = 4

[[system.segments]]
steps = [0, 1]
A = [[1.0, 0.5], [0.0, 1.0]]
B = [[0.125], [0.5]]

[[system.segments]]
steps = [2, 3]
A = [[1.0, 0.0], [0.0, 0.9]]
B = [[0.1], [0.5]]
input = { box = { lower = [-0.5], upper = [0.5] } }

[sets]
state = { box = { lower = [-5.0, -2.0], upper = [5.0, 2.0] } }
input = { box = { lower = [-1.0], upper = [1.0] } }
disturbance = { box = { lower = [-0.02, -0.02], upper = [0.02, 0.02] } }
terminal = { box = { lower = [-2.0, -1.0], upper = [2.0, 1.0] } }
"""


def edit(text: str, old: str, new: str) -> str:
    """Replace ``old`` (which must occur exactly once) by ``new``."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def parse(text: str, source: str = "t.toml") -> Scenario:
    """Parse TOML text as a problem file named ``source``."""
    data: dict[str, Any] = tomllib.loads(text)
    return parse_scenario(data, source)
