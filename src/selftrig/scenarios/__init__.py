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
    """Return the path of a shipped scenario file or of a user file.

    Parameters
    ----------
    name : str
        A shipped scenario name (see :func:`list_scenarios`) or a file path.

    Returns
    -------
    pathlib.Path
        The shipped file of that name, else ``Path(name)`` (not checked for existence).
    """
    if name in list_scenarios():
        return Path(str(resources.files("selftrig.scenarios") / "data" / f"{name}.toml"))
    return Path(name)


def load(name_or_path: str, *, variant: str | None = None) -> Scenario:
    """Load a shipped scenario by name (``example1``..``example3``) or a problem file path.

    Parameters
    ----------
    name_or_path : str
        A shipped scenario (see :func:`list_scenarios`) or the path of a problem file.
    variant : str, optional
        A ``[variants.NAME]`` table of the file to apply (see :meth:`Scenario.with_variant`).

    Returns
    -------
    Scenario
        The parsed, validated file; nothing is computed until :attr:`Scenario.built` (or
        :func:`build_problem`) is used.

    Raises
    ------
    ProblemFileError
        A missing or malformed file, or an unknown variant.

    Examples
    --------
    >>> from selftrig.scenarios import load
    >>> sc = load("example1")
    >>> sc.name, sc.nx, sc.nu, sc.horizon
    ('example1', 2, 1, 'minimal')
    >>> sc.x0[0].tolist(), sc.methods[0]
    ([10.0, 6.0], 'algorithm1-exact')
    >>> load("example1", variant="forever").simulation["stop"]
    'never'
    """
    sc = load_file(scenario_path(name_or_path))
    return sc.with_variant(variant) if variant else sc
