"""Fuzzed problem files: `selftrig check` never shows a traceback and exits with 0, 1 or 2.

Hypothesis mutates the text of a small valid problem file (replaces a value by another
token, deletes or duplicates a line, adds an unknown key, truncates the file). Whatever
comes out, the CLI must answer with one line and a documented exit code: 0 (fine), 1 (the
problem is infeasible) or 2 (bad input) -- never an internal error.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from problem_texts import tiny_problem
from selftrig.cli import main

VALID = tiny_problem("fuzz", 4, """\
[simulation]
runs = 2
seed = 0
disturbance = "uniform"
""")

TOKENS = ["0", "-1", "1e308", "-1e308", "nan", "inf", "-inf", "1.5", "0.0", "true", '"x"',
          "[]", "[[]]", "[1.0]", "[[1.0, 2.0]]", "[[1.0], [2.0, 3.0]]", "{}", "{ box = {} }",
          '"minimal"', "40", "-0.5", "[nan, 1.0]", "[[1e-300, 0.0], [0.0, 1e-300]]"]
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")


@st.composite
def mutated(draw: st.DrawFn) -> str:
    """A problem text after one to three random edits of the valid one."""
    lines = VALID.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(lines) - 1))
        kind = draw(st.sampled_from(["number", "value", "delete", "duplicate", "unknown",
                                     "truncate"]))
        line = lines[i]
        if kind == "number" and NUMBER.search(line):
            matches = list(NUMBER.finditer(line))
            m = matches[draw(st.integers(0, len(matches) - 1))]
            line = line[:m.start()] + draw(st.sampled_from(TOKENS)) + line[m.end():]
            lines[i] = line
        elif kind == "value" and "=" in line:
            lines[i] = line.split("=", 1)[0] + "= " + draw(st.sampled_from(TOKENS))
        elif kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, line)
        elif kind == "unknown":
            lines.insert(i, f"{draw(st.sampled_from(['spam', 'horizn', 'Q', 'lower']))} = 1")
        elif kind == "truncate":
            lines = lines[:i]
        if not lines:
            break
    return "\n".join(lines) + "\n"


def _check(text: str, tmp: Path) -> tuple[int, str]:
    path = tmp / "fuzz.toml"
    path.write_text(text)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(["check", str(path), "-q"])
        except SystemExit as exc:  # argparse
            rc = int(exc.code or 0)
    return rc, err.getvalue()


def _assert_clean(rc: int, err: str) -> None:
    assert rc in (0, 1, 2), err
    assert "internal error" not in err, err
    assert "Traceback" not in err, err


@given(mutated())
def test_fuzzed_problem_file_never_crashes(tmp_path_factory: pytest.TempPathFactory,
                                           text: str) -> None:
    """A mutated problem file gives exit 0, 1 or 2 and never an internal error."""
    _assert_clean(*_check(text, tmp_path_factory.mktemp("fuzz")))


@pytest.mark.slow
@settings(max_examples=600)
@given(mutated())
def test_fuzzed_problem_file_never_crashes_many(tmp_path_factory: pytest.TempPathFactory,
                                                text: str) -> None:
    """Same as the default fuzz test with 600 examples (docs/reliability.md)."""
    _assert_clean(*_check(text, tmp_path_factory.mktemp("fuzz")))


def test_valid_file_passes(tmp_path: Path) -> None:
    """The unmutated file is accepted (so the fuzzer starts from a valid problem)."""
    rc, err = _check(VALID, tmp_path)
    assert rc == 0, err
