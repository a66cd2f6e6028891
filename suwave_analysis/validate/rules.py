"""Validation rules: the packaged defaults merged with a user's TOML file, checked against a schema.

The schema *is* ``default_rules.toml``: a user file may only name checks and keys that exist there, with
values of the same type (an integer is accepted where a float is expected). Anything else is a
:class:`~suwave_analysis.errors.SchemaError` naming the file, the key, what was found and what was
expected, and the CLI exits with code 2.
"""

from __future__ import annotations

import copy
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import Any, Mapping

from ..errors import SchemaError
from ..ingest.tomlfile import parse_toml, read_toml
from ..kinds.registry import kind_names

__all__ = ["KINDS", "Rules", "load_rules"]

KINDS = (*kind_names(), "flight")  #: the registered trial kinds, and flight logs (autopilot, ROS)


def _defaults() -> dict[str, Any]:
    text = resources.files(__package__).joinpath("default_rules.toml").read_text(encoding="utf-8")
    return parse_toml(text, "default_rules.toml")


def _type_name(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string"}.get(type(v), type(v).__name__)


def _check_value(path: str, key: str, value: Any, default: Any) -> Any:
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, type(default))
    if not ok:
        raise SchemaError(path, f"key {key!r}", found=f"{value!r} ({_type_name(value)})",
                          expected=_type_name(default))
    if key.endswith("severity") and value not in ("fail", "warn"):
        raise SchemaError(path, f"key {key!r}", found=repr(value), expected="'fail' or 'warn'")
    if isinstance(value, float) and value < 0:
        raise SchemaError(path, f"key {key!r}", found=repr(value), expected="a value >= 0")
    return value


class Rules:
    """Resolved rules: ``rules.get(kind, check)`` gives that check's settings for a trial kind.

    Parameters
    ----------
    data : mapping
        Merged TOML document (defaults updated by the user's file).
    source : str
        Where the user part came from (``"defaults"`` or a path).
    """

    def __init__(self, data: Mapping[str, Any], source: str = "defaults") -> None:
        self._data = dict(data)
        self.source = source

    def checks(self) -> list[str]:
        """Names of the configured checks (the rules' top-level tables that are not kinds)."""
        return [k for k in self._data if k not in KINDS]

    def get(self, kind: str | None, check: str) -> dict[str, Any]:
        """Settings of ``check`` for ``kind``: the global table updated by ``[kind.check]``."""
        out = dict(self._data.get(check, {}))
        if kind in KINDS:
            out.update(self._data.get(kind, {}).get(check, {}))
        return out

    def enabled(self, kind: str | None, check: str) -> bool:
        """Whether ``check`` runs for ``kind`` (its ``enabled`` setting, default true)."""
        return bool(self.get(kind, check).get("enabled", True))

    def to_dict(self) -> dict[str, Any]:
        """A deep copy of the merged rules."""
        return copy.deepcopy(self._data)


def load_rules(path: str | PathLike[str] | None = None) -> Rules:
    """The default rules, updated by the TOML file at ``path`` when given.

    Raises
    ------
    SchemaError
        The file is not valid TOML, names an unknown check, kind or key, or gives a value of the wrong type.
    """
    data = _defaults()
    if path is None:
        return Rules(data)
    p = Path(path)
    user = read_toml(p, "rules file")
    checks = [k for k in data if k not in KINDS]
    for top, table in user.items():
        if top in KINDS:
            if not isinstance(table, dict):
                raise SchemaError(p, f"key {top!r}", found=_type_name(table), expected="a table of checks")
            for check, settings in table.items():
                _merge(p, f"{top}.{check}", check, settings, data, data.setdefault(top, {}), checks)
        else:
            _merge(p, top, top, table, data, data, checks)
    return Rules(data, source=str(p))


def _merge(path: Path, label: str, check: str, settings: Any, data: dict, target: dict, checks: list[str]) -> None:
    if check not in checks:
        raise SchemaError(path, f"table [{label}]", found=f"unknown check {check!r}",
                          expected=f"one of {', '.join(checks)} (or a kind: {', '.join(KINDS)})")
    if not isinstance(settings, dict):
        raise SchemaError(path, f"key {label!r}", found=_type_name(settings), expected="a table of settings")
    schema = dict(data[check])
    for kind in KINDS:  # keys that only appear under a kind (e.g. takeoff.gaps.min_visible_before_command)
        schema.update({k: v for k, v in data.get(kind, {}).get(check, {}).items() if k not in schema})
    dest = target.setdefault(check, {})
    for key, value in settings.items():
        if key not in schema:
            raise SchemaError(path, f"key {label}.{key}", found="an unknown key",
                              expected=f"one of {', '.join(sorted(schema))}")
        dest[key] = _check_value(str(path), f"{label}.{key}", value, schema[key])
