"""The ``Examples`` sections of the public docstrings run and print what they show (#15).

The five entry points of the user's path must have doctested examples; every other public
docstring (and package docstring) with a ``>>>`` example is run too. The runner is the
standard library's, so the examples run in the default ``pytest`` (no ``--doctest-modules``).
"""

from __future__ import annotations

import doctest
import importlib
import inspect
from collections.abc import Iterator
from typing import Any

import pytest
from numpydoc.docscrape import NumpyDocString

import selftrig

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

#: the entry points that must carry a doctested ``Examples`` section (issue #15)
REQUIRED = {
    "selftrig.sets.Polytope": lambda: selftrig.sets.Polytope,
    "selftrig.reachability.compute_tube": lambda: selftrig.reachability.compute_tube,
    "selftrig.control.SelfTriggeredController.decide":
        lambda: selftrig.control.SelfTriggeredController.decide,
    "selftrig.simulation.simulate": lambda: selftrig.simulation.simulate,
    "selftrig.scenarios.load": lambda: selftrig.scenarios.load,
}


def _docstring_owners() -> Iterator[tuple[str, Any]]:
    """Public packages, their ``__all__`` objects and those classes' own members."""
    yield "selftrig", selftrig
    for sub in selftrig._SUBMODULES:
        mod = importlib.import_module(f"selftrig.{sub}")
        yield mod.__name__, mod
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            yield f"{mod.__name__}.{name}", obj
            if inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    func = getattr(member, "__func__", getattr(member, "fget", member))
                    if not mname.startswith("_") and callable(func):
                        yield f"{mod.__name__}.{name}.{mname}", func


def _with_examples() -> dict[str, Any]:
    found: dict[str, Any] = {}
    seen: set[int] = set()
    for qual, obj in _docstring_owners():
        if id(obj) not in seen and ">>>" in (getattr(obj, "__doc__", None) or ""):
            seen.add(id(obj))
            found[qual] = obj
    return found


def run_examples(obj: Any, name: str) -> tuple[doctest.TestResults, str]:
    """Run the ``>>>`` examples of one docstring; return the results and the report text.

    Parameters
    ----------
    obj : object
        A module, class or function whose own docstring is run (not its members').
    name : str
        The name shown in failure reports.

    Returns
    -------
    results : doctest.TestResults
        Failed and attempted examples.
    report : str
        The runner's report of every failing example (empty when all pass).
    """
    tests = doctest.DocTestFinder(recurse=False, exclude_empty=True).find(obj, name)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    chunks: list[str] = []
    for test in tests:
        runner.run(test, out=chunks.append)
    return runner.summarize(verbose=False), "".join(chunks)


EXAMPLES = _with_examples()


def test_required_entry_points_have_examples() -> None:
    """Polytope, compute_tube, decide, simulate and load each show a numpydoc Examples."""
    for qual, get in REQUIRED.items():
        doc = NumpyDocString(inspect.getdoc(get()) or "")
        text = "\n".join(doc["Examples"])
        assert ">>>" in text, f"{qual} has no doctested Examples section"
        # and the collection below finds it, so test_examples_run runs it
        assert any(obj is get() for obj in EXAMPLES.values()), f"{qual} is not collected"


@pytest.mark.parametrize("qual", sorted(EXAMPLES))
def test_examples_run(qual: str) -> None:
    """Every ``>>>`` example of the docstring runs and prints the output it shows."""
    results, report = run_examples(EXAMPLES[qual], qual)
    assert results.attempted > 0, f"{qual}: no example found"
    assert results.failed == 0, f"{qual}: {results.failed} example(s) failed\n{report}"


def _planted() -> None:
    """A docstring whose example shows a wrong output.

    Examples
    --------
    >>> 1 + 1
    3
    """


def test_runner_detects_a_wrong_output() -> None:
    """A planted example with a wrong output is reported as failed, with the difference."""
    results, report = run_examples(_planted, "_planted")
    assert results == doctest.TestResults(failed=1, attempted=1)
    assert "Expected:" in report and "3" in report and "Got:" in report
