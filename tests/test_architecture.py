"""The layering of docs/ARCHITECTURE.md holds: every import in src/ goes to a lower layer."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "selftrig"


def _layers() -> dict[str, int]:
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    out: dict[str, int] = {}
    for m in re.finditer(r"^\| (\d+) \| ([^|]+) \|", text, flags=re.MULTILINE):
        for unit in re.findall(r"`([\w]+)`", m.group(2)):
            out[unit] = int(m.group(1))
    return out


def _unit(path: Path) -> str:
    rel = path.relative_to(SRC).parts
    return rel[0][:-3] if len(rel) == 1 else rel[0]


def _imports(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "selftrig":
                found.add(parts[1] if len(parts) > 1 else "__init__")
    return found


def test_every_unit_is_in_the_layer_table() -> None:
    """Each module and subpackage of selftrig appears in the documented layer table."""
    layers = _layers()
    units = {_unit(p) for p in SRC.rglob("*.py")}
    assert units <= set(layers), f"not in docs/ARCHITECTURE.md: {sorted(units - set(layers))}"


def test_imports_go_to_lower_layers_only() -> None:
    """No unit imports a unit of its own or a higher layer (the table is the contract)."""
    layers = _layers()
    bad = []
    for path in SRC.rglob("*.py"):
        u = _unit(path)
        for v in _imports(path) - {u}:
            if v not in layers or layers[v] >= layers[u]:
                bad.append(f"{path.relative_to(SRC)} (layer {layers[u]}) imports "
                           f"selftrig.{v} (layer {layers.get(v)})")
    assert not bad, "\n".join(sorted(bad))
