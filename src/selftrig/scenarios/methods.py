"""Names of the methods a scenario can compare (resolved to controllers by the engine).

* ``algorithm1-<solver>`` or ``algorithm1-<solver>/<input-rule>``: Algorithm 1 with solver
  ``exact`` | ``exact-milp`` | ``paper-milp`` and an input rule (default ``least-cost``);
* ``rstmpc`` or ``rstmpc/<mode>-<rule>`` (mode ``zoh``|``sequence``, rule ``A``|``B``): the
  reconstructed robust self-triggered MPC baseline;
* ``periodic``: the same robust MPC with M = 1 at every step (no triggering).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from selftrig.control.vocabulary import INPUT_RULES, SOLVERS
from selftrig.errors import ProblemFileError

__all__ = ["MethodSpec", "check_method_name", "parse_method"]

_SOLVERS = SOLVERS
_RULES = INPUT_RULES
_PATTERN = re.compile(
    r"^(?:algorithm1-(?P<solver>exact-milp|paper-milp|exact)(?:/(?P<rule>[a-z-]+))?"
    r"|rstmpc(?:/(?P<mode>zoh|sequence)-(?P<trig>[AB]))?|(?P<periodic>periodic))$")


@dataclass(frozen=True)
class MethodSpec:
    """A parsed method name."""

    name: str
    family: str  # "algorithm1" | "rstmpc" | "periodic"
    solver: str = "exact"
    input_rule: str = "least-cost"
    input_mode: str | None = None
    rule: str | None = None


def parse_method(name: str, source: str = "") -> MethodSpec:
    """Parse a method name; raise ProblemFileError naming the allowed forms."""
    m = _PATTERN.match(name)
    if m is None or (m.group("rule") is not None and m.group("rule") not in _RULES):
        where = f"{source}: " if source else ""
        raise ProblemFileError(
            f"{where}unknown method {name!r}; use algorithm1-<{'|'.join(_SOLVERS)}>"
            f"[/<{'|'.join(_RULES)}>], rstmpc[/<zoh|sequence>-<A|B>] or periodic")
    if m.group("periodic"):
        return MethodSpec(name, "periodic")
    if name.startswith("rstmpc"):
        return MethodSpec(name, "rstmpc", input_mode=m.group("mode"), rule=m.group("trig"))
    return MethodSpec(name, "algorithm1", solver=m.group("solver"),
                      input_rule=m.group("rule") or "least-cost")


def check_method_name(name: str, source: str = "") -> None:
    """Raise ProblemFileError if ``name`` is not a known method."""
    parse_method(name, source)
