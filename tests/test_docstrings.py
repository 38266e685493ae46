"""The documentation contract (#15): every public docstring parses with numpydoc and documents
exactly the parameters of its signature (as python-control's ``docstrings_test.py``).

The public API is every name of ``selftrig.__all__`` and of the ``__all__`` of each public
subpackage (``selftrig._SUBMODULES``) that is a function or a class defined in selftrig, plus
the public methods and properties those classes define (or inherit from selftrig classes),
plus the docstrings of those packages themselves. A class documents its constructor in its
own ``Parameters`` section (numpydoc convention); the fields of a record (dataclass,
NamedTuple) may instead be its ``Attributes``. Parameters whose name starts with an
underscore are private and exempt. ``selftrig.experiments.benchmarks`` is leaving the
package (#15) and is not part of the contract.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import warnings
from collections.abc import Callable, Iterator
from functools import cached_property
from typing import Any

import pytest
from numpydoc.docscrape import NumpyDocString

import selftrig

# Modules that are not part of the documented contract: benchmarks are leaving the package (#15).
EXCLUDED_MODULES = ("selftrig.experiments.benchmarks",)
_SKIPPED_PARAMS = ("self", "cls")


def _in_selftrig(obj: Any) -> bool:
    module = getattr(obj, "__module__", None) or ""
    return module.startswith("selftrig") and not module.startswith(EXCLUDED_MODULES)


def _public_callables() -> list[tuple[str, Any]]:
    """(qualified name, object) of every public function and class, deduplicated."""
    names: list[tuple[str, Any]] = []
    for sub in selftrig._SUBMODULES:
        mod = importlib.import_module(f"selftrig.{sub}")
        names += [(f"selftrig.{sub}.{n}", getattr(mod, n)) for n in getattr(mod, "__all__", ())]
    names += [(f"selftrig.{n}", getattr(selftrig, n)) for n in selftrig.__all__
              if n in selftrig._LAZY]
    seen: dict[int, tuple[str, Any]] = {}
    for qual, obj in names:
        if (inspect.isclass(obj) or inspect.isfunction(obj)) and _in_selftrig(obj):
            seen.setdefault(id(obj), (qual, obj))
    return list(seen.values())


def _members(cls: type) -> Iterator[tuple[str, Any, str]]:
    """(qualified name, member, kind) of the public methods and properties from selftrig."""
    for base in cls.__mro__:
        if not _in_selftrig(base):
            continue
        prefix = f"{base.__module__}.{base.__qualname__}"
        for name, member in vars(base).items():
            if name.startswith("_"):
                continue
            if isinstance(member, property | cached_property):
                yield f"{prefix}.{name}", member, "property"
            elif isinstance(member, classmethod | staticmethod):
                yield f"{prefix}.{name}", member.__func__, type(member).__name__
            elif inspect.isfunction(member):
                yield f"{prefix}.{name}", member, "method"


def public_api() -> list[tuple[str, Any, str]]:
    """Every checked object as (qualified name, object, kind), deduplicated and sorted."""
    out: dict[str, tuple[str, Any, str]] = {"selftrig": ("selftrig", selftrig, "module")}
    for sub in selftrig._SUBMODULES:
        mod = importlib.import_module(f"selftrig.{sub}")
        out[mod.__name__] = (mod.__name__, mod, "module")
    for qual, obj in _public_callables():
        if inspect.isclass(obj):
            out.setdefault(qual, (qual, obj, "class"))
            for mqual, member, kind in _members(obj):
                out.setdefault(mqual, (mqual, member, kind))
        else:
            out.setdefault(qual, (qual, obj, "function"))
    return sorted(out.values(), key=lambda t: t[0])


def _constructor_signature(cls: type) -> inspect.Signature | None:
    """The signature a user calls ``cls(...)`` with, or None if selftrig does not define it."""
    if issubclass(cls, enum.Enum) or getattr(cls, "_is_protocol", False):
        return None
    for base in cls.__mro__:
        if "__init__" in vars(base) or "__new__" in vars(base):
            if base.__module__ == "builtins":  # object/Exception: nothing of selftrig's
                return None
            break
    try:
        return inspect.signature(cls)
    except (TypeError, ValueError):
        return None


def _signature_names(obj: Any, kind: str) -> list[str] | None:
    """Parameter names as they must be documented (``*args``, ``**kwargs``), or None."""
    if kind in ("property", "module"):
        return None
    if kind == "class":
        sig = _constructor_signature(obj)
        if sig is None:
            return None
        params = list(sig.parameters.values())
    else:
        params = list(inspect.signature(obj).parameters.values())
        if kind in ("method", "classmethod") and params and params[0].name in _SKIPPED_PARAMS:
            params = params[1:]
    names = []
    for p in params:
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            names.append(f"*{p.name}")
        elif p.kind is inspect.Parameter.VAR_KEYWORD:
            names.append(f"**{p.name}")
        else:
            names.append(p.name)
    return names


def _is_record(obj: Any) -> bool:
    """A dataclass or NamedTuple: its constructor parameters are its fields."""
    return inspect.isclass(obj) and (dataclasses.is_dataclass(obj)
                                     or (issubclass(obj, tuple) and hasattr(obj, "_fields")))


def _documented(doc: NumpyDocString, sections: tuple[str, ...]) -> dict[str, str]:
    """Documented parameter name -> its description (``a, b : float`` documents both)."""
    out: dict[str, str] = {}
    for section in sections:
        for param in doc[section]:
            text = " ".join(param.desc).strip()
            for name in param.name.replace("\\", "").split(","):
                if name.strip():
                    out[name.strip()] = text
    return out


def docstring_problems(obj: Any, kind: str = "function") -> list[str]:
    """Every breach of the contract by one object (empty when it complies).

    Parameters
    ----------
    obj : callable, class or property
        The object to check; for a property its getter's docstring is checked.
    kind : str
        How ``obj`` is reached: ``"function"``, ``"class"`` (checked against its
        constructor signature), ``"method"``/``"classmethod"`` (a leading ``self``/``cls``
        is dropped), ``"staticmethod"``, or ``"property"``/``"module"`` (only a parsable
        docstring is required).

    Returns
    -------
    list of str
        One line per problem: missing docstring, numpydoc parse warning or error, a
        signature parameter that is not documented, a documented parameter that is not in
        the signature, or a documented parameter without a description.
    """
    target = obj.fget if isinstance(obj, property) else obj
    target = obj.func if isinstance(obj, cached_property) else target
    # A class's own docstring (getdoc would inherit its base's), not a record's generated one.
    raw = inspect.cleandoc(obj.__doc__ or "") if kind == "class" else inspect.getdoc(target)
    if kind == "class" and _is_record(obj) and raw.startswith(f"{obj.__name__}("):
        raw = None
    if not raw or not raw.strip():
        return ["missing docstring"]
    problems: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            doc = NumpyDocString(raw)
        except ValueError as exc:
            return [f"numpydoc parse error: {exc}"]
    problems += [f"numpydoc warning: {w.message}" for w in caught]
    expected = _signature_names(obj, kind)
    if expected is None:
        return problems
    # Underscored parameters are private by name (e.g. cached fields of a record).
    expected = [n for n in expected if not n.lstrip("*").startswith("_")]
    documented = _documented(doc, ("Parameters", "Other Parameters"))
    # A record's fields may be documented as its Attributes (numpydoc allows either).
    described = {**_documented(doc, ("Attributes",)), **documented} if _is_record(obj) \
        else documented
    problems += [f"parameter {n!r} is not documented" for n in expected if n not in described]
    problems += [f"documented parameter {n!r} is not in the signature" for n in documented
                 if n not in expected and not n.lstrip("*").startswith("_")]
    problems += [f"parameter {n!r} has no description" for n, text in described.items()
                 if n in expected and not text]
    return problems


API = public_api()


def test_public_api_is_collected() -> None:
    """The collection finds the main entry points, their methods, and no benchmark code."""
    names = {qual for qual, _, _ in API}
    for qual in ("selftrig.sets.Polytope", "selftrig.reachability.compute_tube",
                 "selftrig.control.SelfTriggeredController", "selftrig.simulation.simulate",
                 "selftrig.scenarios.load", "selftrig.control.self_triggered."
                 "SelfTriggeredController.decide", "selftrig.sets.polytope.Polytope.support"):
        assert qual in names, qual
    assert len(API) > 200
    assert not any("benchmarks" in getattr(obj, "__module__", "") for _, obj, _ in API)


@pytest.mark.parametrize(("qual", "obj", "kind"), API, ids=[q for q, _, _ in API])
def test_docstring_contract(qual: str, obj: Any, kind: str) -> None:
    """The object has a numpydoc docstring that documents exactly its parameters."""
    problems = docstring_problems(obj, kind)
    assert not problems, f"{qual} ({kind}):\n  " + "\n  ".join(problems)


# --- the checker itself must be able to fail -----------------------------------------------

def _undocumented(x: float, y: float) -> float:
    """Add two numbers.

    Parameters
    ----------
    x : float
        The first summand.

    Returns
    -------
    float
        ``x + y``.
    """
    return x + y


def _extra(x: float) -> float:
    """Double a number.

    Parameters
    ----------
    x : float
        The number.
    z : float
        Not a parameter of the signature.
    """
    return 2 * x


def _varargs(*args: float, **kwargs: float) -> None:
    """Take anything.

    Parameters
    ----------
    args : float
        Documented without its star.
    **kwargs : float
        Documented correctly.
    """


def _bad_section(x: float) -> None:
    """Do nothing.

    Parameters
    ----------
    x : float
        The number.

    Bogus Section
    -------------
    Not a numpydoc section.
    """


class _Planted:
    """A class whose constructor parameter ``b`` is undocumented.

    Parameters
    ----------
    a : int
        Kept.
    """

    def __init__(self, a: int, b: int) -> None:
        self.a, self.b = a, b

    def method(self, c: int) -> int:
        """Return ``c``; ``c`` is not documented."""
        return c


@dataclasses.dataclass
class _BareRecord:
    a: int


class _Child(_Planted):
    def __init__(self, a: int, b: int) -> None:
        super().__init__(a, b)


@dataclasses.dataclass
class _DocumentedRecord:
    """A record whose fields are documented as attributes.

    Attributes
    ----------
    a : int
        The field.
    """

    a: int


def _complete(x: float, *rest: float, scale: float = 1.0) -> float:
    """Scale a sum.

    Parameters
    ----------
    x : float
        The first summand.
    *rest : float
        Further summands.
    scale : float, default 1.0
        Factor applied to the sum.

    Returns
    -------
    float
        ``scale * (x + sum(rest))``.
    """
    return scale * (x + sum(rest))


@pytest.mark.parametrize(("func", "kind", "needle"), [
    (_undocumented, "function", "parameter 'y' is not documented"),
    (_extra, "function", "documented parameter 'z' is not in the signature"),
    (_varargs, "function", "parameter '*args' is not documented"),
    (_bad_section, "function", "numpydoc warning: Unknown section Bogus Section"),
    (_Planted, "class", "parameter 'b' is not documented"),
    (_Planted.method, "method", "parameter 'c' is not documented"),
    (lambda: None, "function", "missing docstring"),
    (_BareRecord, "class", "missing docstring"),  # the generated "_BareRecord(a: int)"
    (_Child, "class", "missing docstring"),  # its base's docstring does not count
])
def test_checker_detects_planted_faults(func: Callable[..., Any], kind: str,
                                        needle: str) -> None:
    """Each planted fault is reported by the checker with a message naming it."""
    problems = docstring_problems(func, kind)
    assert any(needle in p for p in problems), problems


def test_checker_accepts_a_complete_docstring() -> None:
    """Every parameter documented (``*rest`` too; a record's fields as Attributes): no problem."""
    assert docstring_problems(_complete) == []
    assert docstring_problems(_DocumentedRecord, "class") == []
