"""Imports point only downward: a lower layer never imports a higher one."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "suwave_analysis"

# layer rank per top-level part of the package; a module may import only parts of equal or lower rank
LAYERS = {
    "errors": 0, "units": 0, "data": 0, "__init__": 0, "__main__": 10,
    "ingest": 1, "signals": 2, "models": 3, "kinds": 4, "fit": 5, "compare": 6, "synth": 7,
    "report": 7, "validate": 8, "pipeline": 9, "cli": 10,
}
# peers that must not import each other even at the same rank
FORBIDDEN = {("report", "validate"), ("synth", "report")}


def _part(module: str) -> str:
    return module.split(".")[0]


def _imports(path: Path) -> list[tuple[str, int]]:
    rel = path.relative_to(PKG).with_suffix("")
    pkg_parts = list(rel.parts[:-1]) if rel.name != "__init__" else list(rel.parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg_parts[: len(pkg_parts) - (node.level - 1)] if node.level > 1 else pkg_parts
                target = ".".join(base + ([node.module] if node.module else []))
                if not target:  # "from . import x" at the package root
                    for alias in node.names:
                        out.append((alias.name, node.lineno))
                    continue
                out.append((target, node.lineno))
            elif node.module and node.module.startswith("suwave_analysis"):
                out.append((node.module.partition(".")[2] or "__init__", node.lineno))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("suwave_analysis."):
                    out.append((alias.name.partition(".")[2], node.lineno))
    return out


MODULES = sorted(PKG.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_point_downward(path: Path) -> None:
    own = _part(str(path.relative_to(PKG).with_suffix("")).replace("/", "."))
    assert own in LAYERS, f"{own} is not placed in a layer: add it to LAYERS"
    for target, line in _imports(path):
        other = _part(target)
        if other not in LAYERS:
            continue
        assert LAYERS[other] <= LAYERS[own], f"{path.name}:{line} imports {target} (layer {other} is above {own})"
        assert (own, other) not in FORBIDDEN, f"{path.name}:{line}: {own} must not import {other}"


def test_the_check_sees_upward_imports(tmp_path: Path) -> None:
    """The parser finds relative and absolute imports (so the test above can fail)."""
    fake = PKG / "ingest" / "_probe_tmp.py"
    fake.write_text("from ..models import x\nimport suwave_analysis.cli\n", encoding="utf-8")
    try:
        found = [t for t, _ in _imports(fake)]
    finally:
        fake.unlink()
    assert found == ["models", "cli"]
