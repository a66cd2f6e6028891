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
    """What the report needs of one log: overview, segments found, the labels chosen and why others were not.

    Parameters
    ----------
    path : Path
        The log file.
    rec : Recording
        Its recording (standard tables), summarised by :func:`log_overview`.
    found : sequence of Segment
        Every segment found in the log.
    chosen : sequence of str
        Labels (``"impact2"``) of the segments made into trials.
    selector : str or None
        The segment selector in force, if any.
    kind : str or None
        The declared kind, if any.
    refusal : str, optional
        Why no segment was found, when none was.

    Returns
    -------
    dict
        ``file``, ``overview``, ``segments`` (their dicts), ``chosen``, ``not_chosen`` (why) and ``refusal``.
    """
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

    Parameters
    ----------
    logs : mapping
        The log's name (the prefix of its trials' names) -> its :func:`log_entry`.
    trials : sequence of mapping
        The run's trial rows (``name``, ``status``, ``error``).

    Returns
    -------
    list of dict
        Per log: ``log``, ``file``, ``refusal`` and ``segments`` (name, kind, n, ``t0_s``, ``t1_s``,
        ``t_event_s`` [s], ``status`` "used" or "refused", ``reason``).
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
    """One timeline figure spec per log (``kind "log"``, ``step "segments"``), every segment labelled.

    Parameters
    ----------
    logs : mapping
        Log name -> its :func:`log_entry` (its ``overview`` is drawn).
    records : sequence of mapping
        The ``"logs"`` records of :func:`timeline_results` (segments with ``status`` and ``reason``).

    Returns
    -------
    list of dict
        One :func:`~suwave_analysis.report.specs_segments.segment_timeline_spec` per record, with ``kind``,
        ``step``, ``scope`` and the ``trials`` it shows.
    """
    out = []
    for rec in records:
        lg = logs[rec["log"]]
        status = {s["name"]: s["reason"] for s in rec["segments"]}
        segs = [dict(s, name=s["name"]) for s in rec["segments"]]
        spec = segment_timeline_spec(rec["log"], lg["overview"], segs, status=status, refusal=rec.get("refusal"))
        out.append(dict(spec, kind="log", step="segments", scope="log", trials=[s["name"] for s in segs]))
    return out
