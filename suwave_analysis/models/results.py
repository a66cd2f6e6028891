"""Result documents: typed parameters and errors, written once, read by every formatter.

Every fit, comparison and diagnosis result (``to_dict()``, the ``--json`` documents and the steps of
``results.json``) carries, beside its own keys, ``"schema_version"`` (:data:`SCHEMA_VERSION`) and
``"records"``, two lists:

* ``"parameters"``: one :func:`parameter_entry` per estimated or reported parameter -- where it belongs
  (``scope``: a trial, a file's step, ``"pooled"``, ``"campaign"``, a candidate), the JSON ``key`` users
  script against (``T_ss_N``, ``tau_s``, ``C_V``), the model ``name``, and the typed block of
  :func:`param_block` (value, unit, stderr, ci95, bounds, at_bound, vary, source);
* ``"errors"``: one :func:`error_entry` per model error (RMS residual, RMSE, fit %), with its unit.

The lists follow the JSON Schema shipped as ``suwave_analysis/schemas/results.schema.json``
(:func:`schema`; the test suite validates every kind of result against it). The results catalogue,
``params.csv``, validate's model gates and the report's parameter tables read these lists
(:func:`parameters_of`, :func:`errors_of`) instead of searching documents for value-shaped mappings.

>>> from suwave_analysis.models.params import Parameter
>>> p = Parameter("tau", 0.1, "s", 1e-4, 5.0).estimated(0.1008, 0.0004, (0.1, 0.1016))
>>> e = parameter_entry(p, scope="stand_01#0", key="tau_s")
>>> (e["key"], e["unit"], e["stderr"], e["at_bound"])
('tau_s', 's', 0.0004, False)
>>> parameters_of(with_schema({}, [e]))[0].value
0.1008
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..errors import SchemaError
from .params import Parameter

__all__ = ["SCHEMA_VERSION", "SCHEMA_PATH", "ScopedParameter", "param_block", "parameter_entry", "block_entry",
           "error_entry", "parameters_of", "errors_of", "schema", "with_schema"]

SCHEMA_VERSION = 1  #: version of the ``parameters`` / ``errors`` lists (bumped on an incompatible change)
SCHEMA_PATH = Path(__file__).resolve().parents[1] / "schemas" / "results.schema.json"


def _num(x: Any) -> float | None:
    """A finite float, or None (JSON has no NaN)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def param_block(p: Parameter) -> dict[str, Any]:
    """The JSON block of one parameter: ``value, unit, stderr, ci95, lower, upper, at_bound, vary, source``.

    ``stderr`` and ``ci95`` are None when the value was not estimated; infinite bounds are None.
    """
    return {"value": float(p.value), "unit": p.unit,
            "stderr": _num(p.stderr),
            "ci95": None if p.ci95 is None else [_num(p.ci95[0]), _num(p.ci95[1])],
            "lower": _num(p.lower), "upper": _num(p.upper),
            "at_bound": bool(p.at_bound), "vary": bool(p.vary), "source": p.source}


def parameter_entry(p: Parameter, *, scope: str, key: str | None = None, path: str | None = None,
                    trial: str = "", file: str = "") -> dict[str, Any]:
    """One item of a result's ``parameters`` list.

    Parameters
    ----------
    p : Parameter
        The typed parameter (with its estimate, when fitted).
    scope : str
        Where it belongs: a trial name, ``"<file>#<k>"`` for the k-th step of a file, ``"pooled"``,
        ``"campaign"``, or ``"<candidate>"`` in a diagnosis.
    key : str, optional
        The JSON key of the value in the result document (``"tau_s"`` for ``tau``); default ``p.name``.
    path : str, optional
        Dotted location of its block in the document (``"logs.[stand_01].tau_s"``); default ``key``.
    trial, file : str
        The trial and file the value was estimated on (empty for pooled values).

    Returns
    -------
    dict
        The JSON record of the parameter (value, unit, uncertainty, bounds, source).
    """
    key = key or p.name
    return {"name": p.name, "key": key, "path": path or key, "scope": scope, "trial": trial, "file": file,
            **param_block(p)}


