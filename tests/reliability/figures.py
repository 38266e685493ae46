"""Print the figures of docs/reliability.md (run: python tests/reliability/figures.py [steps]).

Closed-loop stress (worst-case and vertex disturbances, states on and near facets), the
bad-input catalogue, and the exit codes of fuzzed problem files (seeded: derandomised
hypothesis, 600 examples).
"""

from __future__ import annotations

import collections
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: problem_texts

from hypothesis import given, settings
from stress import stress
from test_bad_input_catalogue import CASES
from test_fuzz_problem_files import _check, mutated


def fuzz_exit_codes(examples: int = 600) -> collections.Counter[int]:
    """Exit codes of ``selftrig check`` on seeded mutated problem files."""
    codes: collections.Counter[int] = collections.Counter()
    internal: list[str] = []
    tmp = Path(tempfile.mkdtemp())

    @settings(max_examples=examples, derandomize=True, database=None, deadline=None)
    @given(mutated())
    def run(text: str) -> None:
        rc, err = _check(text, tmp)
        codes[rc] += 1
        if "internal error" in err or "Traceback" in err:
            internal.append(err)

    run()
    if internal:
        print("INTERNAL ERRORS:", *internal[:5], sep="\n")
    return codes


if __name__ == "__main__":
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    print(f"bad-input catalogue: {len(CASES)} kinds, each a typed error naming the argument")
    t0 = time.perf_counter()
    codes = fuzz_exit_codes()
    print(f"fuzzed problem files: {sum(codes.values())} examples, exit codes "
          f"{dict(sorted(codes.items()))}, {time.perf_counter() - t0:.0f} s")
    t0 = time.perf_counter()
    res = stress(steps, seed=2, starts=6, max_horizon=12)
    print(f"closed loops: {res.problems} problems ({res.empty_tubes} empty tubes), "
          f"{res.runs} runs, {res.steps} steps, {res.decisions} decisions, "
          f"{res.violations} violations, {res.refusals} refusals, "
          f"{len(res.tube_errors)} tubes that failed loudly, {time.perf_counter() - t0:.0f} s")
    for line in res.tube_errors + res.failures:
        print("  ", line[:300])
