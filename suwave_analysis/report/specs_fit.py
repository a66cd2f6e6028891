"""Figure specs of the fits, as the paper draws them, with our fit on top.

* :func:`thrust_spec` -- Fig. 4: raw (tared), filtered and fitted thrust of every step against time
  from the command, residual below (one figure for all logs of the pooled fit).
* :func:`impact_decel_spec` -- Fig. 13: deceleration of each drop against time from entry, the global
  fit at each drop's fitted entry time.
* :func:`impact_peaks_spec` -- Fig. 14: peak deceleration and maximum depth against entry speed, the
  drops and the fitted model, with the systematic offset of the drops from the model stated.

The model curves are the fit reports' own predictions at the fitted values (``model_N``, ``simulate``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .specs import figure_spec, panel, series

__all__ = ["thrust_spec", "impact_decel_spec", "impact_peaks_spec", "offset_note", "takeoff_range_spec"]

_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"]


def thrust_spec(report: Any, max_steps: int = 8) -> dict[str, Any]:
    """Fig. 4 for every step of a (pooled) :class:`ThrustFitReport`: raw, filtered, fitted; residual."""
    steps = list(report.logs)[:max_steps]
    top, bottom = [], []
    for i, st in enumerate(steps):
        c = _COLOURS[i % len(_COLOURS)]
        label = Path(st.file).stem + (f" step {st.step}" if st.step else "")
        top.append(series(f"{label} raw", st.t_s, st.raw_N, "line", c, 0.6))
        top.append(series(f"{label} filtered", st.t_s, st.filtered_N, "line", c, 1.6))
        tt = np.linspace(st.t_s[0], st.t_s[-1], 1000)
        top.append(series(f"{label} fit", tt, st.model_N(tt), "dash", "#111111", 1.2))
        bottom.append(series(f"{label} raw − fit", st.t_s,
                             st.raw_N - st.model_N() - st.fit.values.get("offset", 0.0), "line", c, 0.8))
    notes = []
    if steps:
        v = steps[0].fit.values
        notes.append(f"First step: T_ss = {v['T_ss']:.3f} N, τ = {v['tau'] * 1e3:.1f} ms, "
                     f"t0 = {v['t0'] * 1e3:.1f} ms (model: T(t) = T_ss (1 − e^(−(t − t0)/τ)) for t > t0).")
    return figure_spec("thrust-fig4", "Fig. 4: thrust steps, raw, filtered and fitted",
                       [panel("thrust (tared)", "N", top, height=300),
                        panel("raw − fit", "N", bottom, height=140)],
                       x_label="time from the throttle command",
                       caption="Thin: raw tared thrust; thick: zero-phase filtered; dashed: the fitted first-order "
                               "step; lower panel: residual of the raw signal.", notes=notes)


def impact_decel_spec(report: Any, max_drops: int = 12) -> dict[str, Any]:
    """Fig. 13: measured deceleration (solid) and the global fit (dashed) of every drop, by entry speed."""
    order = sorted(range(len(report.drops)), key=lambda i: report.drops[i].v0_mps)[:max_drops]
    vals = report.result.values if report.result is not None else None
    lines = []
    for j, i in enumerate(order):
        d, c = report.drops[i], _COLOURS[j % len(_COLOURS)]
        lines.append(series(f"{d.v0_mps:.2f} m/s measured", d.t_s, d.a_dec_mps2, "line", c, 1.0))
        if vals is not None:
            t, a = report.fitted_deceleration(i)
            lines.append(series(f"{d.v0_mps:.2f} m/s model", t, a, "dash", c, 1.4))
    notes = [f"Global fit: C_B = {vals['C_B']:.3f}, C_V = {vals['C_V']:.1f} kg/m³."] if vals else []
    return figure_spec("impact-fig13", "Fig. 13: deceleration of each drop and the global fit",
                       [panel("deceleration a_dec", "m/s^2", lines, height=340)], x_label="time from water entry",
                       caption="Solid: measured; dashed: the model at the global C_B, C_V, at each drop's fitted "
                               "entry time. Click a legend entry to hide it.", notes=notes)


def offset_note(what: str, measured: np.ndarray, model: np.ndarray) -> str | None:
    """One line on how the drops sit against the model: the mean ratio − 1, its spread, systematic or not.

    Systematic: the mean offset is over 2 % and over twice the spread of the drops around it.
    """
    ok = np.isfinite(measured) & np.isfinite(model) & (np.abs(model) > 0)
    if not ok.any():
        return None
    rel = measured[ok] / model[ok] - 1.0
    mean, spread = float(np.mean(rel)), float(np.std(rel))
    side = "above" if mean > 0 else "below"
    head = (f"Measured {what} sit {abs(mean) * 100:.1f} % {side} the model on average (spread ±"
            f"{spread * 100:.1f} % over {int(ok.sum())} drops)")
    if abs(mean) < 0.02 or abs(mean) <= 2.0 * spread:
        return head + ": no systematic offset."
    return (head + ": a systematic offset, not noise. The fit weights the deceleration traces, not this summary; "
            "an offset here points at what the model leaves out (the entry-speed estimate, added mass, an "
            "unmodelled drag term) rather than at the fit.")


def impact_peaks_spec(report: Any) -> dict[str, Any]:
    """Fig. 14: peak deceleration and maximum depth against entry speed, drops (dots) and the model."""
    drops = sorted(report.drops, key=lambda d: d.v0_mps)
    v = np.array([d.v0_mps for d in drops], float)
    peak = np.array([d.peak_decel_mps2 for d in drops], float)
    depth = np.array([d.x_max_m for d in drops], float)
    top = [series("peak deceleration (drops)", v, peak, "dots", "#1f77b4")]
    bottom = [series("maximum depth (drops)", v, depth, "dots", "#d62728")]
    notes = []
    if report.result is not None and drops:
        grid = np.linspace(max(0.5, v.min() * 0.9), v.max() * 1.05, 25)
        g_peak, g_depth = report.fitted_peaks(grid)
        top.append(series("model (fitted)", grid, g_peak, "line", "#1f77b4"))
        bottom.append(series("model (fitted)", grid, g_depth, "line", "#d62728"))
        at_peak, at_depth = report.fitted_peaks(v)
        for what, meas, mod in (("peak decelerations", peak, at_peak), ("maximum depths", depth, at_depth)):
            note = offset_note(what, meas, mod)
            if note:
                notes.append(note)
    return figure_spec("impact-fig14", "Fig. 14: peak deceleration and maximum depth against entry speed",
                       [panel("peak deceleration", "m/s^2", top, height=220),
                        panel("maximum depth", "m", bottom, height=220)],
                       x_label="entry speed", x_unit="m/s",
                       caption="Dots: drops; lines: the model at the global fit.", notes=notes)


def takeoff_range_spec(sweeps: list[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    """Figs. 8-9: latch angle against the cruise angle qC, per model, the success band and the acceptable ranges.

    Parameters
    ----------
    sweeps : list of (label, result)
        ``(model label, models.sweep.acceptable_range(...) result)``, the base model first.

    Returns
    -------
    dict
        The figure spec (:mod:`~suwave_analysis.report.specs`).
    """
    colours = ["#888888", "#1f77b4", "#2ca02c", "#9467bd"]
    lines, spans, notes = [], [], []
    for i, (label, res) in enumerate(sweeps):
        tab = res["table"]
        latch = tab["latch_angle_deg"].to_numpy(float)
        lines.append(series(label, np.radians(tab["qC_deg"].to_numpy(float)), np.radians(latch),
                            "dash" if i == 0 else "line", colours[i % len(colours)]))
        rng = res.get("acceptable_range")
        if rng:
            spans.append({"x0": rng[0], "x1": rng[1], "color": colours[i % len(colours)], "alpha": 0.15})
            lo, hi = res["acceptable_range_deg"]
            notes.append(f"{label}: acceptable qC from {lo:.2f}° to {hi:.2f}° (width {hi - lo:.2f}°).")
        else:
            notes.append(f"{label}: no acceptable qC in the swept range.")
    band = [{"y0": np.radians(40.0), "y1": np.radians(60.0), "label": "success band 40–60°"}]
    return figure_spec("takeoff-fig8-9", "Figs. 8–9: takeoff outcome against the cruise angle qC",
                       [panel("wing angle qW at latch", "rad", lines, height=300, spans=spans, bands=band)],
                       x_label="cruise angle qC", x_unit="rad",
                       caption="Latch angle against qC for the base model (dashed) and the model with the fitted "
                               "effect; grey band: the success band; shaded: each model's acceptable qC range "
                               "(bisected edges). A missing latch is a gap.", notes=notes)
