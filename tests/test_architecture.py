"""The house drawn from the imports: ranks between and inside packages, no loops, no private imports.

Every import counts, including the function-local ones (a loop hidden in a function is still a loop):

* imports point only downward between the top-level parts (:data:`LAYERS`);
* the module graph has no cycle anywhere, and inside every package its children (modules and
  sub-packages, each taken as a whole) rank too: no two of them import each other, even through others;
* no module imports a private ``_name`` of another module, and a private module (``_kernels``) is
  imported only from inside its own package;
* ``models`` imports nothing above the foundation (``errors``, ``units``, ``data``, ``markers``);
* ``report`` only formats: it never simulates (the results it formats carry the simulation).
"""

from __future__ import annotations

import ast
from functools import lru_cache
from pathlib import Path
from typing import AbstractSet, Mapping

import pytest

PKG = Path(__file__).resolve().parents[1] / "suwave_analysis"

# layer rank per top-level part of the package; a module may import only parts of equal or lower rank
LAYERS = {
    "errors": 0, "units": 0, "data": 0, "markers": 0, "progress": 0, "__init__": 0, "__main__": 10,
    "ingest": 1, "signals": 2, "models": 3, "kinds": 4, "fit": 5, "compare": 6, "synth": 7,
    "report": 7, "validate": 8, "pipeline": 9, "cli": 10,
}
# peers that must not import each other even at the same rank
FORBIDDEN = {("report", "validate"), ("synth", "report")}
FOUNDATION = {"errors", "units", "data", "markers"}


