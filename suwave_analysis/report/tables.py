"""Tables for people: parameters with names, units, uncertainty, bounds and source; findings; channel errors.

Raw dict paths (``trials.[takeoff_01].nuisance.yaw``) stay in ``results.json``; rows here carry a
readable name (the docs/model.md symbol and its doc line), the trial it belongs to and what it is
(model parameter, effect parameter, nuisance of a trial). :func:`param_fields` is the one place that
reads a result entry's typed fields (``unit``, ``stderr``, ``ci95``/``interval``, ``at_bound``,
``source``, ``bounds``); what an entry lacks is taken from the model's parameter definitions.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any, Iterator, Mapping, Sequence

__all__ = ["PARAM_HEADERS", "param_fields", "describe", "step_params", "effect_params", "finding_rows",
           "channel_rows", "fit_text"]

PARAM_HEADERS = ["parameter", "value", "unit", "stderr", "95 % interval", "at bound", "source"]

#: unit suffixes of result keys (``T_ss_N``, ``tau_s``, ``rms_mps2``)
_SUFFIX = {"N": "N", "s": "s", "m": "m", "mps": "m/s", "mps2": "m/s^2", "deg": "deg", "rad": "rad", "kg": "kg",
           "Hz": "Hz"}
_NUISANCE_DOC = {"dZ": "height offset of the markers", "X0": "x offset of the start position",
                 "Y0": "y offset of the start position", "yaw": "yaw offset of the motion-capture frame",
                 "t_cmd": "time of the command", "tare": "load-cell tare", "bias": "accelerometer bias",
                 "t_entry": "time of water entry", "v0": "entry speed", "offset": "signal offset"}
#: keys of a diagnosis result whose parameters are shown with the story, not as step parameters
_DIAG_KEYS = ("baseline", "ladder", "candidates", "discovered")


def _num(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _pair(x: Any) -> tuple[float, float] | None:
    if isinstance(x, Mapping):
        x = (x.get("lo", x.get("low", x.get("lower"))), x.get("hi", x.get("high", x.get("upper"))))
    if isinstance(x, (list, tuple)) and len(x) == 2 and all(_num(v) for v in x):
        return float(x[0]), float(x[1])
    return None


def param_fields(entry: Mapping[str, Any]) -> dict[str, Any]:
    """``value, unit, stderr, ci95 (lo, hi), bounds, at_bound, source`` of a result entry (None when absent)."""
    stderr = entry.get("stderr")
    ci = _pair(entry.get("ci95", entry.get("interval")))
    at = entry.get("at_bound")
    return {"value": float(entry["value"]), "unit": entry.get("unit"),
            "stderr": float(stderr) if _num(stderr) else None, "ci95": ci, "bounds": _pair(entry.get("bounds")),
            "at_bound": at if at not in (None, False, "") else None, "source": entry.get("source")}


@lru_cache(maxsize=64)
def _model_params(kind: str) -> dict[str, Any]:
    try:
        from ..kinds.registry import make_model

        return dict(make_model(kind).params().items())
    except Exception:  # noqa: BLE001 - an unknown kind has no definitions: the result's own fields are used
        return {}


@lru_cache(maxsize=128)
def _effect_params(kind: str, effect: str) -> dict[str, Any]:
    try:
        from ..models.effects import load_effect

        return dict(load_effect(effect, kind)().params().items())
    except Exception:  # noqa: BLE001 - not a catalogue effect
        return {}


def describe(kind: str, key: str) -> dict[str, Any]:
    """``{symbol, doc, unit, bounds, source, role, trial}`` of a parameter key of a ``kind`` result."""
    trial, sep, short = key.rpartition(":")
    if sep:  # "<trial>:<name>": a nuisance parameter of one trial
        return {"symbol": short, "doc": _NUISANCE_DOC.get(short, "nuisance"), "unit": None, "bounds": None,
                "source": None, "role": "nuisance", "trial": trial}
    effect, dot, name = key.partition(".")
    if dot:
        p = _effect_params(kind, effect).get(key)
        return {"symbol": name, "doc": f"{p.doc if p else ''} ({effect})".strip(), "unit": p.unit if p else None,
                "bounds": (p.lower, p.upper) if p else None, "source": p.source if p else None, "role": "effect",
                "trial": None}
    unit = None
    m = re.match(r"^(.*?)_(N|s|m|mps|mps2|deg|rad|kg|Hz)$", key)
    if m and m.group(1) in _model_params(kind):
        key, unit = m.group(1), _SUFFIX[m.group(2)]
    p = _model_params(kind).get(key)
    return {"symbol": key, "doc": p.doc if p else _NUISANCE_DOC.get(key, ""), "unit": p.unit if p else unit,
            "bounds": (p.lower, p.upper) if p else None, "source": p.source if p else None,
            "role": "model" if p else "other", "trial": None}


def _at_bound(value: float, bounds: tuple[float, float] | None) -> str | None:
    if not bounds:
        return None
    lo, hi = bounds
    span = hi - lo if math.isfinite(hi - lo) and hi > lo else max(abs(value), 1.0)
    if math.isfinite(lo) and value - lo <= 1e-6 * span:
        return "lower"
    if math.isfinite(hi) and hi - value <= 1e-6 * span:
        return "upper"
    return None


def row(kind: str, key: str, entry: Mapping[str, Any], source: str, trial: str | None = None) -> dict[str, Any]:
    """One parameter row for people (see :data:`PARAM_HEADERS`)."""
    d, f = describe(kind, key), param_fields(entry)
    bounds = f["bounds"] or d["bounds"]
    at = f["at_bound"] or _at_bound(f["value"], bounds)
    name = d["symbol"] + (f" — {d['doc']}" if d["doc"] else "")
    ci, src = f["ci95"], f["source"] or source
    if ci is None and f["stderr"] is not None and math.isfinite(f["stderr"]) and f["stderr"] > 0:
        ci = (f["value"] - 1.96 * f["stderr"], f["value"] + 1.96 * f["stderr"])  # normal approximation
        src += "; interval ±1.96 stderr"
    return {"parameter": name, "symbol": d["symbol"], "role": d["role"], "trial": d["trial"] or trial,
            "value": f["value"], "unit": f["unit"] or d["unit"] or "", "stderr": f["stderr"], "ci95": ci,
            "at_bound": at or "", "source": src}


def _params_in(obj: Any, skip: Sequence[str]) -> Iterator[tuple[str, Mapping[str, Any]]]:
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            if k in skip:
                continue
            if isinstance(v, Mapping) and _num(v.get("value")):
                yield str(k), v
            elif isinstance(v, Mapping) and k not in ("paper_procedure", "before", "fit_summary", "summary"):
                yield from _params_in(v, ())


def step_params(o: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The parameters of a step outcome, each once: fit values, a trial's model values and nuisance.

    Per-trial structures (``trials``, ``logs``, ``drops``) give rows with their trial; a pooled fit's
    per-log copies and a diagnosis's baseline/ladder/candidate copies are left out.
    """
    res, kind = o.get("result") or {}, o["kind"]
    src = f"fitted ({o['step']}, {o['scope']}" + (f" over {len(o.get('trials', []))} trials)" if o["scope"] == "pooled"
                                                 else ")")
    out, seen = [], set()
    if o["step"] == "diagnose":
        return []
    per = [(t.get("name") or t.get("trial"), t) for key in ("trials", "logs", "drops")
           for t in res.get(key) or [] if isinstance(t, Mapping)] if o["scope"] == "trial" else []
    for k, v in _params_in(res, ("trials", "logs", "drops")):
        out.append(row(kind, k, v, src))
        seen.add(k)
    for trial, t in per:
        for group in ("model_values", "nuisance", None):
            items = t.get(group, {}) if group else {k: v for k, v in t.items() if k not in ("model_values", "nuisance")}
            for k, v in (items.items() if isinstance(items, Mapping) else []):
                if isinstance(v, Mapping) and _num(v.get("value")) and (trial, k) not in seen:
                    seen.add((trial, k))
                    r = row(kind, k, v, "nuisance of the trial" if group == "nuisance" else src, trial)
                    if group == "nuisance":
                        r["role"] = "nuisance"
                    if group == "model_values" and v.get("default") is not None and not v.get("source"):
                        r["source"] = f"fitted; default {v['default']:.4g}"
                    out.append(r)
    return out


