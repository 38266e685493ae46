"""docs/api.md is generated from the docstrings and must be up to date."""

from __future__ import annotations

import runpy
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_api_reference_is_up_to_date() -> None:
    """`python docs/gen_api.py` would not change docs/api.md (regenerate it if this fails)."""
    gen = runpy.run_path(str(DOCS / "gen_api.py"))
    expected = gen["generate"]()
    assert (DOCS / "api.md").read_text() == expected, (
        "docs/api.md is out of date: run `python docs/gen_api.py`")


def test_api_reference_covers_the_public_api() -> None:
    """The reference has an entry for the main public classes and functions."""
    text = (DOCS / "api.md").read_text()
    for qual in ("selftrig.sets.Polytope", "selftrig.systems.Problem",
                 "selftrig.reachability.compute_tube", "selftrig.control.SelfTriggeredController",
                 "selftrig.control.min_sampling_control", "selftrig.simulation.simulate",
                 "selftrig.scenarios.build_problem", "selftrig.errors.ProblemFileError"):
        assert f"`{qual}`" in text, qual
