"""The one JSON policy (selftrig._json): strict JSON, numpy, dataclasses, non-finite floats."""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from pathlib import Path

import numpy as np
import pytest

from problem_texts import tiny_problem
from selftrig import _json
from selftrig.experiments.common import write_json

TINY = tiny_problem("tiny-json", 4, """\
[simulation]
runs = 1
seed = 0
disturbance = "uniform"
stop = "horizon"

[comparison]
methods = ["algorithm1-exact", "algorithm1-paper-milp"]
""")


def _strict(text: str) -> object:
    """json.loads that fails on NaN / Infinity (what strict readers do)."""
    def bad(name: str) -> None:
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=bad)


class Colour(enum.Enum):
    """An enum for the mapping test."""

    RED = "red"


@dataclasses.dataclass
class Inner:
    """A nested record."""

    values: np.ndarray
    flag: np.bool_


@dataclasses.dataclass
class Record:
    """A record holding every kind of value the policy maps."""

    n: np.int64
    x: np.float32
    big: float
    small: float
    missing: float
    inner: Inner
    where: Path
    colour: Colour
    tags: frozenset[str]
    table: dict[int, float]


def test_round_trip_of_a_record_with_numpy_inf_nan_and_dataclasses() -> None:
    """A record with numpy scalars/arrays, inf, nan and a nested dataclass is strict JSON."""
    rec = Record(n=np.int64(3), x=np.float32(0.5), big=math.inf, small=-math.inf,
                 missing=math.nan, inner=Inner(np.array([[1.0, np.inf], [np.nan, 2.0]]),
                                               np.bool_(True)),
                 where=Path("out") / "r.json", colour=Colour.RED,
                 tags=frozenset({"b", "a"}), table={1: np.float64(2.5)})
    doc = _strict(_json.dumps(rec, indent=2))
    assert doc == {"n": 3, "x": 0.5, "big": "inf", "small": "-inf", "missing": "nan",
                   "inner": {"values": [[1.0, "inf"], ["nan", 2.0]], "flag": True},
                   "where": str(Path("out") / "r.json"), "colour": "red",
                   "tags": ["a", "b"], "table": {"1": 2.5}}
    assert [float(v) for v in doc["inner"]["values"][0]] == [1.0, math.inf]  # type: ignore[index]
    assert math.isnan(float(doc["missing"]))  # type: ignore[index]


def test_dumps_refuses_to_loosen_the_policy() -> None:
    """allow_nan and default are fixed: passing them is an error, not a silent override."""
    with pytest.raises(TypeError, match="allow_nan"):
        _json.dumps(1.0, allow_nan=True)
    with pytest.raises(TypeError, match="default"):
        _json.dumps(1.0, default=str)


def test_unknown_objects_become_their_repr() -> None:
    """An object without a JSON form is written as its repr (a label is never lost)."""
    class Thing:
        def __repr__(self) -> str:
            return "Thing()"

    assert _json.to_jsonable({"t": Thing()}) == {"t": "Thing()"}


def test_write_json_writes_strict_json(tmp_path: Path) -> None:
    """experiments.common.write_json goes through the policy (no NaN/Infinity tokens)."""
    path = write_json(tmp_path / "d" / "r.json", {"a": np.float64("nan"), "b": [np.inf]})
    assert _strict(path.read_text()) == {"a": "nan", "b": ["inf"]}


def test_run_and_reproduce_write_only_strict_json(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """Every .json / .jsonl file that `selftrig run` writes parses as strict JSON.

    The HTML report (which writes no JSON) is left out to keep this fast; the slow
    reproduce test below covers a full run with its report.
    """
    from selftrig.cli import main

    problem = tmp_path / "tiny.toml"
    problem.write_text(TINY)
    out = tmp_path / "out"
    assert main(["run", str(problem), "--out", str(out), "-q", "--no-report"]) == 0, \
        capsys.readouterr().err
    _assert_all_strict(out)


@pytest.mark.slow
def test_reproduce_writes_only_strict_json(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Every .json / .jsonl file of `selftrig reproduce example2` parses as strict JSON."""
    from selftrig.cli import main

    out = tmp_path / "out"
    code = main(["reproduce", "example2", "--runs", "2", "--out", str(out), "-q"])
    assert code in (0, 1), capsys.readouterr().err  # 1: a run violated (reported, not here)
    _assert_all_strict(out)


def _assert_all_strict(out: Path) -> None:
    files = sorted(p for p in out.rglob("*") if p.suffix in (".json", ".jsonl"))
    assert files, f"no JSON written under {out}"
    for p in files:
        text = p.read_text()
        for line in (text.splitlines() if p.suffix == ".jsonl" else [text]):
            if line.strip():
                _strict(line)