def block_entry(name: str, block: Mapping[str, Any], *, scope: str, path: str, trial: str = "", file: str = "",
                source: str = "") -> dict[str, Any]:
    """A ``parameters`` item from a document's own parameter block (``{"value", "unit", ...}`` as written
    by a comparison from its typed parameters): ``stderr``, ``ci95``, ``bounds`` (or ``lower``/``upper``),
    ``at_bound`` (a flag or the bound's name), ``free``/``vary`` and ``source`` are read when present."""
    bounds = block.get("bounds") or (block.get("lower"), block.get("upper"))
    ci = block.get("ci95")
    return {"name": name, "key": name, "path": path, "scope": scope, "trial": trial, "file": file,
            "value": float(block["value"]), "unit": str(block.get("unit", "")), "stderr": _num(block.get("stderr")),
            "ci95": None if not ci or all(c is None for c in ci) else [_num(ci[0]), _num(ci[1])],
            "lower": _num(bounds[0]), "upper": _num(bounds[1]), "at_bound": bool(block.get("at_bound")),
            "vary": bool(block.get("free", block.get("vary", block.get("stderr") is not None))),
            "source": str(block.get("source") or block.get("label") or source)}


def error_entry(name: str, value: float, unit: str, *, scope: str, path: str | None = None, trial: str = "",
                file: str = "", channel: str = "") -> dict[str, Any]:
    """One item of a result's ``errors`` list (an RMS residual, an RMSE, a fit percentage; ``path`` as in
    :func:`parameter_entry`)."""
    return {"name": name, "value": _num(value), "unit": unit, "path": path or name, "scope": scope, "trial": trial,
            "file": file, "channel": channel}


@dataclass(frozen=True)
class ScopedParameter:
    """A parameter read back from a result document, with where it belongs."""

    param: Parameter
    key: str
    scope: str
    path: str = ""
    trial: str = ""
    file: str = ""

    @property
    def value(self) -> float:
        """The parameter's value (SI)."""
        return self.param.value


def _check_version(doc: Mapping[str, Any], where: str) -> None:
    version = doc.get("schema_version")
    if version != SCHEMA_VERSION or not isinstance(doc.get("records"), Mapping):
        raise SchemaError(where, "schema_version", found=repr(version),
                          expected=f"schema_version {SCHEMA_VERSION} (a result of this suwave version)")


def parameters_of(doc: Mapping[str, Any], where: str = "result") -> list[ScopedParameter]:
    """The typed parameters of a result document (its ``records.parameters`` list).

    A document without ``schema_version`` :data:`SCHEMA_VERSION` raises
    :class:`~suwave_analysis.errors.SchemaError`.
    """
    _check_version(doc, where)
    out = []
    for e in doc["records"]["parameters"]:
        ci = e.get("ci95")
        p = Parameter(e["name"], e["value"], e.get("unit", ""),
                      -math.inf if e.get("lower") is None else e["lower"],
                      math.inf if e.get("upper") is None else e["upper"], bool(e.get("vary", True)),
                      source=e.get("source", ""),
                      stderr=math.nan if e.get("stderr") is None else e["stderr"],
                      ci95=None if ci is None else tuple(math.nan if c is None else c for c in ci),
                      at_bound=bool(e.get("at_bound", False)))
        out.append(ScopedParameter(p, e.get("key", p.name), e["scope"], e.get("path", ""), e.get("trial", ""),
                                   e.get("file", "")))
    return out


def errors_of(doc: Mapping[str, Any], where: str = "result") -> list[dict[str, Any]]:
    """The ``records.errors`` list of a result document (version checked as in :func:`parameters_of`)."""
    _check_version(doc, where)
    return [dict(e) for e in doc["records"]["errors"]]


def with_schema(doc: dict[str, Any], parameters: Iterable[Mapping[str, Any]],
                errors: Iterable[Mapping[str, Any]] = ()) -> dict[str, Any]:
    """``doc`` with ``schema_version`` and ``records`` (``parameters``, ``errors``) added (returns ``doc``)."""
    doc["schema_version"] = SCHEMA_VERSION
    doc["records"] = {"parameters": [dict(p) for p in parameters], "errors": [dict(e) for e in errors]}
    return doc


@lru_cache(maxsize=1)
def schema() -> dict[str, Any]:
    """The JSON Schema of the ``parameters`` / ``errors`` lists (``schemas/results.schema.json``)."""
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
