"""The worker tasks of a pipeline run: load a trial, run its per-trial steps, a pooled step, validation.

Tasks never raise: a failure becomes an outcome with its error (type, message, traceback), reported by
:func:`~suwave_analysis.pipeline.run.run_pipeline`, and the rest of the run completes.
"""

from __future__ import annotations

import base64
import io
import time
import traceback
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..errors import PipelineError, SuwaveError
from ..report.summary import param_rows
from .cache import jsonable
from .steps import Step

__all__ = ["load_task", "meta_task", "trial_task", "step_task", "validate_task"]


def _error_dict(exc: BaseException) -> dict[str, Any]:
    out = {"type": type(exc).__name__, "message": str(exc) or type(exc).__name__}
    if not isinstance(exc, SuwaveError):  # an unexpected error: keep where it came from
        out["traceback"] = "".join(traceback.format_exception(exc)[-3:])
    return out


def load_task(path: str, overrides: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Worker: read one data file into its trial (``{"status", "trials"|"error"}``).

    The file's sidecar and the nearest ``campaign.toml`` above it are resolved as by ``load_trials``.
    """
    t0 = time.perf_counter()
    try:
        from ..ingest.campaign import read_trial
        trial = read_trial(Path(path), dict(overrides) or None, name=name)
        return {"status": "ok", "trials": [trial], "elapsed_s": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - reported per trial, the run goes on
        return {"status": "failed", "error": _error_dict(exc), "elapsed_s": time.perf_counter() - t0}


def meta_task(load: Mapping[str, Any]) -> dict[str, Any]:
    """Worker: the small description of a loaded file that the scheduler needs (names, kinds, notes)."""
    if load["status"] != "ok":
        return {"status": "failed", "error": load["error"], "load_s": load.get("elapsed_s")}
    return {"status": "ok", "load_s": load.get("elapsed_s"), "trials": [
        {"name": str(t.name), "kind": str(t.kind), "notes": str(getattr(t, "notes", "") or ""),
         "config": jsonable(dict(getattr(t, "config", {}) or {}))} for t in load["trials"]]}


def trial_task(load: Mapping[str, Any], plan: Sequence[Mapping[str, Any]], figures: bool, dpi: int
               ) -> dict[str, Any]:
    """Worker: the planned per-trial steps of the loaded file's kind (``{"meta", "outcomes"}``)."""
    meta = meta_task(load)
    outcomes = []
    if meta["status"] == "ok":
        tm = meta["trials"][0]
        for p in plan:
            if p["kind"] == tm["kind"]:
                info = dict(p["info"], trials=[tm["name"]], cache_key=p["key"])
                outcomes.append(step_task(p["step"], "trial", [load], [(0, 0)], p["settings"], info, figures, dpi))
    return {"meta": meta, "outcomes": outcomes}


def _figure_png(fig: Any, dpi: int) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def step_task(step: Step, scope: str, loads: Sequence[Mapping[str, Any]], picks: Sequence[tuple[int, int]],
              settings: Mapping[str, Any], info: Mapping[str, Any], figures: bool, dpi: int,
              ) -> dict[str, Any]:
    """Worker: run one step on the picked trials ``[(load index, trial index)]``; never raises."""
    out = dict(info, status="ok", result=None, error=None, figures=[], elapsed_s=0.0, cpu_s=0.0, cached=False)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        trials = []
        for li, ti in picks:
            load = loads[li]
            if load["status"] != "ok":
                raise PipelineError(f"{info['files'][len(trials)]}: not loaded: {load['error']['message']}")
            trials.append(load["trials"][ti])
        fn = step.trial if scope == "trial" else step.pooled
        result = fn(trials, settings)
        out["result"] = jsonable(result.to_dict() if hasattr(result, "to_dict") else result)
        inner = _inner_failures(out["result"])
        if inner:  # the library went on past records it could not use (a batch): keep them visible
            out["inner_failures"] = inner
            if scope == "trial" and not any(r["quantity"] == "parameter" for r in param_rows(out)):
                more = f" (and {len(inner) - 1} more)" if len(inner) > 1 else ""
                raise PipelineError(f"{inner[0]['error']}{more}", inner=inner)
        if figures and step.figures is not None and settings.get("figures", True):
            import matplotlib
            matplotlib.use("Agg", force=False)
            for title, fig in step.figures(result, trials, scope, settings):
                out["figures"].append({"title": title, "png": None if fig is None else _figure_png(fig, dpi)})
    except Exception as exc:  # noqa: BLE001
        out.update(status="failed", error=_error_dict(exc))
    out["elapsed_s"], out["cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    return out


def _inner_failures(result: Any) -> list[dict[str, str]]:
    """The ``failures`` a library result lists itself (``[{"file", "error"}]``, the fit/compare contract)."""
    fails = result.get("failures") if isinstance(result, Mapping) else None
    if not isinstance(fails, list):
        return []
    out = []
    for f in fails:
        if isinstance(f, Mapping):
            err = f.get("error")
            msg = err.get("message") if isinstance(err, Mapping) else err
            out.append({"file": str(f.get("file", f.get("trial", ""))), "error": str(msg)})
        else:
            out.append({"file": "", "error": str(f)})
    return out


def validate_task(paths: Sequence[str], rules: str | None, baseline: str | None) -> dict[str, Any]:
    """Worker: run :func:`suwave_analysis.validate.validate` over the inputs."""
    info = {"kind": "all", "step": "validate", "scope": "pooled", "campaign": "", "trials": [], "files": []}
    out = dict(info, status="ok", result=None, error=None, figures=[], elapsed_s=0.0, cached=False)
    t0 = time.perf_counter()
    try:
        from ..validate import validate
        report = validate([Path(p) for p in paths], rules=rules, baseline=baseline)
        out["result"] = jsonable(report.to_dict())
        out["result"].setdefault("exit_code", getattr(report, "exit_code", None))
    except Exception as exc:  # noqa: BLE001
        out.update(status="failed", error=_error_dict(exc))
    out["elapsed_s"] = time.perf_counter() - t0
    return out