def _module_name(path: Path, root: Path) -> str:
    """``suwave_analysis.models.takeoff`` for ``<root>/models/takeoff.py`` (a package is its ``__init__``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([root.name, *parts])


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _imports(path: Path, root: Path = PKG, known: set[str] | None = None) -> list[tuple[str, str, int]]:
    """``(module, imported name or "", line)`` of every import of the package in ``path``, anywhere in it.

    ``from .x import y`` gives ``(pkg.x.y, "", line)`` when ``pkg.x.y`` is a module of ``known``, else
    ``(pkg.x, "y", line)``.
    """
    me = _module_name(path, root)
    pkg = me if _is_package(path) else me.rpartition(".")[0]
    known = known if known is not None else set()
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.split(".")[0] == root.name:
                target = node.module
            else:
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.append((sub, "", node.lineno) if sub in known else (target, alias.name, node.lineno))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == root.name:
                    out.append((alias.name, "", node.lineno))
    return out


FILES = sorted(PKG.rglob("*.py"))
MODULES = {_module_name(p, PKG): p for p in FILES}


@lru_cache(maxsize=1)
def _graph() -> dict[str, frozenset[str]]:
    known = set(MODULES)
    graph: dict[str, frozenset[str]] = {}
    for name, path in MODULES.items():
        targets = {t for t, _, _ in _imports(path, PKG, known)}
        graph[name] = frozenset(t for t in targets if t in known and t != name)
    return graph


def _cycles(graph: Mapping[str, AbstractSet[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    x = stack.pop()
                    on.discard(x)
                    comp.append(x)
                    if x == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_point_downward(path: Path) -> None:
    own = _part(_module_name(path, PKG))
    assert own in LAYERS, f"{own} is not placed in a layer: add it to LAYERS"
    for target, _, line in _imports(path, PKG, set(MODULES)):
        other = _part(target)
        if other not in LAYERS:
            continue
        assert LAYERS[other] <= LAYERS[own], f"{path.name}:{line} imports {target} (layer {other} is above {own})"
        assert (own, other) not in FORBIDDEN, f"{path.name}:{line}: {own} must not import {other}"
        if own == "models":
            assert other in FOUNDATION | {"models"}, \
                f"{path.relative_to(PKG)}:{line} imports {target}: models import only errors, units and data"


def test_no_import_loop_between_modules() -> None:
    assert _cycles(_graph()) == []


def _child(module: str, package: str) -> str | None:
    """The child of ``package`` (a module or sub-package) that ``module`` belongs to, or None."""
    if not module.startswith(package + "."):
        return None
    return package + "." + module[len(package) + 1:].split(".")[0]


PACKAGES = sorted(n for n, p in MODULES.items() if _is_package(p))


@pytest.mark.parametrize("package", PACKAGES)
def test_the_children_of_a_package_rank(package: str) -> None:
    """Inside a package, its modules and sub-packages (each as a whole) import each other without a loop."""
    graph: dict[str, set[str]] = {}
    for src, targets in _graph().items():
        a = _child(src, package)
        if a is None:
            continue
        graph.setdefault(a, set())
        for t in targets:
            b = _child(t, package)
            if b is not None and b != a:
                graph[a].add(b)
    assert _cycles(graph) == [], f"import loop between the children of {package}"


def _private_uses(path: Path) -> list[str]:
    """Private names this module takes from another module, and private modules of another package."""
    known = set(MODULES)
    me = _module_name(path, PKG)
    out = []
    for target, name, line in _imports(path, PKG, known):
        if name.startswith("_") and not name.startswith("__") and target != me:
            out.append(f"{path.relative_to(PKG)}:{line} imports the private {name} of {target}")
        mod = target  # the imported module, or the module a name is taken from
        parts = mod.split(".")
        for i, part in enumerate(parts):
            owner = ".".join(parts[:i])
            if part.startswith("_") and not part.startswith("__") and not (me + ".").startswith(owner + "."):
                out.append(f"{path.relative_to(PKG)}:{line} imports {mod}, private to {owner}")
                break
    # attribute access to a private name through an imported module (``col._units(...)``)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith(PKG.name)):
            for target, name, _ in _imports(path, PKG, known):
                if not name:
                    for alias in node.names:
                        if target.endswith("." + alias.name):
                            aliases[alias.asname or alias.name] = target
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            out.append(f"{path.relative_to(PKG)}:{node.lineno} uses the private {node.attr} of "
                       f"{aliases[node.value.id]}")
    return out


def test_no_module_imports_a_private_name_of_another() -> None:
    found = [msg for p in FILES for msg in _private_uses(p)]
    assert found == []


REPORT = sorted((PKG / "report").rglob("*.py"))


@pytest.mark.parametrize("path", REPORT, ids=lambda p: p.name)
def test_report_only_formats(path: Path) -> None:
    """No simulation in report/: the results it formats carry the simulated series."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            assert name not in ("simulate", "simulate_fast", "solve_ivp"), \
                f"report/{path.name}:{node.lineno} calls {name}: report formats results, it never recomputes physics"


def test_the_checks_see_what_they_must(tmp_path: Path) -> None:
    """The parser finds relative, absolute and function-local imports; loops and private imports are seen
    (so that the tests above can fail). The probe package lives under tmp_path, not in the package."""
    root = tmp_path / "suwave_analysis"
    (root / "ingest").mkdir(parents=True)
    (root / "__init__.py").write_text("", encoding="utf-8")
    (root / "ingest" / "__init__.py").write_text("", encoding="utf-8")
    (root / "ingest" / "a.py").write_text("from ..models import x\nimport suwave_analysis.cli\n"
                                          "def f():\n    from .b import _hidden\n", encoding="utf-8")
    (root / "ingest" / "b.py").write_text("def g():\n    from . import a\n", encoding="utf-8")
    known = {"suwave_analysis", "suwave_analysis.ingest", "suwave_analysis.ingest.a", "suwave_analysis.ingest.b"}
    found = _imports(root / "ingest" / "a.py", root, known)
    assert [(t, n) for t, n, _ in found] == [("suwave_analysis.models", "x"), ("suwave_analysis.cli", ""),
                                             ("suwave_analysis.ingest.b", "_hidden")]
    graph = {"suwave_analysis.ingest.a": {"suwave_analysis.ingest.b"},
             "suwave_analysis.ingest.b": {t for t, _, _ in _imports(root / "ingest" / "b.py", root, known)}}
    assert _cycles(graph) == [["suwave_analysis.ingest.a", "suwave_analysis.ingest.b"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
