"""The pipeline file (``pipelines/*.toml``): its schema, validation and the resolved :class:`PipelineSpec`.

A pipeline says which data to read, which steps to run per trial kind and where to write the report::

    [pipeline]
    name = "default"                      # default: the file's stem
    title = "SUWAVE sample campaign"

    [inputs]
    paths = ["../sample_logs"]            # directories (recursed), files or globs, relative to this file

    [thrust.fit]                          # a step table: present = run it
    filter_order = 6
    cutoff_hz = 8.0

    [takeoff.diagnose]

Every path written in the file is relative to the file's directory; the defaults (``reports/<name>/`` and
``reports/catalogue.parquet``) are relative to the working directory. Unknown keys and wrong types raise
:class:`~suwave_analysis.errors.SchemaError` naming the file, the key, what was found and what was expected.
The complete schema is in ``docs/pipelines.md``.
"""

from __future__ import annotations

import glob
import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from ..errors import SchemaError
from ..ingest.tomlfile import read_toml
from ..kinds.registry import kind_names, report_order

__all__ = ["KINDS", "StepConfig", "PipelineSpec", "load_pipeline", "parse_pipeline"]

KINDS = kind_names()  #: the step tables a pipeline file may have: one per registered kind (kinds.registry)

# keys a step table accepts: name -> (python types, description for messages)
_STR_LIST = (list, "a list of strings")
STEP_KEYS: dict[str, dict[str, tuple[Any, str]]] = {
    "fit": {
        "enabled": (bool, "true or false"),
        "filter_order": (int, "an integer (Butterworth design order, applied forward-backward)"),
        "cutoff_hz": ((int, float), "a number of Hz"),
        "t0_free": (bool, "true or false"),
        "figures": (bool, "true or false"),
        "options": (dict, "a table of extra keyword arguments"),
    },
    "compare": {
        "enabled": (bool, "true or false"),
        "effects": _STR_LIST,
        "fit": _STR_LIST,
        "figures": (bool, "true or false"),
        "options": (dict, "a table of extra keyword arguments"),
    },
    "diagnose": {
        "enabled": (bool, "true or false"),
        "candidates": _STR_LIST,
        "fit": _STR_LIST,
        "figures": (bool, "true or false"),
        "options": (dict, "a table of extra keyword arguments"),
    },
}
# the impact fit has no filter settings (its signal chain is docs/model.md §3.3's integration)
KIND_STEP_KEYS: dict[tuple[str, str], dict[str, tuple[Any, str]]] = {
    ("impact", "fit"): {k: v for k, v in STEP_KEYS["fit"].items() if k not in ("filter_order", "cutoff_hz",
                                                                               "t0_free")},
}
_TOP_KEYS = {"pipeline", "inputs", "validate", "report", *KINDS}
_PIPELINE_KEYS = {"name": (str, "a string"), "title": (str, "a string"), "description": (str, "a string"),
                  "out": (str, "a directory path"), "catalogue": (str, "a path (or \"none\")")}
_INPUT_KEYS = {"paths": _STR_LIST, "exclude": _STR_LIST, "overrides": (dict, "a table of sidecar keys")}
_VALIDATE_KEYS = {"enabled": (bool, "true or false"), "rules": (str, "a rules file path"),
                  "baseline": (str, "a baseline file path")}
_REPORT_KEYS = {"figures": (bool, "true or false"), "dpi": (int, "an integer"),
                "static": ((bool, str), 'false, true, "png" or "svg"')}
_NAME_RE = re.compile(r"^[A-Za-z0-9_.-]+$")


@dataclass(frozen=True)
class StepConfig:
    """One step to run: ``kind`` (trial kind), ``name`` (``fit``/``compare``/``diagnose``), ``settings``."""

    kind: str
    name: str
    settings: Mapping[str, Any]

    @property
    def key(self) -> tuple[str, str]:
        """``(kind, name)``, the step's key in the step registry."""
        return (self.kind, self.name)


