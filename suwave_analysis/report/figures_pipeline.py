"""Figures of the pipeline report drawn from plain result dicts: a parameter's history across runs.

(The diagnosis ladder is :func:`~suwave_analysis.report.figures_diagnose.ladder_figure`, which also takes
the JSON contract.)

Each function returns a :class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state) or None when
there is nothing to draw.
"""

from __future__ import annotations


import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .canvas import new_figure

__all__ = ["history_figure"]


def history_figure(frame: pd.DataFrame, param: str) -> Figure | None:
    """A parameter's trend across runs: pooled values with their 95 % intervals, per-trial values as dots."""
    if frame.empty:
        return None
    fig = new_figure(7.0, 3.8)
    ax = fig.add_subplot()
    dates = pd.to_datetime(frame["date_utc"], utc=True)
    trial = frame["scope"] == "trial"
    if trial.any():
        ax.plot(dates[trial].dt.tz_localize(None), frame.loc[trial, "value"], "o", ms=3, color="#999999",
                alpha=0.7, label="per trial")
    pooled = ~trial
    for (pipe, camp), grp in frame[pooled].groupby(["pipeline", "campaign"], sort=False):
        d = pd.to_datetime(grp["date_utc"], utc=True).dt.tz_localize(None)
        v = grp["value"].to_numpy(float)
        lo, hi = grp["ci95_lo"].to_numpy(float), grp["ci95_hi"].to_numpy(float)
        err = np.vstack([np.where(np.isfinite(lo), v - lo, 0.0), np.where(np.isfinite(hi), hi - v, 0.0)])
        ax.errorbar(d, v, yerr=err, fmt="-o", ms=4, capsize=3, label=f"{pipe} / {camp}" if camp else pipe)
    ax.set_ylabel(param)
    ax.set_xlabel("run date (UTC)")
    ax.set_title(f"{param} across runs", fontsize=10)
    ax.legend(fontsize=7, loc="best")
    fig.autofmt_xdate()
    return fig
