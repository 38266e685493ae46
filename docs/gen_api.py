"""Generate docs/api.md, the API reference, from the docstrings of selftrig's public modules.

Usage::

    python docs/gen_api.py            # (re)write docs/api.md
    python docs/gen_api.py --check    # exit 1 if docs/api.md is out of date

The public modules are the subpackages listed in ``selftrig._SUBMODULES``; the public
names of a module are its ``__all__``. A package without ``__all__`` contributes the
``__all__`` of its public submodules. For every name the reference gives the signature
and the numpydoc summary (the docstring up to its first section heading); classes also
list their public methods and properties with their one-line summaries. The output is
deterministic (sorted, memory addresses removed) so that the check is stable.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import re
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

OUT = Path(__file__).resolve().parent / "api.md"
_SECTION = re.compile(r"^\s*(Parameters|Returns|Yields|Raises|Notes|Examples|Attributes|See Also|"
                      r"References|Warns|Methods|Other Parameters)\s*$")
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")


def summary(obj: Any) -> str:
    """The docstring up to its first numpydoc section (dedented, trailing space removed)."""
    doc = inspect.getdoc(obj)
    if not doc:
        return "*(no docstring)*"
    lines = doc.splitlines()
    out: list[str] = []
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if _SECTION.match(line) and set(nxt.strip()) == {"-"}:
            break
        out.append(line.rstrip())
    return "\n".join(out).strip()


def first_line(obj: Any) -> str:
    """The first paragraph of the docstring on one line."""
    doc = inspect.getdoc(obj) or ""
    para = doc.split("\n\n", 1)[0]
    return " ".join(para.split()) or "*(no docstring)*"


def signature(name: str, obj: Any) -> str:
    """``name(signature)`` without memory addresses, or ``name`` if there is none."""
    try:
        sig = str(inspect.signature(obj))
    except (TypeError, ValueError):
        return name
    return name + _ADDRESS.sub("", sig)


def public_names(mod: ModuleType) -> list[tuple[str, ModuleType]]:
    """(name, defining module) pairs of a package: its __all__ or its submodules' __all__."""
    names = getattr(mod, "__all__", None)
    if names is not None:
        return [(n, mod) for n in sorted(names)]
    out: list[tuple[str, ModuleType]] = []
    for info in sorted(pkgutil.iter_modules(getattr(mod, "__path__", [])), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        sub = importlib.import_module(f"{mod.__name__}.{info.name}")
        out += [(n, sub) for n in sorted(getattr(sub, "__all__", []))]
    return out


def describe_class(lines: list[str], qual: str, cls: type) -> None:
    """Signature, summary and the public members defined on ``cls`` (not inherited)."""
    lines += [f"### class `{qual}`", "", "```python", signature(qual.rsplit(".", 1)[-1], cls),
              "```", "", summary(cls), ""]
    members = []
    for mname, member in sorted(vars(cls).items()):
        if mname.startswith("_"):
            continue
        if isinstance(member, property):
            members.append(f"- `{mname}` (property): {first_line(member)}")
        elif isinstance(member, classmethod | staticmethod):
            func = member.__func__
            members.append(f"- `{signature(mname, func)}` ({type(member).__name__}): "
                           f"{first_line(func)}")
        elif inspect.isfunction(member):
            members.append(f"- `{signature(mname, member)}`: {first_line(member)}")
    if members:
        lines += ["Members:", "", *members, ""]


def describe(lines: list[str], qual: str, obj: Any) -> None:
    """Append the reference entry of one public object."""
    if inspect.isclass(obj):
        describe_class(lines, qual, obj)
    elif callable(obj) and (inspect.isfunction(obj) or inspect.isbuiltin(obj)):
        lines += [f"### `{qual}`", "", "```python", signature(qual.rsplit(".", 1)[-1], obj),
                  "```", "", summary(obj), ""]
    elif isinstance(obj, ModuleType):
        lines += [f"### module `{qual}`", "", first_line(obj), ""]
    else:  # constants and type aliases: the value if short, else its type
        text = _ADDRESS.sub("", repr(obj))
        shown = text if len(text) <= 90 else f"<{type(obj).__name__}, {len(text)} characters>"
        lines += [f"### `{qual}`", "", f"`{shown}`", ""]


def generate() -> str:
    """Return the Markdown text of the API reference."""
    import selftrig

    lines = ["# selftrig API reference", "",
             "Generated from the docstrings by `python docs/gen_api.py`; do not edit by hand "
             "(`tests/test_api_docs.py` fails when this file is out of date).", "",
             f"Version {selftrig.__version__}.", "",
             "## `selftrig` (top level)", "", first_line(selftrig), "",
             "Lazily imported names: " + ", ".join(
                 f"`{n}`" for n in sorted(selftrig._LAZY)) + " (documented in their modules).",
             ""]
    for sub in sorted(selftrig._SUBMODULES):
        mod = importlib.import_module(f"selftrig.{sub}")
        lines += [f"## `selftrig.{sub}`", "", summary(mod), ""]
        for name, owner in public_names(mod):
            prefix = owner.__name__ if owner is not mod else f"selftrig.{sub}"
            describe(lines, f"{prefix}.{name}", getattr(owner, name))
    text = "\n".join(lines)
    return re.sub(r"\n{3,}", "\n\n", text).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write docs/api.md, or with ``--check`` compare it with the generated text."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if api.md is stale")
    args = parser.parse_args(argv)
    text = generate()
    if args.check:
        if not OUT.exists() or OUT.read_text() != text:
            sys.stderr.write(f"{OUT} is out of date: run `python docs/gen_api.py`\n")
            return 1
        return 0
    OUT.write_text(text)
    sys.stdout.write(f"wrote {OUT} ({len(text.splitlines())} lines)\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
