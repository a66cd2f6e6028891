"""Docs are tested code (in the spirit of python-control's docstring tests).

* Every public function, class, public method and property of every public module of ``suwave_analysis``
  (no part of its dotted name starts with ``_``), and every name a package's ``__init__`` exports, has a
  docstring with a summary line.
* A numpydoc ``Parameters`` section, where there is one, names every parameter of the signature; a
  function documented with one, whose annotation says it returns something, has a ``Returns`` (or ``Yields``)
  section.
* A public function with parameters has a ``Parameters`` section unless it is one of the functions listed
  in ``tests/data/docs_without_parameters.txt`` (documented in prose when the list was made; the list may
  only shrink: a listed function that gains the section, or disappears, must leave it).
* Every option of every ``suwave`` command is mentioned in docs/*.md or the README.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import click
import pytest

import suwave_analysis
from suwave_analysis.cli import cli

ROOT = Path(__file__).resolve().parents[1]
TODO = ROOT / "tests" / "data" / "docs_without_parameters.txt"
_SECTION = re.compile(r"\n(Returns|Raises|Yields|Examples|Notes|See Also|Attributes|Warns|References)\n-{3,}")


def _packages() -> list[str]:
    return [m.name for m in pkgutil.walk_packages(suwave_analysis.__path__, "suwave_analysis.") if m.ispkg]


def _public_modules() -> list[str]:
    mods = [m.name for m in pkgutil.walk_packages(suwave_analysis.__path__, "suwave_analysis.")]
    return ["suwave_analysis", *(m for m in mods if not any(p.startswith("_") for p in m.split(".")[1:]))]


def _add_class(out: dict[str, object], cls: type, module: str) -> None:
    """A class's public methods and properties (defined on it; their docstrings may be inherited)."""
    for k, v in vars(cls).items():
        if k.startswith("_"):
            continue
        f = v.fget if isinstance(v, property) else getattr(v, "__func__", v)
        if inspect.isfunction(f):
            out.setdefault(f"{module}.{cls.__qualname__}.{k}", getattr(cls, k) if isinstance(v, property) else f)


def _api() -> dict[str, object]:
    """``qualified name -> object`` of every documented object (see the module docstring)."""
    out: dict[str, object] = {}
    for pkg in ["suwave_analysis", *_packages()]:  # the exported API, wherever it is defined
        mod = importlib.import_module(pkg)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                out.setdefault(f"{getattr(obj, '__module__', pkg)}.{obj.__qualname__}", obj)
                if inspect.isclass(obj):
                    _add_class(out, obj, obj.__module__)
    for name in _public_modules():  # every public module's own public names
        mod = importlib.import_module(name)
        for k, obj in vars(mod).items():
            if k.startswith("_") or getattr(obj, "__module__", None) != name:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj):
                out.setdefault(f"{name}.{obj.__qualname__}", obj)
                if inspect.isclass(obj):
                    _add_class(out, obj, name)
    return out


API = _api()


def _func(obj: object) -> object:
    return obj.fget if isinstance(obj, property) else obj


def _doc(name: str) -> str:
    obj = API[name]
    if inspect.isfunction(obj) and "." in obj.__qualname__:  # a method: its docstring may be the base class's
        owner = importlib.import_module(obj.__module__)
        for part in obj.__qualname__.split(".")[:-1]:
            owner = getattr(owner, part, None)
        if owner is not None:
            return inspect.getdoc(getattr(owner, obj.__name__)) or ""
    return inspect.getdoc(obj) or ""


def _params(obj: object) -> list[str]:
    try:
        sig = inspect.signature(_func(obj))
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in ("self", "cls")]


def documented_names(doc: str) -> set[str]:
    """The parameter names of a numpydoc ``Parameters`` section (``a, b : float`` names two)."""
    if "Parameters\n----------" not in doc:
        return set()
    body = _SECTION.split(doc.split("Parameters\n----------", 1)[1])[0]
    names: set[str] = set()
    for line in body.splitlines():
        if line and not line[0].isspace():
            names.update(n.strip().lstrip("*") for n in line.split(" : ")[0].split(","))
    return names


def _returns_something(obj: object) -> bool:
    ann = inspect.signature(_func(obj)).return_annotation
    return ann not in (inspect.Signature.empty, None, "None", type(None), "NoReturn")


def without_parameters_section() -> list[str]:
    """Public functions with parameters whose docstring has no ``Parameters`` section."""
    return sorted(n for n, obj in API.items() if not inspect.isclass(obj) and not isinstance(obj, property)
                  and _params(obj) and "Parameters\n----------" not in _doc(n))


def test_the_api_is_found() -> None:
    assert len(API) > 800 and "suwave_analysis.fit.engine.least_squares_fit" in API
    assert "suwave_analysis.kinds.basis.lag_key" in API  # a public module's function not exported by a package


@pytest.mark.parametrize("name", sorted(API))
def test_public_api_is_documented(name: str) -> None:
    obj = API[name]
    doc = _doc(name)
    assert doc.strip() and doc.strip().splitlines()[0].strip(), f"{name} has no docstring (summary line)"
    if inspect.isclass(obj) or isinstance(obj, property):
        return
    documented = documented_names(doc)
    if not documented:
        return
    missing = [p for p in _params(obj) if p not in documented]
    assert not missing, f"{name}: its Parameters section does not document {', '.join(missing)}"
    if _returns_something(obj):
        assert re.search(r"\n(Returns|Yields)\n-{3,}", doc), f"{name}: numpydoc docstring without a Returns section"


def test_functions_with_parameters_have_a_parameters_section() -> None:
    listed = set(TODO.read_text(encoding="utf-8").split())
    found = set(without_parameters_section())
    new = sorted(found - listed)
    assert not new, f"public functions with parameters but no numpydoc Parameters section: {', '.join(new)}"
    done = sorted(listed - found)
    assert not done, f"remove from {TODO.name} (documented now, or gone): {', '.join(done)}"


def test_the_parameter_parser_reads_numpydoc() -> None:
    doc = "Do it.\n\nParameters\n----------\nx, y : float\n    Coordinates.\n**opts\n    More.\n\nReturns\n-------\nz\n"
    assert documented_names(doc) == {"x", "y", "opts"}
    assert documented_names("No sections.") == set()


def _options() -> list[tuple[str, list[str]]]:
    ctx = click.Context(cli)
    out: list[tuple[str, list[str]]] = []

    def walk(cmd: click.Command, path: list[str]) -> None:
        if isinstance(cmd, click.Group):
            for p in cmd.params:
                if isinstance(p, click.Option):
                    out.append((" ".join(path), [o for o in p.opts + p.secondary_opts if o.startswith("--")]))
            for n in cmd.list_commands(ctx):
                walk(cmd.get_command(ctx, n), path + [n])
            return
        for p in cmd.params:
            if isinstance(p, click.Option) and p.name != "help":
                out.append((" ".join(path), [o for o in p.opts + p.secondary_opts if o.startswith("--")]))

    walk(cli, ["suwave"])
    return out


DOCS = "\n".join(p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs").glob("*.md"))) + \
    (ROOT / "README.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("command, flags", _options(), ids=lambda x: x if isinstance(x, str) else "/".join(x))
def test_every_cli_option_is_in_the_docs(command: str, flags: list[str]) -> None:
    assert any(re.search(rf"(?<![\w-]){re.escape(f)}(?![\w-])", DOCS) for f in flags), \
        f"`{command}` option {' / '.join(flags)} is not mentioned in docs/*.md or README.md"
