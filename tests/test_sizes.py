"""Small modules and functions (developers' guide): no module over 600 lines, no function over 120."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "suwave_analysis"
MODULES = sorted(PKG.rglob("*.py"))
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 120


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
    long = [f"{name} (line {line}: {size} lines)" for name, line, size in _functions(ast.parse(text))
            if size > MAX_FUNCTION_LINES]
    assert not long, f"{path.relative_to(PKG)}: functions over {MAX_FUNCTION_LINES} lines: {', '.join(long)}"


def test_the_kernel_parts_stay_plain_python() -> None:
    """The compiled takeoff kernel is split into parts that numba inlines (``register_jitable(inline="always")``);
    called from Python, as the reference path's ``takeoff_mf.py_func`` calls them, they are plain functions."""
    import inspect

    from suwave_analysis.models import _kernels as K

    parts = [K.immersion, K.mass_matrix, K.body_hydro, K.wing_contact, K.wing_aero, K.slosh_row, K.fill_aux]
    assert all(inspect.isfunction(f) for f in parts)
    assert all(f.__name__ in K.takeoff_mf.py_func.__code__.co_names for f in parts)


def test_the_size_check_can_fail() -> None:
    """A generated 130-line function is reported (so the test above can fail)."""
    body = "\n".join(f"    x{i} = {i}" for i in range(130))
    sizes = _functions(ast.parse(f"def big():\n{body}\n"))
    assert sizes == [("big", 1, 131)] and sizes[0][2] > MAX_FUNCTION_LINES
