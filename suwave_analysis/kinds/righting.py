"""Righting trials: a capsized vehicle righting itself, predicted markers vs motion capture (docs/model.md §8).

The same marker set, capture-frame nuisances (``t_cmd``, ``dZ``, ``X0``, ``Y0``, ``yaw``) and lab-axis
convention as takeoff trials (:mod:`.takeoff`); the model is the righting model from its hanging capsized
equilibrium (solved for the trial's parameters), with the §8.4 throttle pulse. Sidecar keys:
``motor_angle_deg`` (qC), ``t_command_s``, ``throttle_cut_s`` (t_c, from the command) and ``[vehicle]``.
The comparison window is from the command to 1.2 s after it (the turn-over, the landing and the first
floating; the latch follows at ≈1.1 s). Events: the wing passes vertical (t_V) and comes down flat (t_U),
from the measured wing pitch. Phases: ``lift`` (to t_V), ``fall`` (t_V to t_U), ``float`` (after t_U).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..ingest.campaign import Trial
from ..models.righting import RightingModel
from .base import Measurement, Phase, event_error
from .registry import TrialKind
from .takeoff import DATA as MOCAP_DATA, TakeoffMeasurement, marker_tracks

__all__ = ["RightingMeasurement", "first_crossing_down"]

CONFIG_PARAMS = {"motor_angle_deg": ("qC", math.radians), "throttle_cut_s": ("t_c", float)}
QW_VERTICAL = math.pi / 2        #: t_V level (docs/model.md §8.6)
QW_FLAT = math.radians(10.0)     #: t_U level (docs/model.md §8.6)


def first_crossing_down(t: np.ndarray, y: np.ndarray, level: float, after: float = -math.inf) -> float:
    """First time after ``after`` that ``y`` goes from above ``level`` to at or below it (linear), NaN if never."""
    ok = np.isfinite(y) & (t > after)
    tt, yy = t[ok], y[ok]
    idx = np.flatnonzero((yy[1:] <= level) & (yy[:-1] > level)) if yy.size >= 2 else np.empty(0, int)
    if idx.size == 0:
        return float("nan")
    i = int(idx[0])
    w = (yy[i] - level) / (yy[i] - yy[i + 1]) if yy[i] != yy[i + 1] else 1.0
    return float(tt[i] + w * (tt[i + 1] - tt[i]))


class RightingMeasurement(TakeoffMeasurement):
    """One motion-capture righting trial (see the module docstring)."""

    kind = "righting"
    config_params = CONFIG_PARAMS

    def _simulate(self, mvals: dict[str, float], *extra: float) -> dict[str, Any]:
        res = self.model.simulate(mvals, t_end=self._t_end)
        tg = np.asarray(res.t_s, dtype=float)
        qW, qB = np.asarray(res.qW, dtype=float), np.asarray(res.qB, dtype=float)
        return {"t": tg, "markers": marker_tracks(res.x, res.y, qW, qB, self.markers),
                "signals": {n: np.asarray(a, dtype=float) for n, a in res.columns().items()},
                "angles": {"W": qW, "B": qW + qB}, "latch_time_s": float(res.latch_time_s),
                "latch_angle_deg": float(res.latch_angle_deg), "outcome": str(res.outcome),
                "L_I": np.asarray(res.L_I, dtype=float), "t_vertical_s": float(res.t_vertical_s),
                "t_righted_s": float(res.t_righted_s)}

    def measured_wing_pitch(self, nvals: Mapping[str, float]) -> np.ndarray:
        """Measured qW [rad] per frame, unwrapped and continued from the capsized start (≈ 180°)."""
        qW, _ = self.measured_angles(nvals)
        out = np.full(qW.shape, np.nan)
        ok = np.isfinite(qW)
        if ok.any():
            u = np.unwrap(qW[ok])
            u += 2 * math.pi * round((math.pi - u[0]) / (2 * math.pi))  # the first seen pitch is near 180°
            out[ok] = u
        return out

    def events(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[dict[str, Any]]:
        sims = self.simulate(mvals)
        sel = self.in_window
        t = self.t_s[sel] - nvals["t_cmd"]
        qW = self.measured_wing_pitch(nvals)[sel]
        tV = first_crossing_down(t, qW, QW_VERTICAL)
        tU = first_crossing_down(t, qW, QW_FLAT, after=tV) if math.isfinite(tV) else float("nan")
        return [event_error("t_vertical", tV, sims["t_vertical_s"], "s"),
                event_error("t_righted", tU, sims["t_righted_s"], "s")]

    def phases(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[Phase]:
        sims = self.simulate(mvals)
        tc = nvals["t_cmd"]
        w0, w1 = self.window
        tV, tU = sims["t_vertical_s"], sims["t_righted_s"]
        if not math.isfinite(tV):
            return [Phase("lift", w0, w1)]
        a = min(max(tc + tV, w0), w1)
        if not math.isfinite(tU):
            return [Phase("lift", w0, a), Phase("fall", a, w1)]
        b = min(max(tc + tU, a), w1)
        return [Phase("lift", w0, a), Phase("fall", a, b), Phase("float", b, w1)]


def _build(trial: Trial, model: Any, options: Mapping[str, Any]) -> list[Measurement]:
    return [RightingMeasurement(trial, model, trial.name, options)]


KIND = TrialKind("righting", RightingModel, _build, CONFIG_PARAMS, fitted=(), results=(), order=3,
                 data=MOCAP_DATA, colour="tab:olive",
                 doc="a motion-capture righting: a capsized vehicle turning over onto its upright side")
