"""A tiny problem file for the CLI tests (N = 4, two methods: each command runs in < 2 s)."""

from __future__ import annotations

from pathlib import Path

TINY_CLI = """\
name = "tiny-cli"
description = "double integrator, box sets, N = 4"

[problem]
horizon = 4

[system]
A = [[1.0, 0.5], [0.0, 1.0]]
B = [[0.125], [0.5]]

[sets]
state = { box = { lower = [-5.0, -2.0], upper = [5.0, 2.0] } }
input = { box = { lower = [-1.0], upper = [1.0] } }
disturbance = { box = { lower = [-0.02, -0.02], upper = [0.02, 0.02] } }
terminal = { box = { lower = [-1.0, -1.0], upper = [1.0, 1.0] } }

[initial]
x0 = [1.5, 0.0]

[cost]
Q = [[1.0, 0.0], [0.0, 1.0]]
R = [[0.1]]

[simulation]
runs = 3
seed = 0
disturbance = "uniform"
stop = "horizon"
figure_trajectories = 3

[comparison]
methods = ["algorithm1-exact", "algorithm1-paper-milp"]
"""


def write_problem(directory: Path, text: str = TINY_CLI, name: str = "tiny.toml") -> Path:
    """Write a problem file into ``directory`` and return its path."""
    path = directory / name
    path.write_text(text)
    return path
