"""Small modules and functions (developers' guide): no module over 600 lines, no function over 120."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "suwave_analysis"
MODULES = sorted(PKG.rglob("*.py"))
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 120
#: compiled (numba) kernels whose Python original (``.py_func``) is also the reference path: a helper they call
#: would be a compiled dispatcher inside the reference integration (slower, and no longer plain Python), so
#: they stay whole. Nothing else may be longer.
COMPILED_KERNELS = {("models/_dopri.py", "integrate"), ("models/_kernels.py", "takeoff_mf")}


def _functions(tree: ast.AST) -> list[tuple[str, int, int]]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            out.append((node.name, node.lineno, node.end_lineno - node.lineno + 1))
    return out


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_module_and_function_sizes(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    n = len(text.splitlines())
    assert n <= MAX_MODULE_LINES, f"{path.relative_to(PKG)}: {n} lines; split it (at most {MAX_MODULE_LINES})"
    rel = str(path.relative_to(PKG))
    long = [f"{name} (line {line}: {size} lines)" for name, line, size in _functions(ast.parse(text))
            if size > MAX_FUNCTION_LINES and (rel, name) not in COMPILED_KERNELS]
    assert not long, f"{path.relative_to(PKG)}: functions over {MAX_FUNCTION_LINES} lines: {', '.join(long)}"


def test_the_exempt_kernels_exist_and_are_compiled() -> None:
    """The exemption names real functions, each decorated with numba's njit."""
    for rel, name in COMPILED_KERNELS:
        tree = ast.parse((PKG / rel).read_text(encoding="utf-8"))
        fn = next(n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name == name)
        assert any("njit" in ast.unparse(d) for d in fn.decorator_list), f"{rel}:{name} is not a numba kernel"


def test_the_size_check_can_fail() -> None:
    """A generated 130-line function is reported (so the test above can fail)."""
    body = "\n".join(f"    x{i} = {i}" for i in range(130))
    sizes = _functions(ast.parse(f"def big():\n{body}\n"))
    assert sizes == [("big", 1, 131)] and sizes[0][2] > MAX_FUNCTION_LINES
