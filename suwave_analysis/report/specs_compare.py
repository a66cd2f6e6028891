"""Figure specs of comparisons and diagnoses: measured vs model, and the story before and after an effect.

* :func:`compare_spec` -- one trial of a :class:`~suwave_analysis.compare.report.ComparisonReport`: the
  worst channels, measured (dots) against the model (line; the base model dashed when effects were
  added), each with its residual on the noise band; significant findings shaded, phases marked.
* :func:`story_specs` -- one spec per trial of a :class:`~suwave_analysis.compare.diagnose.DiagnosisReport`:
  measured, the base model and the model at each ladder rung overlaid, then the residual before
  (base) and after (best rung) on the ±σ noise band. This is the picture of the diagnosis.

No physics is recomputed: the series come from the reports' own predictions at their fitted values.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from .specs import figure_spec, panel, series

__all__ = ["compare_spec", "story_specs", "worst_channels"]

_MEASURED, _BASE, _RUNGS = "#111111", "#888888", ["#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e"]


def worst_channels(ratios: Mapping[str, float], n: int) -> list[str]:
    """The ``n`` channels with the largest error over the noise (NaN last)."""
    return sorted(ratios, key=lambda c: -(ratios[c] if math.isfinite(ratios[c]) else -1.0))[:n]


def _phase_lines(phases: Sequence[tuple[str, float, float]]) -> list[dict[str, Any]]:
    return [{"x": float(t0), "label": name} for name, t0, _ in phases]


def _spans(findings: Sequence[Any], channel: str) -> list[dict[str, Any]]:
    out = []
    for f in findings:
        get = f.get if isinstance(f, Mapping) else lambda k, _f=f: getattr(_f, k, None)
        if get("channel") == channel and get("significant") and get("phase") != "window":
            out.append({"x0": float(get("t_start_s")), "x1": float(get("t_end_s")), "color": "#d62728",
                        "alpha": 0.12})
    return out


def compare_spec(report: Any, trial: str, max_channels: int = 3) -> dict[str, Any]:
    """Measured vs model and residuals of the worst channels of one trial (time in the file's clock)."""
    tc = report.trial(trial)
    before = {}
    if getattr(report, "before", None) is not None:
        try:
            before = report.before.trial(trial).channels
        except KeyError:
            before = {}
    ratio = {c: max(m.ratio if math.isfinite(m.ratio) else -1.0,
                    before[c].ratio if c in before and math.isfinite(before[c].ratio) else -1.0)
             for c, m in tc.channels.items()}
    chans = worst_channels(ratio, max_channels)
    data = report.series(trial)
    phases = [(p.name, p.t_start_s, p.t_end_s) for p in tc.phases]
    panels = []
    for c in chans:
        df, m = data[c], tc.channels[c]
        t = df.index.to_numpy()
        lines = [series("measured", t, df["measured"], "dots", _MEASURED),
                 series(report.model, t, df["predicted"], "line", _RUNGS[0])]
        res = [series("residual", t, df["residual"], "line", _RUNGS[0], 1.0)]
        if "predicted_before" in df:
            lines.append(series(report.before.model, t, df["predicted_before"], "dash", _BASE))
            res.append(series("residual of the base model", t, df["predicted_before"] - df["measured"], "line",
                              _BASE, 1.0))
        fit = "n/a: flat channel" if m.fit_percent < 0 else f"fit {m.fit_percent:.1f} %"
        title = f"{c}: RMSE {m.rmse:.3g} {m.unit} = {m.ratio:.2g}× noise, {fit}"
        panels.append(panel(c, m.unit, lines, title=title, height=200, spans=_spans(tc.findings, c),
                            vlines=_phase_lines(phases)))
        panels.append(panel(f"{c} residual", m.unit, res, height=130, spans=_spans(tc.findings, c),
                            bands=[{"y0": -m.noise_floor, "y1": m.noise_floor, "label": "±σ noise"}]))
    return figure_spec(f"{report.kind}-compare-{trial}", f"{trial}: model vs measurement, worst channels",
                       panels, x_label="time (file clock)",
                       caption="Dots: measured; line: the model; shaded: error significantly above the noise; "
                               "grey band: ±σ noise floor of the channel; dotted lines: phase starts.")


def _trial_phases(findings: Sequence[Mapping[str, Any]], trial: str) -> list[tuple[str, float, float]]:
    seen: dict[str, tuple[str, float, float]] = {}
    for f in findings:
        if f.get("trial") == trial and f.get("phase") not in (None, "window"):
            seen.setdefault(f["phase"], (f["phase"], float(f["t_start_s"]), float(f["t_end_s"])))
    return sorted(seen.values(), key=lambda p: p[1])


def story_specs(diag: Any, kind: str, max_channels: int = 2) -> list[dict[str, Any]]:
    """Per trial: measured, base and every ladder rung overlaid; residual before and after on the noise band.

    Empty when the diagnosis cannot redraw its rungs (no engine attached) or has a single rung.
    """
    steps = diag.ladder.steps
    if len(steps) < 2:
        return []
    preds = [diag.predict(i) for i in range(len(steps))]
    if preds[0] is None:
        return []
    rungs = [(i, s) for i, s in enumerate(steps) if preds[i] is not None]
    best_i = rungs[-1][0]
    sigma = diag.channel_noise_floors()
    out = []
    for trial, chans0 in preds[0].items():
        ratio = {}
        for c, (t, p, y) in chans0.items():
            s = sigma.get(trial, {}).get(c, float("nan"))
            r = np.asarray(p) - np.asarray(y)
            ratio[c] = float(np.sqrt(np.nanmean(r ** 2)) / s) if s and math.isfinite(s) else float("nan")
        phases = _trial_phases(diag.findings, trial)
        panels = []
        for c in worst_channels(ratio, max_channels):
            t, p0, y = chans0[c]
            unit = diag.unit if diag.unit else ""
            lines = [series("measured", t, y, "dots", _MEASURED)]
            for j, (i, step) in enumerate(rungs):
                pi = preds[i][trial][c][1]
                lines.append(series(step.model, t, pi, "dash" if i == 0 else "line",
                                    _BASE if i == 0 else _RUNGS[(j - 1) % len(_RUNGS)], 1.3 if i else 1.5))
            s = sigma.get(trial, {}).get(c, float("nan"))
            pb = preds[best_i][trial][c][1]
            rb = np.sqrt(np.nanmean((np.asarray(pb) - np.asarray(y)) ** 2))
            title = (f"{c}: error {ratio[c]:.2g}× noise with the base model, {rb / s:.2g}× with "
                     f"{steps[best_i].model}" if s and math.isfinite(s) else c)
            base_fails = _spans([f for f in diag.findings if f.get("trial") == trial], c)
            panels.append(panel(c, unit, lines, title=title, height=210, spans=base_fails,
                                vlines=_phase_lines(phases)))
            res = [series("residual, base model", t, np.asarray(p0) - np.asarray(y), "line", _BASE, 1.0),
                   series(f"residual, {steps[best_i].model}", t, np.asarray(pb) - np.asarray(y), "line",
                          _RUNGS[0], 1.2)]
            panels.append(panel(f"{c} residual", unit, res, height=150,
                                bands=[{"y0": -s, "y1": s, "label": "±σ noise"}] if math.isfinite(s) else []))
        out.append(figure_spec(f"{kind}-story-{trial}", f"{trial}: before and after {steps[best_i].model}",
                               panels, x_label="time (file clock)",
                               caption="Dots: measured; dashed grey: the base model; coloured: the model with "
                                       "each ladder rung, at its fitted values; shaded: where the base model fails; lower panels: residual "
                                       "(model − measured) before and after, grey band ±σ noise floor."))
    return out
