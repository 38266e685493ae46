"""Scenarios: problem files (TOML data) and the builder that turns them into Problems.

``load("example1")`` returns the shipped scenario of that name; any other string is read as
a path to a problem file.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from selftrig.scenarios.build import BuiltProblem, build_problem
from selftrig.scenarios.files import Scenario, load_file, parse_scenario

__all__ = ["BuiltProblem", "Scenario", "build_problem", "list_scenarios", "load",
           "parse_scenario", "scenario_path"]


def list_scenarios() -> list[str]:
    """Return the names of the shipped scenarios (the paper's examples)."""
    data = resources.files("selftrig.scenarios") / "data"
    return sorted(p.name[:-5] for p in data.iterdir() if p.name.endswith(".toml"))


def scenario_path(name: str) -> Path:
    """Return the path of a shipped scenario file or of a user file."""
    if name in list_scenarios():
        return Path(str(resources.files("selftrig.scenarios") / "data" / f"{name}.toml"))
    return Path(name)


def load(name_or_path: str, *, variant: str | None = None) -> Scenario:
    """Load a shipped scenario by name (``example1``..``example3``) or a problem file path."""
    sc = load_file(scenario_path(name_or_path))
    return sc.with_variant(variant) if variant else sc
