"""What a run found, from the step results (plain dicts): parameters, failing phases, missing effects.

Step results follow the JSON contracts of their areas (``suwave fit``, ``suwave compare``,
``suwave diagnose``):

* *parameters* and *errors* are the typed ``records`` every fit, comparison and diagnosis writes
  (:mod:`suwave_analysis.models.results`, versioned by ``schema_version``): value, unit, stderr, 95 %
  interval, bounds, at-bound flag and source; :func:`param_rows` turns them into catalogue rows and
  :func:`parameter_table` into the rows of a report's parameter table; a step result without records
  (a validation) has none;
* a *finding* is an item of a ``findings`` list with ``significant`` true;
* a *verdict* is the ``verdict`` of a diagnosis with its ``baseline``, ``candidates`` and ``ladder``.
"""

from __future__ import annotations

import math
from pathlib import PurePath
from typing import Any, Mapping, Sequence

from ..kinds.registry import get_kind, kind_names
from ..models.results import ScopedParameter, errors_of, parameters_of

__all__ = ["PARAM_COLUMNS", "TABLE_COLUMNS", "param_rows", "parameter_table", "findings", "verdicts", "summarize",
           "pooled_exclude"]

PARAM_COLUMNS = ["kind", "step", "scope", "campaign", "trial", "file", "param", "path", "quantity",
                 "value", "unit", "stderr", "ci95_lo", "ci95_hi", "at_bound", "source"]
#: columns of :func:`parameter_table` (a report's parameter table)
TABLE_COLUMNS = ["parameter", "where", "value", "unit", "stderr", "ci95_lo", "ci95_hi", "at_bound", "source"]


def _num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _label(item: Any, i: int) -> str:
    if isinstance(item, Mapping):
        for k in ("effect", "name", "model", "trial", "channel", "file"):
            v = item.get(k)
            if isinstance(v, str) and v:
                return PurePath(v).name if k == "file" else v
    return str(i)


def _records(result: Any) -> tuple[list[ScopedParameter], list[dict[str, Any]]]:
    if not isinstance(result, Mapping) or "schema_version" not in result:
        return [], []
    return parameters_of(result), errors_of(result)


def _fields(sp: ScopedParameter) -> dict[str, Any]:
    """value, unit, stderr, ci95_lo, ci95_hi, at_bound, source of one typed record (NaN as None)."""
    p = sp.param
    lo, hi = (None, None) if p.ci95 is None else (c if math.isfinite(c) else None for c in p.ci95)
    return {"value": p.value, "unit": p.unit, "stderr": p.stderr if math.isfinite(p.stderr) else None,
            "ci95_lo": lo, "ci95_hi": hi, "at_bound": p.at_bound, "source": p.source}


def _kept(records: list[ScopedParameter], exclude: Sequence[str]) -> list[ScopedParameter]:
    return [sp for sp in records if sp.path.split(".", 1)[0] not in exclude]


def parameter_table(result: Any, exclude: Sequence[str] = ()) -> list[dict[str, Any]]:
    """The rows of a parameter table (:data:`TABLE_COLUMNS`) of one step result: parameter (its JSON key),
    where (the scope), value, unit, stderr, 95 % interval, at-bound flag and source.

    ``exclude`` leaves out the records under these top-level keys of the result (e.g. ``"logs"``).
    """
    params, _ = _records(result)
    return [{"parameter": sp.key, "where": sp.scope, **_fields(sp)} for sp in _kept(params, exclude)]