@dataclass(frozen=True)
class PipelineSpec:
    """A validated pipeline.

    Attributes
    ----------
    path : Path
        The pipeline file (absolute).
    name, title, description : str
        Identity; ``name`` names the default output directory ``reports/<name>/``.
    inputs : tuple of Path
        Resolved input paths (globs expanded), absolute.
    input_patterns : tuple of str
        The ``inputs.paths`` entries as written.
    exclude : tuple of str
        Glob patterns (matched against paths relative to each input) of files to leave out.
    overrides : mapping
        Sidecar keys applied to every trial (highest precedence).
    steps : tuple of StepConfig
        In file order per kind.
    out : Path or None
        Output directory from the file (None: ``reports/<name>/`` under the CWD).
    catalogue : Path or None or False
        Catalogue location from the file (None: default; False: ``"none"``, do not record).
    validate : mapping or None
        ``{"rules": Path|None, "baseline": Path|None}`` when validation is enabled.
    report : mapping
        ``figures`` (bool), ``dpi`` (int).
    sha256 : str
        Hash of the canonical resolved content (the "pipeline hash" in reports and cache keys).
    """

    path: Path
    name: str
    title: str
    description: str
    inputs: tuple[Path, ...]
    input_patterns: tuple[str, ...]
    exclude: tuple[str, ...]
    overrides: Mapping[str, Any]
    steps: tuple[StepConfig, ...]
    out: Path | None
    catalogue: Path | None | bool
    validate: Mapping[str, Any] | None
    report: Mapping[str, Any] = field(default_factory=dict)
    sha256: str = ""

    def steps_for(self, kind: str) -> list[StepConfig]:
        """The configured steps of one trial kind, in file order."""
        return [s for s in self.steps if s.kind == kind]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form of the pipeline (paths as strings), as recorded in results.json."""
        return {
            "path": str(self.path), "name": self.name, "title": self.title, "description": self.description,
            "inputs": [str(p) for p in self.inputs], "input_patterns": list(self.input_patterns),
            "exclude": list(self.exclude), "overrides": dict(self.overrides),
            "steps": [{"kind": s.kind, "step": s.name, "settings": dict(s.settings)} for s in self.steps],
            "out": None if self.out is None else str(self.out),
            "catalogue": self.catalogue if isinstance(self.catalogue, bool) or self.catalogue is None
            else str(self.catalogue),
            "validate": None if self.validate is None else {k: None if v is None else str(v)
                                                            for k, v in self.validate.items()},
            "report": dict(self.report), "sha256": self.sha256,
        }


def _type_name(value: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
            dict: "a table"}.get(type(value), type(value).__name__)


def _check_table(path: Path, where: str, table: Any, allowed: Mapping[str, tuple[Any, str]]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise SchemaError(path, where, found=f"{_type_name(table)} {table!r}", expected="a table")
    for key, value in table.items():
        loc = f"{where}.{key}" if where else key
        if key not in allowed:
            raise SchemaError(path, loc, found=f"unknown key {key!r}",
                              expected=f"one of {', '.join(sorted(allowed))}")
        types, what = allowed[key]
        ok = isinstance(value, types) and not (types in (int, (int, float)) and isinstance(value, bool))
        if ok and types is list:
            ok = all(isinstance(v, str) for v in value)
        if not ok:
            raise SchemaError(path, loc, found=f"{_type_name(value)} {value!r}", expected=what)
    return dict(table)


def _resolve_inputs(path: Path, patterns: list[str]) -> tuple[Path, ...]:
    base = path.parent
    out: list[Path] = []
    for i, pat in enumerate(patterns):
        loc = f"inputs.paths[{i}]"
        if glob.has_magic(pat):
            full = pat if Path(pat).is_absolute() else str(base / pat)
            hits = sorted(Path(h).resolve() for h in glob.glob(full, recursive=True))
            if not hits:
                raise SchemaError(path, loc, found=f"the pattern {pat!r} matching nothing",
                                  expected=f"a glob matching files or directories (relative to {base})")
            out.extend(hits)
        else:
            p = Path(pat)
            p = (p if p.is_absolute() else base / p).resolve()
            log, _, sel = str(p).rpartition("#")
            if not p.exists() and sel and Path(log).is_file():  # a flight log with a segment selector
                out.append(p)
                continue
            if not p.exists():
                raise SchemaError(path, loc, found=f"{pat!r} ({p} does not exist)",
                                  expected="an existing file or directory, relative to the pipeline file")
            out.append(p)
    seen: dict[Path, None] = {}
    for p in out:
        seen.setdefault(p, None)
    return tuple(seen)


def _rel(path: Path, value: str) -> Path:
    p = Path(value)
    return p if p.is_absolute() else (path.parent / p).resolve()


def parse_pipeline(data: Mapping[str, Any], path: Path, available: Mapping[tuple[str, str], Any] | None = None
                   ) -> PipelineSpec:
    """Validate a parsed pipeline document.

    Parameters
    ----------
    data : mapping
        The TOML document as parsed.
    path : Path
        The file it came from (for messages and relative paths).
    available : mapping, optional
        Registered steps ``(kind, name) -> Step``; a step table naming no registered step is refused.

    Returns
    -------
    PipelineSpec
        The validated pipeline.
    """
    path = Path(path).resolve()
    data = dict(data)
    for key in data:
        if key not in _TOP_KEYS:
            raise SchemaError(path, key, found=f"unknown table {key!r}",
                              expected=f"one of {', '.join(sorted(_TOP_KEYS))}")
    head = _check_table(path, "pipeline", data.get("pipeline", {}), _PIPELINE_KEYS)
    name = head.get("name", path.stem)
    if not _NAME_RE.match(name):
        raise SchemaError(path, "pipeline.name", found=repr(name),
                          expected="letters, digits, '_', '.' or '-' (it names a directory)")
    if "inputs" not in data:
        raise SchemaError(path, "inputs", found="no [inputs] table", expected="[inputs] with paths = [...]")
    inputs = _check_table(path, "inputs", data["inputs"], _INPUT_KEYS)
    patterns = inputs.get("paths", [])
    if not patterns:
        raise SchemaError(path, "inputs.paths", found="no paths", expected="at least one directory, file or glob")
    resolved = _resolve_inputs(path, patterns)

    steps: list[StepConfig] = []
    for kind in report_order():  # steps in the one order of the kinds (kinds.registry)
        if kind not in data:
            continue
        kind_table = data[kind]
        if not isinstance(kind_table, dict):
            raise SchemaError(path, kind, found=_type_name(kind_table), expected="a table of steps")
        for step_name, settings in kind_table.items():
            loc = f"{kind}.{step_name}"
            if step_name not in STEP_KEYS or (available is not None and (kind, step_name) not in available):
                names = sorted(n for (k, n) in (available or {}) if k == kind) if available is not None \
                    else sorted(STEP_KEYS)
                raise SchemaError(path, loc, found=f"unknown step {step_name!r}",
                                  expected=f"one of {', '.join(names) or 'no steps'} for {kind} trials")
            if isinstance(settings, bool):
                settings = {"enabled": settings}
            checked = _check_table(path, loc, settings, KIND_STEP_KEYS.get((kind, step_name), STEP_KEYS[step_name]))
            if checked.get("filter_order", 1) < 1:
                raise SchemaError(path, f"{loc}.filter_order", found=str(checked["filter_order"]),
                                  expected="a positive integer")
            if checked.get("cutoff_hz", 1.0) <= 0:
                raise SchemaError(path, f"{loc}.cutoff_hz", found=str(checked["cutoff_hz"]),
                                  expected="a positive number of Hz")
            if checked.pop("enabled", True):
                steps.append(StepConfig(kind, step_name, MappingProxyType(checked)))

    validate = None
    if "validate" in data:
        v = _check_table(path, "validate", data["validate"], _VALIDATE_KEYS)
        if v.get("enabled", True):
            validate = {k: (_rel(path, v[k]) if k in v else None) for k in ("rules", "baseline")}
            for k, p in validate.items():
                if p is not None and not p.exists():
                    raise SchemaError(path, f"validate.{k}", found=f"{v[k]!r} ({p} does not exist)",
                                      expected="an existing file, relative to the pipeline file")
    report = {"figures": True, "dpi": 90, "static": False}
    report.update(_check_table(path, "report", data.get("report", {}), _REPORT_KEYS))
    if report["static"] not in (True, False, "png", "svg"):
        raise SchemaError(path, "report.static", found=repr(report["static"]), expected='false, true, "png" or "svg"')

    catalogue: Path | None | bool = None
    if "catalogue" in head:
        catalogue = False if head["catalogue"].lower() == "none" else _rel(path, head["catalogue"])
    spec = dict(
        path=path, name=name, title=head.get("title", name), description=head.get("description", ""),
        inputs=resolved, input_patterns=tuple(patterns), exclude=tuple(inputs.get("exclude", [])),
        overrides=MappingProxyType(dict(inputs.get("overrides", {}))), steps=tuple(steps),
        out=_rel(path, head["out"]) if "out" in head else None, catalogue=catalogue,
        validate=None if validate is None else MappingProxyType(validate), report=MappingProxyType(report),
    )
    canonical = json.dumps({k: v for k, v in PipelineSpec(**spec).to_dict().items() if k != "sha256"},
                           sort_keys=True, default=str)
    return PipelineSpec(**spec, sha256=hashlib.sha256(canonical.encode()).hexdigest())


def load_pipeline(path: str | Path, available: Mapping[tuple[str, str], Any] | None = None) -> PipelineSpec:
    """Read and validate ``path`` (a ``pipelines/*.toml`` file); see :func:`parse_pipeline`."""
    path = Path(path)
    data = read_toml(path, "pipeline file")
    return parse_pipeline(data, path, available)
