"""Docs are tested code (in the spirit of python-control's docstring tests).

* The public API -- every name a package's ``__init__`` exports in ``__all__`` -- is documented: each
  function, class, public method and property has a docstring, and a numpydoc ``Parameters`` section,
  where there is one, names every parameter of the signature.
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
_SECTION = re.compile(r"\n(Returns|Raises|Yields|Examples|Notes|See Also|Attributes|Warns|References)\n-{3,}")


def _packages() -> list[str]:
    return [m.name for m in pkgutil.walk_packages(suwave_analysis.__path__, "suwave_analysis.") if m.ispkg]


def _api() -> dict[str, object]:
    """``qualified name -> function`` of every function, class, public method and property in the API."""
    out: dict[str, object] = {}
    for pkg in ["suwave_analysis", *_packages()]:
        mod = importlib.import_module(pkg)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                out.setdefault(f"{getattr(obj, '__module__', pkg)}.{obj.__qualname__}", obj)
            if inspect.isclass(obj):
                for k, v in vars(obj).items():
                    if k.startswith("_"):
                        continue
                    f = v.fget if isinstance(v, property) else getattr(v, "__func__", v)
                    if inspect.isfunction(f):
                        out.setdefault(f"{obj.__module__}.{obj.__qualname__}.{k}", f)
    return out


API = _api()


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


def test_the_api_is_found() -> None:
    assert len(API) > 200 and "suwave_analysis.fit.engine.least_squares_fit" in API


@pytest.mark.parametrize("name", sorted(API))
def test_public_api_is_documented(name: str) -> None:
    obj = API[name]
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{name} has no docstring"
    if inspect.isclass(obj):
        return
    documented = documented_names(doc)
    if not documented:
        return
    params = [p for p in inspect.signature(obj).parameters.values() if p.name not in ("self", "cls")]
    missing = [p.name for p in params if p.name not in documented]
    assert not missing, f"{name}: its Parameters section does not document {', '.join(missing)}"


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
