"""The flight logs a pipeline segments: what the report shows of each on its timeline.

:func:`log_entry` keeps, when the inputs are discovered (the log is read then anyway), a log's overview
channels (:func:`~suwave_analysis.report.specs_segments.log_overview`, decimated), every segment found and
the ones its selector and kind choose. After the run, :func:`timeline_results` says for each segment whether
it was used or refused and why (not chosen by the selector or the kind, or its trial failed to load or in a
step) -- the ``"logs"`` list of ``results.json`` -- and :func:`timeline_figures` makes one figure spec per log
(:func:`~suwave_analysis.report.specs_segments.segment_timeline_spec`, drawn in the report's "Flight logs"
section and, with ``--static``, as PNG/SVG).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from ..report.specs_segments import log_overview, segment_timeline_spec

__all__ = ["log_entry", "timeline_results", "timeline_figures"]


def log_entry(path: Path, rec: Any, found: Sequence[Any], chosen: Sequence[str], selector: str | None,
              kind: str | None, refusal: str | None = None) -> dict[str, Any]:
    """What the report needs of one log: overview, segments found, the labels chosen and why others were not."""
    why = []
    if selector:
        why.append(f"not chosen by the selector {selector!r}")
    if kind:
        why.append(f"not of the declared kind {kind!r}")
    return {"file": str(path), "overview": log_overview(rec), "segments": [s.to_dict() for s in found],
            "chosen": list(chosen), "not_chosen": "; ".join(why) or "not chosen", "refusal": refusal}


def timeline_results(logs: Mapping[str, Mapping[str, Any]], trials: Sequence[Mapping[str, Any]]
                     ) -> list[dict[str, Any]]:
    """The ``"logs"`` records: each log's segments with ``status`` (used/refused) and ``reason``.

    ``logs`` maps the log's name (the prefix of its trials' names) to its :func:`log_entry`; ``trials`` are
    the run's trial rows (name, status, error).
    """
    rows = {t["name"]: t for t in trials}
    out = []
    for name, lg in logs.items():
        segs = []
        for s in lg["segments"]:
            label = f"{s['kind']}{s['n']}"
            row = rows.get(f"{name}#{label}")
            if label not in lg["chosen"]:
                status, reason = "refused", lg["not_chosen"]
            elif row is None or row.get("status") != "ok":
                err = (row or {}).get("error") or {}
                status, reason = "refused", f"{err.get('step', 'load')}: {err.get('message', 'not analysed')}"
            else:
                status, reason = "used", ""
            segs.append({"name": f"{name}#{label}", "kind": s["kind"], "n": s["n"], "t0_s": s["t0_s"],
                         "t1_s": s["t1_s"], "t_event_s": s.get("t_event_s"), "status": status, "reason": reason})
        out.append({"log": name, "file": lg["file"], "segments": segs, "refusal": lg.get("refusal")})
    return out


def timeline_figures(logs: Mapping[str, Mapping[str, Any]], records: Sequence[Mapping[str, Any]]
                     ) -> list[dict[str, Any]]:
    """One timeline figure spec per log (``kind "log"``, ``step "segments"``), every segment labelled."""
    out = []
    for rec in records:
        lg = logs[rec["log"]]
        status = {s["name"]: s["reason"] for s in rec["segments"]}
        segs = [dict(s, name=s["name"]) for s in rec["segments"]]
        spec = segment_timeline_spec(rec["log"], lg["overview"], segs, status=status, refusal=rec.get("refusal"))
        out.append(dict(spec, kind="log", step="segments", scope="log", trials=[s["name"] for s in segs]))
    return out
