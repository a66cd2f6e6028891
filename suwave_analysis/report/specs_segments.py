"""A flight log's segments on its timeline: one figure spec per log, for the report and ``suwave ingest --plot``.

:func:`log_overview` takes a recording with its standard tables
(:func:`~suwave_analysis.ingest.channels.map_channels`) and keeps, as plain data, its overview channels
against the log's time: the specific-force magnitude ``|f|`` of ``accel``, the ``throttle`` command, the
``thrust`` and an altitude (``BARO.Alt``, ``VFR_HUD.alt``) where the log has them, each decimated to at most
``max_points`` by a min/max envelope (short peaks, a water entry, survive). :func:`segment_timeline_spec`
turns an overview and the segments (``Segment.to_dict()`` records) into a figure spec (:mod:`.specs`): one
panel per channel, every segment a span labelled ``<log>#<kind><n>`` with its window, used and refused
segments coloured apart, the refusal's reason in the hover and in the table under the figure. The same spec
is drawn by Bokeh in the report and by matplotlib (:mod:`.static`) for ``--static`` and ``ingest --plot``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.colors import to_hex

from ..kinds.registry import get_kind, kind_names
from .specs import figure_spec, panel, series

__all__ = ["log_overview", "segment_timeline_spec", "envelope", "kind_colour", "REFUSED_COLOUR"]

REFUSED_COLOUR = "#9e9e9e"  #: a segment found but not analysed


def kind_colour(kind: str) -> str:
    """The hex colour a kind declares (:attr:`~suwave_analysis.kinds.registry.TrialKind.colour`); grey if unknown.

    Parameters
    ----------
    kind : str
        A trial kind's name (``"impact"``, ``"takeoff"``, ...).

    Returns
    -------
    str
        ``"#rrggbb"``.
    """
    return to_hex(get_kind(kind).colour if kind in kind_names() else "tab:gray")

_ALTITUDE = (("BARO", "Alt"), ("BARO[0]", "Alt"), ("VFR_HUD", "alt"))


def envelope(t: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Min and max per bucket of a long series (at most ``max_points`` points), so that short peaks survive.

    Parameters
    ----------
    t, y : ndarray
        Times [s] and values of the series.
    max_points : int
        Most points returned; a series no longer is returned as it is.

    Returns
    -------
    (ndarray, ndarray)
        Each bucket's first time twice, and its minimum then maximum (a trailing partial bucket is dropped).
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    if t.size <= max_points:
        return t, y
    k = int(np.ceil(t.size / (max_points // 2)))
    n = (t.size // k) * k
    tb = t[:n].reshape(-1, k)[:, 0]
    yb = y[:n].reshape(-1, k)
    return np.repeat(tb, 2), np.stack([np.nanmin(yb, 1), np.nanmax(yb, 1)], 1).ravel()


def log_overview(rec: Any, max_points: int = 20000) -> dict[str, Any]:
    """The log's overview channels (module docstring), times from the log's first sample.

    Parameters
    ----------
    rec : Recording
        The log's standard tables (``accel``, ``throttle``, ``thrust``, an altitude; those present are drawn).
    max_points : int
        Most points per channel (longer ones are reduced to their :func:`envelope`).

    Returns
    -------
    dict
        ``{"t0_s", "channels": [{"name", "unit", "t", "y"}]}``: ``t0_s`` the first sample in the log's
        clock [s], ``t`` [s] from it, as lists.
    """
    chans: list[tuple[str, str, np.ndarray, np.ndarray]] = []
    if "accel" in rec.tables:
        acc = rec.tables["accel"]
        mag = np.sqrt(sum(np.square(np.asarray(acc.columns[c], float)) for c in ("a_x", "a_y", "a_z")))
        chans.append(("|specific force|", "m/s^2", np.asarray(acc.t_s, float), mag))
    if "throttle" in rec.tables:
        tr = rec.tables["throttle"]
        chans.append(("throttle", "1", np.asarray(tr.t_s, float), np.asarray(tr.columns["command"], float)))
    if "thrust" in rec.tables:
        th = rec.tables["thrust"]
        chans.append(("thrust", "N", np.asarray(th.t_s, float), np.asarray(th.columns["thrust"], float)))
    for table, col in _ALTITUDE:
        tab = rec.tables.get(table)
        if tab is not None and col in tab.columns and len(tab):
            chans.append(("altitude", "m", np.asarray(tab.t_s, float), np.asarray(tab.columns[col], float)))
            break
    t0 = min((float(t[0]) for _, _, t, _ in chans if t.size), default=0.0)
    out = []
    for name, unit, t, y in chans:
        tt, yy = envelope(t - t0, y, max_points)
        out.append({"name": name, "unit": unit, "t": tt.tolist(), "y": yy.tolist()})
    return {"t0_s": t0, "channels": out}


def _status(seg: Mapping[str, Any], status: Mapping[str, str] | None) -> tuple[bool, str]:
    """``(used, reason)`` of a segment: used unless ``status`` gives it a refusal reason."""
    if status is None or seg["name"] not in status:
        return True, ""
    reason = status[seg["name"]]
    return reason == "", reason


def segment_timeline_spec(log: str, overview: Mapping[str, Any], segments: Sequence[Mapping[str, Any]], *,
                          status: Mapping[str, str] | None = None, refusal: str | None = None,
                          title: str | None = None) -> dict[str, Any]:
    """The figure spec of one log's timeline with its segments.

    Parameters
    ----------
    log : str
        The log's name (file stem).
    overview : mapping
        :func:`log_overview` of the log.
    segments : sequence of mapping
        ``Segment.to_dict()`` of every segment found (name, kind, n, t0_s, t1_s, t_event_s, ...), log clock.
    status : mapping, optional
        ``{segment name: ""}`` for a segment analysed, ``{segment name: reason}`` for one refused (not chosen,
        or its trial failed); segments not in it count as used.
    refusal : str, optional
        Why the whole log gave no segment (a note on the figure).
    title : str, optional
        The figure's title (default: the log's name and its counts of segments used and refused).

    Returns
    -------
    dict
        A figure spec (one panel per overview channel, each segment a shaded span) with a ``table`` of the
        segments (window [s], status, reason).
    """
    t0 = float(overview.get("t0_s", 0.0))
    spans, rows = [], []
    n_used = 0
    for seg in sorted(segments, key=lambda s: s["t0_s"]):
        used, reason = _status(seg, status)
        n_used += used
        colour = kind_colour(seg["kind"]) if used else REFUSED_COLOUR
        a, b = float(seg["t0_s"]) - t0, float(seg["t1_s"]) - t0
        hover = (f"{seg['name']}: {seg['kind']}, {seg['t0_s']:.3f}..{seg['t1_s']:.3f} s"
                 + (" (used)" if used else f" (refused: {reason})"))
        spans.append({"x0": a, "x1": b, "color": colour, "alpha": 0.22 if used else 0.12, "hover": hover,
                      "label": f"{log}#{seg['kind']}{seg['n']}", "status": "used" if used else "refused"})
        rows.append([f"{log}#{seg['kind']}{seg['n']}", seg["kind"], f"{seg['t0_s']:.3f}", f"{seg['t1_s']:.3f}",
                     "used" if used else "refused", reason])
    panels = []
    for i, ch in enumerate(overview.get("channels", [])):
        style = "line"
        panels.append(panel(ch["name"], ch["unit"], [series(ch["name"], ch["t"], ch["y"], style, "#444444", 1.0)],
                            height=200 if i == 0 else 140, spans=spans))
    notes = [f"log refused: {refusal}"] if refusal else []
    spec = figure_spec(f"log-{log}-segments", title or f"{log}: {len(rows)} segment(s) on the log's timeline "
                                                     f"({n_used} used, {len(rows) - n_used} refused)", panels,
                       x_label=f"time from the log's first sample (t = {t0:.6g} s)", x_unit="s",
                       caption="Each shaded span is a segment's window (coloured by kind when analysed, grey "
                               "when refused); hover a span for its window and status.", notes=notes)
    spec["table"] = {"headers": ["segment", "kind", "t0 [s]", "t1 [s]", "status", "reason"], "rows": rows}
    return spec
