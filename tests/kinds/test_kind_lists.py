"""No kind is listed or branched on outside ``kinds/`` (issue 12): every decision per kind is read from the registry.

An AST scan of every module above ``kinds/`` (fit, compare, synth, report, validate, pipeline, cli) finds:

* a tuple, list or set literal holding two or more kind names (``("impact", "thrust", "takeoff")``);
* a dict literal keyed by two or more kind names (``{"impact": ..., "thrust": ...}``);
* a comparison of something named ``kind`` with a kind name (``t.kind == "thrust"``, ``kind in ("impact", ...)``)
  and a lookup ``per_kind["takeoff"]``.

A kind's name may still appear alone where one kind's own code names it (``fit/thrust.py`` loads thrust
trials, ``suwave simulate takeoff`` builds the takeoff model, an effect registers under its model's kind).
The layers below ``kinds/`` (ingest, signals, models) cannot ask the registry; their lists are held equal
to it here (``ingest.sidecar.KINDS``, the effect registry's kinds).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from suwave_analysis.kinds.registry import kind_names

PKG = Path(__file__).resolve().parents[2] / "suwave_analysis"
BELOW_KINDS = {"ingest", "signals", "models", "kinds", "errors.py", "units.py", "data.py", "markers.py",
               "progress.py", "__init__.py", "__main__.py"}
MODULES = sorted(p for p in PKG.rglob("*.py") if p.relative_to(PKG).parts[0] not in BELOW_KINDS)
KINDS = set(kind_names())


def _is_kind(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value in KINDS


def _has_kind(node: ast.AST) -> bool:
    return _is_kind(node) or (isinstance(node, (ast.Tuple, ast.List, ast.Set)) and any(map(_is_kind, node.elts)))


def _about_kind(node: ast.AST) -> bool:
    return "kind" in ast.unparse(node).lower()


def kind_lists(source: str) -> list[tuple[int, str]]:
    """``(line, code)`` of every kind list, kind-keyed dict, kind branch or kind lookup in ``source``."""
    out = []
    for node in ast.walk(ast.parse(source)):
        hit = False
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            hit = sum(map(_is_kind, node.elts)) >= 2
        elif isinstance(node, ast.Dict):
            hit = sum(_is_kind(k) for k in node.keys if k is not None) >= 2
        elif isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            for (a, b), op in zip(zip(sides, sides[1:]), node.ops):
                if isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)) and (
                        (_has_kind(a) and _about_kind(b)) or (_has_kind(b) and _about_kind(a))):
                    hit = True
        elif isinstance(node, ast.Subscript):
            hit = _is_kind(node.slice) and _about_kind(node.value)
        if hit:
            out.append((node.lineno, ast.unparse(node)[:100]))
    return sorted(out)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_no_kind_list_outside_kinds(path: Path) -> None:
    found = kind_lists(path.read_text(encoding="utf-8"))
    assert not found, (f"{path.relative_to(PKG)}: kinds listed or branched on outside kinds/ (declare the decision "
                       "on kinds.registry.TrialKind and read it through the registry): "
                       + "; ".join(f"line {n}: {code}" for n, code in found))


def test_the_scan_finds_kind_lists_and_branches() -> None:
    """Each pattern is found; table and column names that happen to be kind names are not kind decisions."""
    probe = '\n'.join([
        'KINDS = ("takeoff", "impact")',
        'check(kinds=["impact", "thrust", "takeoff"])',
        'COLOURS = {"impact": 1, "thrust": 2}',
        'if t.kind == "thrust": pass',
        'if "impact" != sg["kind"]: pass',
        'if kind in ("impact", "x"): pass',
        'x = per_kind["takeoff"]',
        'if "thrust" in rec.tables: pass',
        'y = cols["thrust"]',
        'load_trials(trials, "impact")',
    ])
    assert [n for n, _ in kind_lists(probe)] == [1, 2, 3, 4, 5, 6, 7]
    assert len(MODULES) > 50


def test_the_lists_below_kinds_equal_the_registry() -> None:
    """ingest's sidecar schema and the effect registry (below kinds/, they cannot ask it) list the same kinds."""
    from suwave_analysis.ingest.sidecar import KINDS as SIDECAR_KINDS
    from suwave_analysis.models.effects import base

    assert sorted(SIDECAR_KINDS) == list(kind_names())
    assert sorted(base._REGISTRY) == list(kind_names())
    assert set(base.EXTENDS) | set(base.EXTENDS.values()) <= KINDS
