"""Figures of the comparison: model vs measurement with the failing windows shaded, residuals with the noise band.

Drawn from a :class:`~suwave_analysis.compare.report.ComparisonReport` (its ``series`` and findings); no
physics is recomputed here. Each function returns a :class:`matplotlib.figure.Figure` on an Agg canvas
(no pyplot state); :func:`save_figures` writes them all as PNG.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

from .canvas import new_figure

__all__ = ["overlay_figure", "residual_figure", "save_figures", "pick_channels"]

_SCALE = {"m": (1e3, "mm"), "m/s^2": (1.0, "m/s²"), "N": (1.0, "N")}


def pick_channels(report: Any, trial: str, max_channels: int = 6) -> list[str]:
    """The channels of ``trial`` with the largest error ratio (worst first, before or after effects)."""
    tc = report.trial(trial)
    before = {}
    if getattr(report, "before", None) is not None:
        try:
            before = report.before.trial(trial).channels
        except KeyError:
            before = {}

    def score(m: Any) -> float:
        vals = [r for r in (m.ratio, before[m.channel].ratio if m.channel in before else np.nan) if np.isfinite(r)]
        return max(vals) if vals else -1.0

    ranked = sorted(tc.channels.values(), key=lambda m: -score(m))
    return [m.channel for m in ranked[:max_channels]]


def _shade(ax: Any, findings: Sequence[Any], channel: str) -> None:
    for f in findings:
        if f.significant and f.channel == channel:
            ax.axvspan(f.t_start_s, f.t_end_s, color="tab:red", alpha=0.12 if f.phase == "window" else 0.2, lw=0)


def _phase_lines(ax: Any, phases: Sequence[Any], label: bool) -> None:
    for ph in phases[1:]:
        ax.axvline(ph.t_start_s, color="0.5", lw=0.6, ls=":")
    if label:
        y = ax.get_ylim()[1]
        for ph in phases:
            ax.text(0.5 * (ph.t_start_s + ph.t_end_s), y, ph.name, ha="center", va="bottom", fontsize=7, color="0.3")


def overlay_figure(report: Any, trial: str, channels: Sequence[str] | None = None, max_channels: int = 6) -> Figure:
    """Measured (dots) vs predicted (line) per channel, significant findings shaded, phases marked.

    With effects the base model's prediction is drawn dashed (``before``).
    """
    tc = report.trial(trial)
    chans = list(channels) if channels else pick_channels(report, trial, max_channels)
    series = report.series(trial)
    fig = new_figure(9.0, 1.9 * len(chans) + 0.8)
    axes = np.atleast_1d(fig.subplots(len(chans), 1, sharex=True, squeeze=False)[:, 0])
    for i, (ax, c) in enumerate(zip(axes, chans)):
        df = series[c]
        k, unit = _SCALE.get(tc.channels[c].unit, (1.0, tc.channels[c].unit))
        t = df.index.to_numpy()
        ax.plot(t, df["measured"] * k, ".", ms=2.5, color="k", label="measured")
        ax.plot(t, df["predicted"] * k, "-", lw=1.2, color="tab:blue", label=report.model)
        if "predicted_before" in df:
            ax.plot(t, df["predicted_before"] * k, "--", lw=1.0, color="tab:orange", label=report.before.model)
        _shade(ax, tc.findings, c)
        m = tc.channels[c]
        ax.set_ylabel(f"{c} [{unit}]", fontsize=8)
        ax.set_title(f"rmse {m.rmse * k:.3g} {unit}, fit {m.fit_percent:.1f} %, {m.ratio:.2g}× noise", fontsize=8,
                     loc="right")
        _phase_lines(ax, tc.phases, label=i == 0)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("t [s, file clock]")
    fig.suptitle(f"{trial}: model vs measurement (shaded: error significantly above the noise)", fontsize=10)
    return fig


def residual_figure(report: Any, trial: str, channels: Sequence[str] | None = None, max_channels: int = 6) -> Figure:
    """Residual (predicted − measured) per channel with the ±1σ and ±2σ noise band, findings shaded."""
    tc = report.trial(trial)
    chans = list(channels) if channels else pick_channels(report, trial, max_channels)
    series = report.series(trial)
    fig = new_figure(9.0, 1.6 * len(chans) + 0.8)
    axes = np.atleast_1d(fig.subplots(len(chans), 1, sharex=True, squeeze=False)[:, 0])
    for ax, c in zip(axes, chans):
        df = series[c]
        k, unit = _SCALE.get(tc.channels[c].unit, (1.0, tc.channels[c].unit))
        s = tc.channels[c].noise_floor * k
        t = df.index.to_numpy()
        ax.fill_between(t, -2 * s, 2 * s, color="tab:green", alpha=0.12, lw=0, label="±2σ noise")
        ax.fill_between(t, -s, s, color="tab:green", alpha=0.2, lw=0, label="±1σ noise")
        ax.plot(t, df["residual"] * k, "-", lw=0.8, color="k", label="residual")
        if "predicted_before" in df:
            ax.plot(t, (df["predicted_before"] - df["measured"]) * k, "-", lw=0.6, color="tab:orange", alpha=0.8,
                    label="residual before")
        _shade(ax, tc.findings, c)
        ax.axhline(0.0, color="0.4", lw=0.5)
        ax.set_ylabel(f"{c} [{unit}]", fontsize=8)
        _phase_lines(ax, tc.phases, label=False)
    axes[0].legend(fontsize=7, loc="upper left", ncol=4)
    axes[-1].set_xlabel("t [s, file clock]")
    fig.suptitle(f"{trial}: residuals and the noise band", fontsize=10)
    return fig


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def save_figures(report: Any, out_dir: str | Path, dpi: int = 110) -> list[Path]:
    """Write ``<trial>_overlay.png`` and ``<trial>_residuals.png`` for every trial; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for t in report.trials:
        for kind, fn in (("overlay", overlay_figure), ("residuals", residual_figure)):
            p = out / f"{_safe(t.name)}_{kind}.png"
            fn(report, t.name).savefig(p, dpi=dpi)
            paths.append(p)
    return paths
