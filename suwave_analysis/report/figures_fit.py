"""Figures of the fits (signals-fit area), drawn from fit reports; no fitting or physics is done here:
the model curves come from the reports (``ThrustStepFit.model_N``, ``ImpactFitReport.fitted_deceleration``
and ``fitted_peaks``).

* :func:`thrust_fit_figure` -- the paper's Fig. 4: raw, filtered and fitted thrust of every step,
  with the residuals below.
* :func:`impact_deceleration_figure` -- Fig. 13: measured deceleration of each drop and the global fit.
* :func:`impact_peaks_figure` -- Fig. 14: peak deceleration and maximum depth against entry speed,
  drops and the fitted model.
* :func:`impact_fit_figure` -- Figs. 13 and 14 side by side (what ``suwave fit impact --plot`` writes).

Each function returns a :class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot state).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .canvas import new_figure

__all__ = ["thrust_fit_figure", "impact_deceleration_figure", "impact_peaks_figure", "impact_fit_figure"]


def thrust_fit_figure(report: Any, max_steps: int = 8) -> Figure:
    """Raw (tared), filtered and fitted thrust against time from the command, per step (Fig. 4).

    Parameters
    ----------
    report : ThrustFitReport
    max_steps : int
        At most this many steps are drawn (the first ones).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig = new_figure(8.0, 6.0)
    ax, axr = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    steps = list(report.logs)[:max_steps]
    colours = [f"C{i % 10}" for i in range(len(steps))]
    for st, c in zip(steps, colours):
        label = f"{Path(st.file).name}" + (f" step {st.step}" if st.step else "")
        ax.plot(st.t_s, st.raw_N, color=c, lw=0.4, alpha=0.35)
        ax.plot(st.t_s, st.filtered_N, color=c, lw=1.2, label=f"{label} filtered")
        tt = np.linspace(st.t_s[0], st.t_s[-1], 2000)
        ax.plot(tt, st.model_N(tt), color="k", lw=0.9, ls="--")
        axr.plot(st.t_s, st.raw_N - st.model_N() - st.fit.values.get("offset", 0.0), color=c, lw=0.4)
    if steps:
        v = steps[0].fit.values
        ax.plot([], [], color="k", ls="--", label="fit T_ss(1 − e^{−(t−t0)/τ})")
        ax.set_title(f"Thrust step: T_ss = {v['T_ss']:.3f} N, τ = {v['tau'] * 1e3:.1f} ms, "
                     f"t0 = {v['t0'] * 1e3:.1f} ms" + (" (first step)" if len(steps) > 1 else ""), fontsize=10)
    ax.set_ylabel("thrust [N] (tared)")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    axr.set_xlabel("time from the throttle command [s]")
    axr.set_ylabel("raw − fit [N]")
    axr.grid(alpha=0.3)
    return fig


def _draw_decel(ax: Any, report: Any, max_drops: int = 12) -> None:
    order = sorted(range(len(report.drops)), key=lambda i: report.drops[i].v0_mps)[:max_drops]
    drops = [report.drops[i] for i in order]
    cmap_n = max(len(drops) - 1, 1)
    vals = report.result.values if report.result is not None else None
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    for i, d in enumerate(drops):
        c = cmap(i / cmap_n)
        ax.plot(d.t_s, d.a_dec_mps2, color=c, lw=0.6, alpha=0.7, label=f"{d.v0_mps:.1f} m/s")
        if vals is not None:
            t, a = report.fitted_deceleration(order[i])
            ax.plot(t, a, color=c, lw=1.2, ls="--")
    ax.set_xlabel("time from water entry [s]")
    ax.set_ylabel("deceleration a_dec [m/s²]")
    title = "Fig. 13: measured (solid) and fitted model (dashed, at the fitted entry time)"
    if vals is not None:
        title += f"\nC_B = {vals['C_B']:.3f}, C_V = {vals['C_V']:.1f} kg/m³"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)


def _draw_peaks(ax: Any, report: Any) -> None:
    drops = sorted(report.drops, key=lambda d: d.v0_mps)
    v = np.array([d.v0_mps for d in drops])
    peak = np.array([d.peak_decel_mps2 for d in drops])
    depth = np.array([d.x_max_m for d in drops])
    ax.plot(v, peak, "o", color="C0", label="peak deceleration (drops)")
    ax2 = ax.twinx()
    ax2.plot(v, depth, "s", color="C1", label="maximum depth (drops)")
    if report.result is not None and drops:
        grid = np.linspace(max(0.5, v.min() * 0.9), v.max() * 1.05, 25)
        peaks, xmax = report.fitted_peaks(grid)
        ax.plot(grid, peaks, color="C0", lw=1.0, label="model (fitted)")
        ax2.plot(grid, xmax, color="C1", lw=1.0, ls="--", label="model depth")
    ax.set_xlabel("entry speed [m/s]")
    ax.set_ylabel("peak deceleration [m/s²]", color="C0")
    ax2.set_ylabel("maximum depth [m]", color="C1")
    ax.set_title("Fig. 14: peak deceleration and depth vs entry speed", fontsize=9)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)


def impact_deceleration_figure(report: Any) -> Figure:
    """Fig. 13: deceleration against time from entry for every drop, with the global-fit model."""
    fig = new_figure(7.0, 4.5)
    _draw_decel(fig.subplots(), report)
    return fig


def impact_peaks_figure(report: Any) -> Figure:
    """Fig. 14: peak deceleration and maximum depth against entry speed (drops and fitted model)."""
    fig = new_figure(7.0, 4.5)
    _draw_peaks(fig.subplots(), report)
    return fig


def impact_fit_figure(report: Any) -> Figure:
    """Figs. 13 and 14 side by side."""
    fig = new_figure(13.0, 4.8)
    a, b = fig.subplots(1, 2)
    _draw_decel(a, report)
    _draw_peaks(b, report)
    return fig