def effect_params(kind: str, candidate: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Rows of a diagnosis candidate's fitted effect parameters (named, with units and uncertainty)."""
    return [row(kind, k, v, f"fitted (diagnose, {candidate.get('effect')})")
            for k, v in (candidate.get("params") or {}).items() if isinstance(v, Mapping) and _num(v.get("value"))]


def fit_text(fit_percent: Any) -> str:
    """MATLAB ``compare`` fit %, or ``n/a: flat channel`` when negative (a channel that hardly moves)."""
    if not _num(fit_percent):
        return ""
    return "n/a: flat channel" if fit_percent < 0 else f"{fit_percent:.1f} %"


def finding_rows(steps: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Significant findings of compare steps (and of diagnoses of kinds without one), one row each."""
    from .summary import findings

    compared = {o["kind"] for o in steps if o.get("step") == "compare" and o.get("status") == "ok"}
    out = []
    for o in steps:
        if o.get("status") != "ok" or not (o["step"] == "compare" or (o["step"] == "diagnose"
                                                                      and o["kind"] not in compared)):
            continue
        for f in findings(o.get("result")):
            if f.get("phase") == "window":
                continue
            out.append({"kind": o["kind"], "trial": f.get("trial") or f.get("where") or ", ".join(o["trials"]),
                        "channel": f.get("channel"), "phase": f.get("phase"), "t_start_s": f.get("t_start_s"),
                        "t_end_s": f.get("t_end_s"), "ratio": f.get("ratio"), "rmse": f.get("rmse"),
                        "noise_rms": f.get("noise_rms"), "unit": f.get("unit") or ""})
    out.sort(key=lambda f: -(f["ratio"] if _num(f["ratio"]) else 0.0))
    return out


def channel_rows(trial: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per channel of a compared trial: unit, RMSE, noise floor, error over the noise and fit %."""
    return [{"channel": c, "unit": m.get("unit", ""), "rmse": m.get("rmse"), "noise": m.get("noise_floor"),
             "ratio": m.get("ratio"), "fit": fit_text(m.get("fit_percent"))}
            for c, m in (trial.get("channels") or {}).items()]