def param_rows(outcome: Mapping[str, Any], exclude: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Catalogue rows (:data:`PARAM_COLUMNS`) of one step outcome: its typed parameters and errors.

    ``exclude`` leaves out the records under these top-level keys of the result.
    """
    base = {"kind": outcome["kind"], "step": outcome["step"], "scope": outcome["scope"],
            "campaign": PurePath(str(outcome.get("campaign", ""))).name,
            "trial": ", ".join(outcome.get("trials", [])), "file": ", ".join(outcome.get("files", []))}
    params, errors = _records(outcome.get("result") or {})
    rows = [dict(base, param=sp.key, path=sp.path, quantity="parameter", **_fields(sp))
            for sp in _kept(params, exclude)]
    for e in errors:
        if e["path"].split(".", 1)[0] in exclude or not _num(e.get("value")):
            continue
        rows.append(dict(base, param=e["name"], path=e["path"], quantity="error", value=float(e["value"]),
                         unit=e["unit"], stderr=None, ci95_lo=None, ci95_hi=None, at_bound=None, source=""))
    return rows


def findings(result: Any, significant_only: bool = True) -> list[dict[str, Any]]:
    """Every finding in a compare/diagnose result (items of any ``findings`` list)."""
    out: list[dict[str, Any]] = []

    def walk(obj: Any, where: str) -> None:
        if isinstance(obj, Mapping):
            for k, v in obj.items():
                if k == "before":  # the comparison without the added effects: not the current model
                    continue
                if k == "findings" and isinstance(v, list):
                    for f in v:
                        if isinstance(f, Mapping) and (not significant_only or f.get("significant", True)):
                            out.append(dict(f, where=where))
                elif isinstance(v, (Mapping, list)):
                    walk(v, where)
        elif isinstance(obj, list):
            for i, v in enumerate(obj):
                walk(v, _label(v, i) if isinstance(v, Mapping) and _label(v, i) != str(i) else where)

    walk(result, "")
    return out


def verdicts(outcome: Mapping[str, Any]) -> dict[str, Any] | None:
    """The missing-effect verdict of a diagnosis outcome with the error before and after, or None."""
    res = outcome.get("result") or {}
    verdict = res.get("verdict")
    if not isinstance(verdict, Mapping):
        return None
    name = verdict.get("missing_effect")
    before = (res.get("baseline") or {}).get("rmse")
    after, delta_bic, params = None, None, {}
    for cand in res.get("candidates") or []:
        if isinstance(cand, Mapping) and cand.get("effect") == name:
            after, delta_bic = cand.get("rmse"), cand.get("delta_bic")
            params = {k: v for k, v in (cand.get("params") or {}).items() if isinstance(v, Mapping)}
            break
    ladder = [s for s in res.get("ladder") or [] if isinstance(s, Mapping)]
    if name and after is None and len(ladder) > 1:
        after = ladder[1].get("rmse")
    reduction = None
    if _num(before) and _num(after) and before > 0:
        reduction = 100.0 * (1.0 - after / before)
    discovered = [d for d in res.get("discovered") or [] if isinstance(d, Mapping)]
    return {"kind": outcome["kind"], "campaign": PurePath(str(outcome.get("campaign", ""))).name,
            "trials": list(outcome.get("trials", [])), "missing_effect": name,
            "explanation": verdict.get("explanation", ""), "confidence": verdict.get("confidence"),
            "rmse_before": before, "rmse_after": after, "reduction_pct": reduction, "delta_bic": delta_bic,
            "unit": res.get("unit"), "params": params,
            "noise_rms": res.get("noise_rms"), "ladder": ladder, "discovered": discovered[:5]}


def pooled_exclude(kind: Any) -> tuple[str, ...]:
    """The keys of a kind's pooled fit that hold its per-trial results (``TrialKind.pooled_trials_key``).

    Parameters
    ----------
    kind : str
        A step's kind (an unregistered one has none).

    Returns
    -------
    tuple of str
        ``("logs",)`` for thrust; empty for a kind whose pooled fit has no per-trial part.
    """
    key = get_kind(kind).pooled_trials_key if kind in kind_names() else None
    return (key,) if key else ()


def summarize(results: Mapping[str, Any]) -> dict[str, Any]:
    """The report's summary: what was fitted (with uncertainty), where models fail, what is missing."""
    steps = results.get("steps", [])
    fitted, failing, missing = [], [], []
    compared = {o["kind"] for o in steps if o.get("step") == "compare" and o.get("status") == "ok"}
    for o in steps:
        if o.get("status") != "ok":
            continue
        if o["step"] == "fit":
            excl = pooled_exclude(o["kind"]) if o["scope"] == "pooled" else ()
            for r in param_rows(o, excl):
                if r["quantity"] == "parameter" and (o["scope"] == "pooled" or len(steps) < 400):
                    fitted.append(r)
        if o["step"] == "compare" or (o["step"] == "diagnose" and o["kind"] not in compared):
            for f in findings(o.get("result")):
                failing.append({"kind": o["kind"], "step": o["step"], "trial": f.get("trial") or f.get("where")
                                or ", ".join(o.get("trials", [])),
                                **{k: f.get(k) for k in ("phase", "channel", "t_start_s", "t_end_s", "rmse",
                                                         "noise_rms", "ratio")}})
        if o["step"] == "diagnose":
            v = verdicts(o)
            if v is not None:
                missing.append(v)
    flagged = [{"kind": o["kind"], "step": o["step"], "scope": o.get("scope"),
                "trial": ", ".join(o.get("trials", [])), "flag": msg}
               for o in steps if o.get("status") == "ok" for msg in _flags(o.get("result"))]
    failing.sort(key=lambda f: -(f["ratio"] if _num(f.get("ratio")) else 0.0))
    by_phase = _by_phase(failing, results)
    counts = {
        "trials": len(results.get("trials", [])),
        "trials_failed": sum(t.get("status") == "failed" for t in results.get("trials", [])),
        "steps": len(steps),
        "steps_failed": sum(o.get("status") == "failed" for o in steps),
        "steps_skipped": sum(o.get("status") == "skipped" for o in steps),
        "steps_cached": sum(bool(o.get("cached")) for o in steps),
    }
    headline = [f"{len(flagged)} flagged result(s): values that are not estimates (see Flags)"] if flagged else []
    for o in steps:  # the pooled fits, with their uncertainty
        if o.get("step") == "fit" and o.get("scope") == "pooled" and o.get("status") == "ok":
            ps = list({r["param"]: r for r in reversed(fitted) if r["scope"] == "pooled" and r["kind"] == o["kind"]
                       and r["trial"] == ", ".join(o.get("trials", []))}.values())[::-1][:4]
            if ps:
                vals = ", ".join(_headline_value(o["kind"], r) for r in ps)
                headline.append(f"{o['kind']} fit over {len(o.get('trials', []))} trials: {vals}")
    for v in missing:
        if v["missing_effect"]:
            s = f"{v['kind']}: missing effect {v['missing_effect']}"
            if _num(v["rmse_before"]) and _num(v["rmse_after"]):
                u = f" {v['unit']}" if v.get("unit") else ""
                s += f"; RMSE {v['rmse_before']:.4g}{u} -> {v['rmse_after']:.4g}{u}"
                if v["reduction_pct"] is not None:
                    s += f" ({v['reduction_pct']:.0f} % lower)"
            headline.append(s)
        else:
            headline.append(f"{v['kind']}: no missing effect found")
    validation = None
    for o in steps:
        if o.get("step") == "validate" and o.get("status") == "ok" and isinstance(o.get("result"), Mapping):
            r = o["result"]
            problems = [f for f in r.get("findings") or [] if isinstance(f, Mapping)
                        and f.get("status") in ("fail", "warn", "error")]
            validation = {"passed": r.get("passed"), "exit_code": r.get("exit_code"), "counts": r.get("counts", {}),
                          "problems": problems[:100], "n_problems": len(problems)}
            c = r.get("counts", {})
            headline.append("validation: " + ("passed" if r.get("passed") else "FAILED") + " ("
                            + ", ".join(f"{v} {k}" for k, v in c.items()) + ")")
    return {"counts": counts, "fitted": fitted, "failing": failing[:50], "n_failing": len(failing), "flags": flagged,
            "validation": validation,
            "failing_by_phase": by_phase,
            "missing_effects": missing, "headline": headline}


def _headline_value(kind: str, r: Mapping[str, Any]) -> str:
    """``T_ss_N = 8.5 ± 0.0012 N``: the parameter, value, stderr and unit (dimensionless: no unit)."""
    unit = "" if r.get("unit") in (None, "", "1") else f" {r['unit']}"
    err = f" ± {r['stderr']:.2g}" if _num(r["stderr"]) else ""
    return f"{r['param']} = {r['value']:.4g}{err}{unit}"


def _flags(result: Any) -> list[str]:
    """The ``"flags"`` of a step result (fit/compare JSON; see ``suwave_analysis/fit/flags.py``)."""
    flags = result.get("flags") if isinstance(result, Mapping) else None
    return [str(f) for f in flags] if isinstance(flags, list) else []


def _by_phase(failing: list[dict[str, Any]], results: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Significant findings grouped by model kind and physical phase (rolling windows left out)."""
    n_kind: dict[str, int] = {}
    for t in results.get("trials", []):
        if t.get("kind"):
            n_kind[t["kind"]] = n_kind.get(t["kind"], 0) + 1
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for f in failing:
        if f.get("phase") and f.get("phase") != "window":
            groups.setdefault((f["kind"], str(f["phase"])), []).append(f)
    out = []
    for (kind, phase), fs in groups.items():
        ratios = [f["ratio"] for f in fs if _num(f.get("ratio"))]
        chans: dict[str, float] = {}
        for f in fs:
            if f.get("channel") and _num(f.get("ratio")):
                chans[str(f["channel"])] = max(chans.get(str(f["channel"]), 0.0), f["ratio"])
        trials = sorted({str(f["trial"]) for f in fs if f.get("trial")})
        starts = [f["t_start_s"] for f in fs if _num(f.get("t_start_s"))]
        ends = [f["t_end_s"] for f in fs if _num(f.get("t_end_s"))]
        out.append({"kind": kind, "phase": phase, "n_findings": len(fs), "trials": trials,
                    "n_trials_of_kind": n_kind.get(kind), "max_ratio": max(ratios) if ratios else None,
                    "channels": [c for c, _ in sorted(chans.items(), key=lambda kv: -kv[1])[:4]],
                    "t_start_s": min(starts) if starts else None, "t_end_s": max(ends) if ends else None})
    out.sort(key=lambda g: (g["kind"], -(g["max_ratio"] or 0.0)))
    return out
