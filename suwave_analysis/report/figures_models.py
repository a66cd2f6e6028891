"""Figures of the models area, drawn from result objects (no physics is recomputed here).

Each function returns a :class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot state);
save it with ``fig.savefig(path, dpi=120)``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .canvas import new_figure, outcome_sweep

__all__ = ["takeoff_figure", "takeoff_sweep_figure", "impact_figure", "impact_sweep_figure", "thrust_figure"]

_OUTCOME_COLOURS = {"success": "tab:green", "flip": "tab:red", "dive": "tab:blue", "no_latch": "tab:gray"}


def takeoff_figure(result: Any) -> Figure:
    """Angles, pivot path, thrust and lifted water of a :class:`TakeoffResult`."""
    fig = new_figure(9.0, 6.0)
    ax = fig.subplots(2, 2)
    t = result.t_s
    a = ax[0, 0]
    a.plot(t, np.degrees(result.qW), label="qW (wing)")
    a.plot(t, np.degrees(result.thetaB), label="θB (body)")
    if result.latched:
        a.axvline(result.latch_time_s, color="k", lw=0.8, ls="--")
        a.annotate(f"latch {result.latch_angle_deg:.2f}° at {result.latch_time_s:.4f} s",
                   (result.latch_time_s, result.latch_angle_deg), xytext=(5, 5), textcoords="offset points",
                   fontsize=8)
    a.axhspan(40, 60, color="tab:green", alpha=0.1, label="success band")
    a.set(xlabel="t [s]", ylabel="angle [deg]", title=f"outcome: {result.outcome}")
    a.legend(fontsize=8)
    a = ax[0, 1]
    a.plot(result.x, result.y)
    a.axhline(0.0, color="tab:blue", lw=0.8)
    a.set(xlabel="x [m]", ylabel="y [m]", title="pivot Wo path (water at y = 0)")
    a.set_aspect("equal", adjustable="datalim")
    a = ax[1, 0]
    a.plot(t, result.T, label="thrust T [N]")
    a.set(xlabel="t [s]", ylabel="T [N]")
    b = a.twinx()
    b.plot(t, result.m_P, color="tab:orange", label="lifted water m_P [kg]")
    b.set_ylabel("m_P [kg]")
    a.legend(loc="lower right", fontsize=8)
    a = ax[1, 1]
    a.plot(t, result.L_I * 1e3, label="immersed length L_I [mm]")
    a.plot(t, result.signal("y_S_m") * 1e3, label="W_S height y_S [mm]")
    a.set(xlabel="t [s]", ylabel="[mm]")
    a.legend(fontsize=8)
    return fig


def takeoff_sweep_figure(sweep: Mapping[str, Any]) -> Figure:
    """Latch angle and outcome against the swept parameter (the paper's Fig. 8/9)."""
    name = sweep["param"]
    fig, ax, deg, rng = outcome_sweep(sweep, "latch_angle_deg", 180.0, _OUTCOME_COLOURS, 12, line=True)
    ax.axhspan(40, 60, color="tab:green", alpha=0.12)
    if rng:
        ax.axvspan(rng[0], rng[1], color="tab:green", alpha=0.15,
                   label=f"acceptable [{rng[0]:.2f}, {rng[1]:.2f}]{'°' if deg else ''}")
    ax.set(xlabel=f"{name} [{'deg' if deg else 'SI'}]", ylabel="qW at latch [deg] (180 = no latch)",
           title="takeoff outcome vs " + name)
    ax.legend(fontsize=8)
    return fig


def impact_figure(result: Any) -> Figure:
    """Deceleration with points A/B/C and depth of an :class:`ImpactResult` (the paper's Fig. 13)."""
    fig = new_figure(8.0, 4.0)
    ax = fig.subplots(1, 2)
    a = ax[0]
    a.plot(result.t_s, result.a_dec_mps2, label="a_dec")
    a.plot(result.t_s, result.specific_force_mps2, lw=0.8, ls="--", label="accelerometer (a_dec + g)")
    a.plot([result.t_peak_s], [result.peak_decel_mps2], "o", label=f"A {result.peak_decel_mps2:.1f} m/s²")
    if math.isfinite(result.t_C_s):
        a.plot([result.t_C_s], [result.a_C_mps2], "s", label=f"C {result.a_C_mps2:.1f} m/s²")
    if result.plateau_mps2 is not None:
        a.axhline(result.plateau_mps2, color="k", lw=0.6, ls=":", label=f"B plateau {result.plateau_mps2:.1f}")
    a.set(xlabel="t [s]", ylabel="[m/s²]", title=f"impact at {result.v0_mps:g} m/s")
    a.legend(fontsize=8)
    a = ax[1]
    a.plot(result.t_s, result.x_m)
    a.set(xlabel="t [s]", ylabel="depth x [m]", title=f"max depth {result.x_max_m:.3f} m")
    return fig


def impact_sweep_figure(table: pd.DataFrame) -> Figure:
    """Peak, plateau and point-C deceleration and max depth against entry velocity (Fig. 14)."""
    fig = new_figure(8.0, 4.0)
    ax = fig.subplots(1, 2)
    v = table["velocity_mps"]
    ax[0].plot(v, table["peak_decel_mps2"], "o-", label="peak A")
    ax[0].plot(v, table["plateau_mps2"].astype(float), "s-", label="plateau B")
    ax[0].plot(v, table["a_C_mps2"], "^-", label="point C")
    ax[0].set(xlabel="entry velocity [m/s]", ylabel="deceleration [m/s²]")
    ax[0].legend(fontsize=8)
    ax[1].plot(v, table["max_depth_m"], "o-")
    ax[1].set(xlabel="entry velocity [m/s]", ylabel="max depth [m]")
    return fig


def thrust_figure(result: Any) -> Figure:
    """Thrust step of a :class:`ThrustResult`."""
    fig = new_figure(6.0, 3.6)
    ax = fig.subplots()
    ax.plot(result.t_s, result.thrust_N)
    p = result.params
    ax.set(xlabel="t from command [s]", ylabel="thrust [N]",
           title=f"T_ss = {p.get('T_ss', float('nan')):.3g} N, τ = {p.get('tau', float('nan')):.3g} s, "
                 f"t0 = {p.get('t0', float('nan')):.3g} s")
    return fig
