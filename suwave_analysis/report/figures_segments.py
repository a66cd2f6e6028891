"""The segments of a flight log on its timeline: one small figure per log.

:func:`segment_timeline_figure` draws the log's specific-force magnitude (and throttle, thrust when present),
decimated to at most ``max_points`` by a min/max envelope, with every segment's window shaded and labelled
``<kind><n>``. It takes the recording with its standard tables (:func:`~suwave_analysis.ingest.channels.map_channels`)
and the segments (:func:`~suwave_analysis.ingest.segments.find_segments`) and returns a
:class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..kinds.registry import get_kind, kind_names

__all__ = ["segment_timeline_figure"]



def _envelope(t: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Min/max per bucket so that short peaks survive decimation."""
    if t.size <= max_points:
        return t, y
    k = int(np.ceil(t.size / (max_points // 2)))
    n = (t.size // k) * k
    tb = t[:n].reshape(-1, k)[:, 0]
    yb = y[:n].reshape(-1, k)
    return np.repeat(tb, 2), np.stack([yb.min(1), yb.max(1)], 1).ravel()


def segment_timeline_figure(rec: Any, segments: Sequence[Any], *, title: str | None = None,
                            max_points: int = 20000) -> Figure:
    """The log's timeline with its segments shaded (time from the log's first sample) [s]."""
    fig = Figure(figsize=(9.0, 3.2), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    starts = [float(tab.t_s[0]) for tab in rec.tables.values() if len(tab) and tab.name in
              ("accel", "throttle", "thrust")]
    t0 = min(starts) if starts else 0.0
    if "accel" in rec.tables:
        acc = rec.tables["accel"]
        mag = np.sqrt(sum(np.square(np.asarray(acc.columns[c], float)) for c in ("a_x", "a_y", "a_z")))
        tt, yy = _envelope(np.asarray(acc.t_s, float) - t0, mag, max_points)
        ax.plot(tt, yy, lw=0.6, color="0.3", label="|specific force| [m/s²]")
    if "thrust" in rec.tables:
        th = rec.tables["thrust"]
        tt, yy = _envelope(np.asarray(th.t_s, float) - t0, np.asarray(th.columns["thrust"], float), max_points)
        ax.plot(tt, yy, lw=0.6, color="tab:red", label="thrust [N]")
    if "throttle" in rec.tables:
        tr = rec.tables["throttle"]
        ax2 = ax.twinx()
        ax2.step(np.asarray(tr.t_s, float) - t0, np.asarray(tr.columns["command"], float), where="post", lw=0.6,
                 color="tab:purple")
        ax2.set_ylabel("throttle [1]", color="tab:purple")
    for s in segments:
        c = (get_kind(s.kind).colour if s.kind in kind_names() else "tab:gray")
        ax.axvspan(s.t0_s - t0, s.t1_s - t0, color=c, alpha=0.18, lw=0)
        ax.annotate(s.label, ((s.t0_s + s.t1_s) / 2 - t0, 1.0), xycoords=("data", "axes fraction"), ha="center",
                    va="bottom", fontsize=7, color=c)
    ax.set_xlabel(f"time from the log's first sample [s] (t = {t0:.6g} s)")
    ax.set_title(title or f"{rec.path.name}: {len(segments)} segment(s)", fontsize=9, pad=12)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=7)
    return fig
