"""A tiny problem file for the CLI tests (N = 4, two methods: each command runs in < 2 s)."""

from __future__ import annotations

from pathlib import Path

from problem_texts import tiny_problem

TINY_CLI = tiny_problem("tiny-cli", 4, """\
[simulation]
runs = 3
seed = 0
disturbance = "uniform"
stop = "horizon"
figure_trajectories = 3

[comparison]
methods = ["algorithm1-exact", "algorithm1-paper-milp"]
""")


def write_problem(directory: Path, text: str = TINY_CLI, name: str = "tiny.toml") -> Path:
    """Write a problem file into ``directory`` and return its path."""
    path = directory / name
    path.write_text(text)
    return path
