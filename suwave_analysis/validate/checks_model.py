"""Model gates: fit the trials and hold the results against a baseline, an error limit and the diagnosis.

A motor that lost 10 % of its thrust, a drop rig whose coefficients drifted, a model that no longer
explains the data: each shows up as a failing check with its numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Mapping

from ..errors import SchemaError, SuwaveError
from ..fit.procedure import Procedure, fitted_kinds, procedure
from ..kinds.registry import kind_names
from ..models.results import ScopedParameter, errors_of, parameters_of
from .checks import Check, Emit
from .findings import Finding
from .rules import Rules
from .target import Target

__all__ = ["model_gates", "baseline_values"]

_GATES = {name: Check(name, 1, fitted_kinds(), "fitted trials", lambda *a: None, needs_recording=False)
          for name in ("baseline", "fit_error")}
_GATES["missing_effect"] = Check("missing_effect", 1, kind_names(), "trials of one kind",
                                 lambda *a: None, needs_recording=False)


def _is_estimate_scope(scope: str) -> bool:
    """The fits' own estimates: a step ``<file>#<k>``, ``pooled`` or ``campaign`` (not the paper procedure's
    means or a bootstrap, whose scopes carry a parenthesis)."""
    return "(" not in scope


def _fit_documents(doc: Any) -> list[Mapping[str, Any]]:
    """The fit results in a document: the ``fit`` steps of a ``results.json``, or the document itself."""
    if isinstance(doc, Mapping) and isinstance(doc.get("steps"), list):
        return [o["result"] for o in doc["steps"] if isinstance(o, Mapping) and o.get("step") == "fit"
                and o.get("status") == "ok" and isinstance(o.get("result"), Mapping)]
    return [doc] if isinstance(doc, Mapping) else []


def baseline_values(doc: Any, where: str = "baseline") -> dict[tuple[str, str], ScopedParameter]:
    """The fitted parameters of a results document, typed: ``(scope, key) -> ScopedParameter``.

    ``doc`` is a ``results.json`` of ``suwave run`` or the output of ``suwave fit thrust|impact --json``
    (their typed ``records``, :mod:`~suwave_analysis.models.results`). ``scope`` is ``"<file>#<k>"`` for the
    k-th step of a thrust log, ``"pooled"`` for the pooled thrust fit, or ``"campaign"`` for the global
    impact fit's C_B and C_V; ``key`` is the JSON key (``T_ss_N``, ``tau_s``, ``C_V``). A document of
    another schema version raises :class:`~suwave_analysis.errors.SchemaError`.
    """
    out: dict[tuple[str, str], ScopedParameter] = {}
    for result in _fit_documents(doc):
        for sp in parameters_of(result, where):
            if _is_estimate_scope(sp.scope):
                out[(sp.scope, sp.key)] = sp
    return out


def _load_baseline(path: Path) -> dict[tuple[str, str], ScopedParameter]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SchemaError(path, problem=f"cannot read baseline: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise SchemaError(path, f"line {exc.lineno}", found=exc.msg, expected="a JSON document") from None
    values = baseline_values(doc, str(path))
    if not values:
        raise SchemaError(path, found="no fitted parameters", expected="a results.json of `suwave run` or the "
                          "output of `suwave fit thrust|impact --json`")
    return values


def model_gates(targets: list[Target], rules: Rules, baseline: Path | None) -> list[Finding]:
    """Findings of the model gates for every trial kind present among ``targets``."""
    base = _load_baseline(baseline) if baseline is not None else None
    findings: list[Finding] = []
    by_kind: dict[str, list[Target]] = {}
    for t in targets:
        if t.trial is not None:
            by_kind.setdefault(t.kind, []).append(t)
    for kind, group in by_kind.items():
        trials = [t.trial for t in group]
        proc = procedure(kind)
        if proc is not None and (base is not None):
            try:
                fitted = proc.run(trials).to_dict()
            except SuwaveError as exc:
                for t in group:
                    e = Emit(t, _GATES["baseline"], "fail")
                    e.fail(f"{kind} fit failed: {exc}")
                    findings += e.findings
                fitted = None
            if fitted is not None:
                findings += _gate_baseline(kind, proc, group, fitted, base, rules)
                findings += _gate_error(kind, proc, group, fitted, rules)
        if rules.enabled(kind, "missing_effect"):
            findings += _gate_missing(kind, group, rules)
    return findings


def _se(sp: ScopedParameter) -> float:
    se = sp.param.stderr
    return float(se) if math.isfinite(se) else 0.0


def _compare(e: Emit, scope: str, key: str, new: ScopedParameter, old: ScopedParameter,
             s: Mapping[str, Any]) -> None:
    nv, ns, ov, os_ = new.value, _se(new), old.value, _se(old)
    tol = max(s["rel_tolerance"] * abs(ov), s["n_sigma"] * math.hypot(ns, os_))
    diff = nv - ov
    unit = new.param.unit
    msg = (f"{scope} {key} = {nv:.5g} ± {ns:.2g} against the baseline {ov:.5g} ± {os_:.2g} "
           f"(change {diff:+.3g}, allowed ±{tol:.3g}) {unit}")
    (e.fail if abs(diff) > tol else e.ok)(msg, value=nv, limit=ov, unit=unit, channel=key)


def _gate_baseline(kind: str, proc: Procedure, group: list[Target], fitted: dict, base: dict,
                   rules: Rules) -> list[Finding]:
    s = rules.get(kind, "baseline")
    if not s.get("enabled", True):
        return []
    new = baseline_values(fitted, f"{kind} fit")
    out = []
    for t in group:
        e = Emit(t, _GATES["baseline"], str(s.get("severity", "fail")))
        name = t.path.name
        if proc.per_file:
            scopes = [k for k in new if k[0].rpartition("#")[0] == name]
        else:
            scopes = [k for k in new if k[0] == "campaign"]
        matched = [sc for sc in scopes if sc in base]
        if proc.per_file and not matched:  # a new file: hold its fit to the pooled baseline
            matched = [sc for sc in scopes if ("pooled", sc[1]) in base]
            for sc in matched:
                _compare(e, name, sc[1], new[sc], base[("pooled", sc[1])], s)
        else:
            for sc in matched:
                _compare(e, name if proc.per_file else "campaign", sc[1], new[sc], base[sc], s)
        if not e.findings:
            e.skip("not applicable: the baseline has no parameters for this file")
        out += e.findings
    return out


def _gate_error(kind: str, proc: Procedure, group: list[Target], fitted: dict, rules: Rules) -> list[Finding]:
    s = rules.get(kind, "fit_error")
    if not s.get("enabled", True):
        return []
    errors = [er for er in errors_of(fitted, f"{kind} fit") if er["value"] is not None]
    limit = float(s[proc.limit_key])
    rms: dict[str | None, float] = {}  # by file name (per-file procedures), else the campaign's under None
    for er in errors:
        if er["name"] != proc.error:
            continue
        if proc.per_file and er["scope"] != "pooled":
            name = Path(er["file"]).name
            rms[name] = max(rms.get(name, 0.0), float(er["value"]))
        elif not proc.per_file and er["scope"] == "campaign" and None not in rms:
            rms[None] = float(er["value"])
    out = []
    for t in group:
        e = Emit(t, _GATES["fit_error"], str(s.get("severity", "fail")))
        r = rms.get(t.path.name if proc.per_file else None)
        if r is not None:
            (e.fail if r > limit else e.ok)(proc.message.format(value=r, limit=limit), value=r, limit=limit,
                                            unit=proc.unit)
        out += e.findings
    return out


def _gate_missing(kind: str, group: list[Target], rules: Rules) -> list[Finding]:
    s = rules.get(kind, "missing_effect")
    from ..compare.diagnose import diagnose

    out = []
    try:
        verdict = diagnose([t.trial for t in group], model=kind).to_dict().get("verdict", {})
        missing, why = verdict.get("missing_effect"), verdict.get("explanation", "")
        err = None
    except SuwaveError as exc:
        missing, why, err = None, "", exc
    for t in group:
        e = Emit(t, _GATES["missing_effect"], str(s.get("severity", "fail")))
        if err is not None:
            e.fail(f"diagnosis failed: {err}")
        elif missing:
            e.fail(f"the {kind} model misses an effect: {missing} ({why})", value=str(missing))
        else:
            e.ok(f"no significant missing effect in the {kind} model ({why})")
        out += e.findings
    return out
