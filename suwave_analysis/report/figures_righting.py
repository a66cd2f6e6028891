"""Figures of the righting model (docs/model.md §8), drawn from result objects (no physics recomputed).

:func:`righting_figure` is the paper's Fig. 10 analogue: snapshots of wing and body at fixed
intervals, then qW, qB and the thrust T against time. :func:`righting_sweep_figure` is the Fig. 9
analogue for righting: the outcome and the time to right against the swept parameter.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from .canvas import new_figure, outcome_sweep

__all__ = ["righting_figure", "righting_sweep_figure"]

OUTCOME_COLOURS = {"righted": "tab:green", "not_righted": "tab:red", "tumble": "tab:purple", "dive": "tab:blue"}


def _snapshot_times(result: Any, interval: float, until: float | None) -> np.ndarray:
    t_last = float(result.t_s[-1])
    if until is None:
        ts = result.t_settled_s
        until = max(1.2, ts + 0.2) if math.isfinite(ts) else t_last
    return np.arange(result.t_start_s, min(until, t_last) + 1e-9, interval)


def righting_figure(result: Any, interval: float = 0.1, until: float | None = None) -> Figure:
    """Fig. 10 analogue of a :class:`~suwave_analysis.models.righting.RightingResult`.

    Parameters
    ----------
    interval : float  time between snapshots [s]
    until : float, optional  last snapshot time [s] (default: 0.2 s after t_settled, at least 1.2 s)
    result : RightingResult
        The simulation to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    v = result.params
    fig = new_figure(9.0, 6.4)
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.15, 1.0])
    ax = top.subplots()
    times = _snapshot_times(result, interval, until)
    Z = result.states_at(times)
    cmap = colormaps["viridis"]
    for k, (tk, z) in enumerate(zip(times, Z)):
        if not np.all(np.isfinite(z)):
            continue
        c = cmap(k / max(1, len(times) - 1))
        x, y, qW, th = z[0], z[1], z[2], z[2] + z[3]
        wing = np.array([[x, y], [x - v["L_WS"] * math.cos(qW), y - v["L_WS"] * math.sin(qW)]])
        body = np.array([[x + v["L_BM"] * math.cos(th), y + v["L_BM"] * math.sin(th)],
                         [x - v["L_BS"] * math.cos(th), y - v["L_BS"] * math.sin(th)]])
        ax.plot(wing[:, 0], wing[:, 1], color=c, lw=2.2, solid_capstyle="round")
        ax.plot(body[:, 0], body[:, 1], color=c, lw=1.2, ls="-", alpha=0.8)
        ax.plot([x], [y], "o", color=c, ms=3)
        ax.annotate(f"{tk:.2f}", (x, y), xytext=(2, 4), textcoords="offset points", fontsize=6, color=c)
    ax.axhline(0.0, color="tab:blue", lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x [m]", ylabel="y [m] (water at 0)",
           title=f"righting: {result.outcome}; wing (thick) and body every {interval:g} s, labels t [s]")
    a = bottom.subplots()
    t = result.t_s
    a.plot(t, np.degrees(result.qW), label="qW (wing)")
    a.plot(t, np.degrees(result.qB), label="qB (body rel. wing)")
    for tv, name in ((result.t_vertical_s, "t_V"), (result.t_righted_s, "t_U"), (result.latch_time_s, "latch")):
        if math.isfinite(tv):
            a.axvline(tv, color="k", lw=0.7, ls="--")
            a.annotate(f"{name} {tv:.4f} s", (tv, 300), xytext=(3, 0), textcoords="offset points", fontsize=7,
                       rotation=90, va="top")
    a.set(xlabel="t [s]", ylabel="angle [deg]")
    b = a.twinx()
    b.plot(t, result.T, color="tab:red", lw=1.0, label="thrust T")
    b.set_ylabel("T [N]")
    lines = a.get_legend_handles_labels()
    more = b.get_legend_handles_labels()
    a.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="center right")
    return fig


def righting_sweep_figure(sweep: Mapping[str, Any]) -> Figure:
    """Outcome and time to right against the swept parameter, with the acceptable range."""
    name = sweep["param"]
    fig, ax, deg, rng = outcome_sweep(sweep, "t_righted_s", 0.0, OUTCOME_COLOURS, 14)
    if rng:
        ax.axvspan(rng[0], rng[1], color="tab:green", alpha=0.15,
                   label=f"righted [{rng[0]:.4g}, {rng[1]:.4g}] {'deg' if deg else sweep.get('unit', '')}")
    ax.set(xlabel=f"{name} [{'deg' if deg else sweep.get('unit', 'SI')}]", ylabel="t_U, time to right [s] (0: none)",
           title="righting outcome vs " + name)
    ax.legend(fontsize=8)
    return fig
