"""Takeoff trials: predicted marker positions vs motion capture (docs/model.md §2, §6).

The model's markers (the trial's marker set: docs/model.md §6 defaults plus ``[markers.NAME]`` overrides) are
placed in the N frame from the simulated x, y, qW, qB, then seen in the Vicon lab axes:

    X = X0 + cos(yaw) x + sin(yaw) z,   Y = Y0 + sin(yaw) x − cos(yaw) z,   Z = y + water_level + dZ

(yaw = 0: X = x̂N, Y = −ẑN, Z up), at model time ``t − t_cmd`` (the vehicle is still before the
command). Channels are ``"<marker>.x"``, ``".y"``, ``".z"`` [m, lab X, Y, Z]; markers under water are gaps
in the file and stay gaps. From an MCAP recording (``geometry_msgs/PoseStamped`` on the sidecar's
``wing_topic`` and ``body_topic``) the channels are ``wing.x/.y/.z`` and ``body.x/.y/.z`` (the rigid
bodies' origins, taken at the pivot Wo) and ``wing.pitch``, ``body.pitch`` [rad] (qW and θB). The comparison window is from the command to the latch + 0.2 s; the fit also
uses up to 0.2 s of the still vehicle before the command (it pins the frame offsets).

Nuisance parameters: ``t_cmd`` (free unless the sidecar gives ``t_command_s``; otherwise estimated from
the motion onset and a grid search; with ``t_command_stderr_s`` too -- a command time read from a companion
log on an estimated clock -- fitted within ±3 of it), ``dZ`` (water-level offset), ``X0``, ``Y0`` (capture-frame origin),
``yaw`` (capture-frame yaw about the vertical).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..errors import FitError
from ..ingest.campaign import Trial
from ..ingest.sidecar import DEFAULT_MARKERS as DEFAULT_MARKERS_MM  # docs/model.md §6 (body, u, v, z in mm)
from ..data import median_step, sampling_rate
from ..signals.offset import grid_offset
from ..models.takeoff import TakeoffModel
from .base import Measurement, Phase, event_error
from .registry import DataLayout, TrialKind

__all__ = ["TakeoffMeasurement", "marker_set", "marker_tracks", "body_angle", "latch_time", "DEFAULT_MARKERS_MM",
           "YAW_BOUND"]

CONFIG_PARAMS = {"motor_angle_deg": ("qC", math.radians)}  #: sidecar key -> (model parameter, to SI)
AFTER_LATCH_S = 0.2  #: the comparison window ends this long after the latch [s]
LEAD_S = 0.2  #: still frames before the command used by the fit [s]
T_MAX_S = 1.2  #: docs/model.md §2.9 integration end [s from the command]
GRID_S = 1e-3  #: simulation output grid [s]
REST_ANGLE_TOL = math.radians(2.0)  #: the body's angle at rest is fitted within this of its still-frame value [rad]
THRUST_LEVEL_TOL = 0.05  #: a trial's thrust level (battery state) is fitted within ±5 % of T_ss
YAW_BOUND = 0.2  #: the capture frame's yaw about the vertical is fitted within ±0.2 rad of the lab X axis


def marker_set(config_markers: Mapping[str, Any] | None) -> dict[str, tuple[str, float, float, float]]:
    """``name -> (body, u, v, z)`` [m] from a resolved ``markers`` config (defaults when None)."""
    src = dict(DEFAULT_MARKERS_MM)
    if config_markers:
        for name, spec in config_markers.items():
            merged = dict(src.get(name, {}))
            merged.update(dict(spec))
            src[name] = merged
    out = {}
    for name, spec in src.items():
        if "u_mm" in spec:
            u, v, z = spec["u_mm"] * 1e-3, spec.get("v_mm", 0.0) * 1e-3, spec.get("z_mm", 0.0) * 1e-3
        else:
            u, v, z = float(spec["u"]), float(spec.get("v", 0.0)), float(spec.get("z", 0.0))
        out[name] = (str(spec["body"]), float(u), float(v), float(z))
    return out


def body_angle(uv: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Per-frame rotation angle [rad] of a rigid 2-D body from markers at body coordinates ``uv``.

    Parameters
    ----------
    uv : ndarray (k, 2)
        Marker coordinates in the body frame.
    pts : ndarray (n, k, 2)
        Measured positions in the model plane (NaN where unseen).

    Returns
    -------
    ndarray (n,)
        The Procrustes rotation (least squares over the visible markers, origin free); NaN for frames
        with fewer than two visible markers at distinct body positions.
    """
    n, k, _ = pts.shape
    vis = np.all(np.isfinite(pts), axis=2)
    out = np.full(n, np.nan)
    w = vis.astype(float)
    cnt = w.sum(axis=1)
    ok = cnt >= 2
    if not ok.any():
        return out
    P = np.where(vis[..., None], pts, 0.0)
    mu_p = P.sum(axis=1) / np.maximum(cnt, 1)[:, None]
    mu_u = (w @ uv) / np.maximum(cnt, 1)[:, None]
    a = (uv[None, :, :] - mu_u[:, None, :]) * w[..., None]
    b = (P - mu_p[:, None, :]) * w[..., None]
    cross = np.sum(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], axis=1)
    dot = np.sum(a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1], axis=1)
    spread = np.sum(a[..., 0] ** 2 + a[..., 1] ** 2, axis=1)
    ok &= spread > 1e-8
    out[ok] = np.arctan2(cross[ok], dot[ok])
    return out


def marker_tracks(x: np.ndarray, y: np.ndarray, qW: np.ndarray, qB: np.ndarray,
                  markers: Mapping[str, tuple[str, float, float, float]]) -> dict[str, np.ndarray]:
    """N-frame positions (n, 3) [m] of body-fixed markers from the pivot (x, y) and the angles qW, qB.

    A marker at (u, v, z) on body k (angle θ_W = qW, θ_B = qW + qB) is at
    ``(x, y) + u x̂_k + v ŷ_k`` with ``x̂ = (cos θ, sin θ)``, ``ŷ = (−sin θ, cos θ)``, and at ``z`` along ẑN
    (docs/model.md §2.1, §6). Pure numpy: this is the comparison's hot path.
    """
    x, y, qW, qB = (np.asarray(a, dtype=float) for a in (x, y, qW, qB))
    cW, sW = np.cos(qW), np.sin(qW)
    th = qW + qB
    cB, sB = np.cos(th), np.sin(th)
    out = {}
    for name, (body, u, v, z) in markers.items():
        c, s = (cW, sW) if body == "W" else (cB, sB)
        out[name] = np.column_stack([x + u * c - v * s, y + u * s + v * c, np.full(x.shape, z)])
    return out


def _crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    """First time ``y`` goes from above ``level`` to at or below it (linear interpolation), NaN if never."""
    ok = np.isfinite(y)
    tt, yy = t[ok], y[ok]
    if yy.size < 2:
        return float("nan")
    idx = np.flatnonzero((yy[1:] <= level) & (yy[:-1] > level))
    if idx.size == 0:
        return float("nan")
    i = int(idx[0])
    w = (yy[i] - level) / (yy[i] - yy[i + 1]) if yy[i] != yy[i + 1] else 1.0
    return float(tt[i] + w * (tt[i + 1] - tt[i]))


def latch_time(t: np.ndarray, qB: np.ndarray, level: float = math.radians(2.0), span_s: float = 0.04) -> float:
    """Measured latch time: where the hinge angle qB closes to 0 and stays there.

    A hinge is fitted to the frames within ±2 ``span_s`` of the first frame at or below ``level``: for a
    candidate latch time t_l, ``qB = a (t_l − t) + b (t_l − t)²`` before it (closing at a changing rate)
    and ``qB = 0`` after; t_l is the candidate (sub-frame grid within ±1.5 spans) with the least squared
    misfit. NaN when qB never comes down to ``level``.
    """
    ok = np.isfinite(qB)
    tt, qq = t[ok], qB[ok]
    below = np.flatnonzero(qq <= level)
    below = below[below > 0]
    if below.size == 0:
        return float("nan")
    i = int(below[0])
    dt = median_step(tt) if tt.size > 1 else 0.005
    best, best_cost = float("nan"), float("inf")
    win = (tt >= tt[i] - 2.0 * span_s) & (tt <= tt[i] + 2.0 * span_s)  # the same frames for every candidate
    tw, qw = tt[win], qq[win]
    for tl in np.arange(tt[i] - 1.5 * span_s, tt[i] + 1.5 * span_s, dt / 20.0):
        pre, post = tw < tl, tw >= tl
        if pre.sum() < 3 or post.sum() < 2:
            continue
        s_ = tl - tw[pre]
        A = np.column_stack([s_, s_ ** 2])
        coef, *_ = np.linalg.lstsq(A, qw[pre], rcond=None)
        if coef[0] <= 0:  # it must be closing at the latch
            continue
        cost = float(np.sum((A @ coef - qw[pre]) ** 2) + np.sum(qw[post] ** 2))
        if cost < best_cost:
            best, best_cost = float(tl), cost
    return best


class TakeoffMeasurement(Measurement):
    """One motion-capture takeoff (see the module docstring)."""

    kind = "takeoff"
    config_params = CONFIG_PARAMS

    def __init__(self, trial: Trial, model: Any, name: str, options: Mapping[str, Any] | None = None) -> None:
        super().__init__(trial, model, name, "trajectories", options)
        rec = trial.recording
        self.angle_channels: dict[str, str] = {}  # channel -> body ("W" | "B") of measured pitch angles
        if "trajectories" in rec.tables:
            t, meas = self._read_markers(trial, name)
        else:
            t, meas = self._read_poses(trial, name)
        self.water = float(trial.get("water_level_mm", 0.0) or 0.0) * 1e-3
        t = self._rebase(t)
        self._t_all, self._meas_all = t, meas
        after = float(self.options.get("after_latch_s", AFTER_LATCH_S))
        base = self.base_values
        first = self.model.simulate(base, t_end=T_MAX_S)
        tl = float(first.latch_time_s)
        end_rel = min(T_MAX_S, (tl + after) if math.isfinite(tl) else T_MAX_S, float(first.t_s[-1]))
        self._t_end = min(T_MAX_S, end_rel + 0.15)
        # command time
        t_cmd = self._config_time("t_command_s")
        se = trial.get("t_command_stderr_s")  # a command time known within an uncertainty (a companion's clock)
        known = t_cmd is not None and se is None
        half = 0.1
        if t_cmd is not None:  # a flight log's takeoff segment gives it from its throttle step or mode change
            t_cmd = float(t_cmd)
            given = str(dict(getattr(trial, "sources", {}) or {}).get("t_command_s", ""))
            if se is None:
                src = f"log {given[len('segment:'):]}" if given.startswith("segment:") else "sidecar"
            else:
                src = f"{given or 'sidecar'} (fitted within ± 3σ)"
                half = max(3.0 * float(se), 1e-3)
        else:
            t_cmd, src = self._estimate_command(base, end_rel), "estimated"
        X0, Y0, dZ = self._frame_offsets(base, t_cmd, 0.0, end_rel)
        # a second, data-only start (the diagnosis's cold restarts): the command at the motion onset and the
        # frame offsets from the still frames alone; the first is a fit of the whole window against the base
        # model, which a missing effect biases; the bounds cover both
        alt = {"t_cmd": t_cmd}
        if not known and math.isfinite(getattr(self, "_onset_guess", math.nan)):
            alt["t_cmd"] = self._onset_guess
        alt["X0"], alt["Y0"], alt["dZ"] = self._frame_offsets(base, alt["t_cmd"], 0.0, 0.0)
        self.alternative_starts = {k: float(v) for k, v in alt.items() if math.isfinite(v)}

        def add(name: str, value: float, tol: float, unit: str, doc: str, source: str, vary: bool = True) -> None:
            other = self.alternative_starts.get(name, value)
            self._add_nuisance(name, value, min(value, other) - tol, max(value, other) + tol, unit, doc, source, vary)

        add("t_cmd", t_cmd, half, "s", "command time in the file's clock", src, vary=not known)
        add("dZ", dZ, 0.05, "m", "water-level offset (added to water_level_mm)", "still-frame mean")
        add("X0", X0, 0.1, "m", "capture-frame origin, lab X", "still-frame mean")
        add("Y0", Y0, 0.1, "m", "capture-frame origin, lab Y", "still-frame mean")
        self._add_nuisance("yaw", 0.0, -YAW_BOUND, YAW_BOUND, "rad", "capture-frame yaw about the vertical", "zero")
        self.command_known = known
        self.window = (t_cmd, t_cmd + end_rel)
        sel = (t >= t_cmd - LEAD_S) & (t <= self.window[1])
        self.t_s = t[sel]
        if self.t_s.size < 5:
            raise FitError(f"{trial.path}: trial {name!r}: {self.t_s.size} frames in the comparison window; "
                           "expected at least 5", trial=name)
        for m in self.markers:
            for k, a in enumerate("xyz"):
                self._add_channel(f"{m}.{a}", meas[m][sel, k], "m", source=meas[m][:, k])
        for ch, (body, ang) in self._angles_all.items():
            self._add_channel(ch, ang[sel], "rad", source=ang)
        self._fill_sigmas(5e-4)
        fs = sampling_rate(self.t_s)
        self.window_s = max(0.05, 8.0 / fs) if np.isfinite(fs) else 0.05
        # per-trial nuisances as in grey-box identification (nlgreyest's per-experiment initial states):
        # the body's angle at rest (start: the still frames before the command) and the thrust level
        # (battery state: a scale on T_ss)
        dq0 = self._rest_angle(t_cmd)
        self._add_nuisance("dqB0", dq0, dq0 - REST_ANGLE_TOL, dq0 + REST_ANGLE_TOL, "rad",
                           "body angle at rest minus 90 deg (initial state)",
                           "still frames before the command" if dq0 != 0.0 else "zero (no still frames)")
        self._add_nuisance("k_T", 1.0, 1.0 - THRUST_LEVEL_TOL, 1.0 + THRUST_LEVEL_TOL, "1",
                           "thrust level of this trial (scale on T_ss: battery state)", "one")

    def _rest_angle(self, t_cmd: float) -> float:
        """qB - 90 deg at rest: the median over the still frames before the command (0 when there are none)."""
        nv = {k: float(p.value) for k, p in self.nuisance.items()}
        qW, thB = self.measured_angles(nv)
        pre = (self.t_s < t_cmd) & np.isfinite(qW) & np.isfinite(thB)
        if pre.sum() < 3:
            return 0.0
        dq = float(np.median(np.angle(np.exp(1j * (thB[pre] - qW[pre])))) - math.pi / 2)
        return float(np.clip(dq, -REST_ANGLE_TOL, REST_ANGLE_TOL)) if math.isfinite(dq) else 0.0

    # ------------------------------------------------------------------ reading
    def _read_markers(self, trial: Trial, name: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Vicon Nexus trajectories: every marker of the trial's marker set that is in the file."""
        tab = trial.recording.tables["trajectories"]
        subject = str(trial.get("subject", "SUWAVE") or "SUWAVE")
        mset = marker_set(trial.get("markers"))
        self.markers = {m: spec for m, spec in mset.items() if f"{subject}:{m}.x" in tab.columns}
        if not self.markers:
            raise FitError(f"{trial.path}: trial {name!r}: none of the markers {', '.join(mset)} of subject "
                           f"{subject!r} is in the file; expected columns like '{subject}:W1.x'", trial=name)
        self._angles_all: dict[str, tuple[str, np.ndarray]] = {}
        t = np.asarray(tab.t_s, dtype=float)
        return t, {m: np.column_stack([np.asarray(tab.columns[f"{subject}:{m}.{a}"], dtype=float) for a in "xyz"])
                   for m in self.markers}

    def _read_poses(self, trial: Trial, name: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """ROS 2 PoseStamped of the wing and the body (``wing_topic``, ``body_topic``), on the union of their times.

        Each rigid body's origin is taken at the pivot Wo (the hinge), as a motion-capture bridge set up
        for this vehicle publishes it; its pitch is the angle of its x axis in the lab X–Z plane.
        """
        rec = trial.recording
        topics = {"W": trial.get("wing_topic"), "B": trial.get("body_topic")}
        present = {b: tp for b, tp in topics.items() if tp and tp in rec.tables}
        if not present:
            raise FitError(f"{trial.path}: trial {name!r}: no 'trajectories' table and no pose topic "
                           f"(wing_topic={topics['W']!r}, body_topic={topics['B']!r}); expected a Vicon Nexus "
                           f"export or an MCAP with the sidecar's pose topics (found {', '.join(rec.tables) or 'none'})",
                           trial=name)
        t = np.unique(np.concatenate([np.asarray(rec.tables[tp].t_s, dtype=float) for tp in present.values()]))
        meas: dict[str, np.ndarray] = {}
        self.markers = {}
        self._angles_all = {}
        for body, tp in present.items():
            tab = rec.tables[tp]
            idx = np.searchsorted(t, np.asarray(tab.t_s, dtype=float))
            key = "wing" if body == "W" else "body"
            pos = np.full((t.size, 3), np.nan)
            pos[idx] = np.column_stack([np.asarray(tab.columns[f"position.{a}"], dtype=float) for a in "xyz"])
            qx, qy, qz, qw = (np.asarray(tab.columns[f"orientation.{a}"], dtype=float) for a in "xyzw")
            ex_X = 1.0 - 2.0 * (qy ** 2 + qz ** 2)
            ex_Z = 2.0 * (qx * qz - qw * qy)
            pitch = np.full(t.size, np.nan)
            pitch[idx] = np.unwrap(np.arctan2(ex_Z, ex_X))
            self.markers[key] = (body, 0.0, 0.0, 0.0)
            meas[key] = pos
            self._angles_all[f"{key}.pitch"] = (body, pitch)
            self.angle_channels[f"{key}.pitch"] = body
        return t, meas

    # ------------------------------------------------------------------ start values
    def _frame_offsets(self, mvals: Mapping[str, float], t_cmd: float, yaw: float, end_rel: float
                       ) -> tuple[float, float, float]:
        """X0, Y0, dZ as the mean offset of measured minus predicted positions (closed form at fixed t_cmd)."""
        t = self._t_all
        sel = (t >= t_cmd - LEAD_S) & (t <= t_cmd + end_rel)
        sims = self.simulate(mvals)
        tau = t[sel] - t_cmd
        dx, dy, dz = [], [], []
        for m in self.markers:
            p = self._interp(sims, m, tau)
            X, Y, Z = self._to_lab(p, 0.0, 0.0, 0.0, yaw)
            me = self._meas_all[m][sel]
            dx.append(me[:, 0] - X)
            dy.append(me[:, 1] - Y)
            dz.append(me[:, 2] - Z)
        f = lambda arrs: float(np.nanmean(np.concatenate(arrs))) if np.isfinite(np.concatenate(arrs)).any() else 0.0  # noqa: E731
        return f(dx), f(dy), f(dz)

    def _estimate_command(self, mvals: Mapping[str, float], end_rel: float) -> float:
        """Motion onset in the file vs in the model, then a grid search with closed-form frame offsets."""
        t = self._t_all
        sims = self.simulate(mvals)
        # onset: first frame where any marker has moved 10 mm from its first seen position
        onset_file = []
        for m, p in self._meas_all.items():
            ok = np.all(np.isfinite(p), axis=1)
            if ok.sum() < 5:
                continue
            ref = np.nanmedian(p[ok][:5], axis=0)
            moved = np.flatnonzero(ok & (np.linalg.norm(p - ref, axis=1) > 0.01))
            if moved.size:
                onset_file.append(float(t[moved[0]]))
        grid_m = sims["t"]
        onset_model = []
        for m in self.markers:
            q = sims["markers"][m]
            moved = np.flatnonzero(np.linalg.norm(q - q[0], axis=1) > 0.01)
            if moved.size:
                onset_model.append(float(grid_m[moved[0]]))
        if not onset_file or not onset_model:
            raise FitError(f"{self.trial.path}: trial {self.name!r}: cannot find the motion onset to estimate the "
                           "command time; give t_command_s in the sidecar", trial=self.name)
        guess = min(onset_file) - min(onset_model)
        self._onset_guess = float(guess)

        def misfit(tc: float) -> float:
            X0, Y0, dZ = self._frame_offsets(mvals, tc, 0.0, end_rel)
            sel = (t >= tc - LEAD_S) & (t <= tc + end_rel)
            tau = t[sel] - tc
            cost, n = 0.0, 0
            for m in self.markers:
                X, Y, Z = self._to_lab(self._interp(sims, m, tau), X0, Y0, dZ, 0.0)
                r = np.column_stack([X, Y, Z]) - self._meas_all[m][sel]
                ok = np.isfinite(r)
                cost += float(np.sum(r[ok] ** 2))
                n += int(ok.sum())
            return cost / n if n else float("inf")

        fs = sampling_rate(t)
        step = 1.0 / fs if np.isfinite(fs) else 0.005
        return grid_offset(misfit, guess - 0.1, guess + 0.1, step, refine=2)

    # ------------------------------------------------------------------ model
    def _sims(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, Any]:
        """The simulation of this trial: its thrust level (``k_T`` x T_ss) and initial body angle (``dqB0``)."""
        k = float(nvals.get("k_T", 1.0))
        mv = dict(mvals)
        if k != 1.0 and "T_ss" in mv:
            mv["T_ss"] = mv["T_ss"] * k
        return self.simulate(mv, float(nvals.get("dqB0", 0.0)))

    def _simulate(self, mvals: dict[str, float], *extra: float) -> dict[str, Any]:
        grid = np.arange(0.0, self._t_end + 0.5 * GRID_S, GRID_S)
        dq = float(extra[0]) if extra else 0.0
        z0 = None
        if dq != 0.0:  # the body at rest, hanging dq away from docs/model.md §2.7's initial state
            z0 = np.zeros(10)
            z0[3] = math.pi / 2 + dq
        res = self.model.simulate(mvals, t_end=self._t_end, t_eval=grid, z0=z0)
        tg = np.asarray(res.t_s, dtype=float)
        mk = marker_tracks(res.x, res.y, res.qW, res.qB, self.markers)
        sig = {name: np.asarray(arr, dtype=float) for name, arr in res.columns().items()}
        L_I = np.asarray(res.L_I, dtype=float)
        angles = {"W": np.asarray(res.qW, dtype=float), "B": np.asarray(res.qW, dtype=float) + np.asarray(res.qB, dtype=float)}
        return {"t": tg, "markers": mk, "signals": sig, "angles": angles, "latch_time_s": float(res.latch_time_s),
                "latch_angle_deg": float(res.latch_angle_deg), "outcome": str(res.outcome), "L_I": L_I}

    @staticmethod
    def _interp(sims: Mapping[str, Any], marker: str, tau: np.ndarray) -> np.ndarray:
        tg, q = sims["t"], sims["markers"][marker]
        return np.column_stack([np.interp(tau, tg, q[:, k]) for k in range(3)])

    def _to_lab(self, p: np.ndarray, X0: float, Y0: float, dZ: float, yaw: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        return X0 + c * x + s * z, Y0 + s * x - c * z, y + self.water + dZ

    def _to_model(self, XYZ: np.ndarray, nv: Mapping[str, float]) -> np.ndarray:
        c, s = math.cos(nv["yaw"]), math.sin(nv["yaw"])
        dx, dy = XYZ[..., 0] - nv["X0"], XYZ[..., 1] - nv["Y0"]
        return np.stack([c * dx + s * dy, XYZ[..., 2] - self.water - nv["dZ"], s * dx - c * dy], axis=-1)

    def predict(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        sims = self._sims(mvals, nvals)
        tau = self.t_s - nvals["t_cmd"]
        out = {}
        for m in self.markers:
            X, Y, Z = self._to_lab(self._interp(sims, m, tau), nvals["X0"], nvals["Y0"], nvals["dZ"], nvals["yaw"])
            out[f"{m}.x"], out[f"{m}.y"], out[f"{m}.z"] = X, Y, Z
        for ch, body in self.angle_channels.items():
            out[ch] = np.interp(tau, sims["t"], sims["angles"][body])
        return out

    def signals(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        sims = self._sims(mvals, nvals)
        tau = self.t_s - nvals["t_cmd"]
        out: dict[str, np.ndarray] = {"t_from_command_s": tau}
        for name, arr in sims["signals"].items():
            if arr.shape[:1] == sims["t"].shape:
                out[name] = np.interp(tau, sims["t"], arr)
        return out

    # ------------------------------------------------------------------ events and phases
    def measured_angles(self, nvals: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Measured wing pitch qW and body pitch θB [rad] per frame of :attr:`t_s` from the markers."""
        if self.angle_channels:  # pose topics carry the angles
            by_body = {b: self.channels[ch].y for ch, b in self.angle_channels.items()}
            nan = np.full(self.t_s.size, np.nan)
            return by_body.get("W", nan), by_body.get("B", nan)
        angles = {}
        for body in ("W", "B"):
            names = [m for m, spec in self.markers.items() if spec[0] == body]
            if len(names) < 2:
                angles[body] = np.full(self.t_s.size, np.nan)
                continue
            uv = np.array([[self.markers[m][1], self.markers[m][2]] for m in names])
            pts = np.stack([self._to_model(np.column_stack([self.channels[f"{m}.{a}"].y for a in "xyz"]), nvals)
                            for m in names], axis=1)[..., :2]
            angles[body] = body_angle(uv, pts)
        return angles["W"], angles["B"]

    def events(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[dict[str, Any]]:
        sims = self._sims(mvals, nvals)
        qW, thB = self.measured_angles(nvals)
        qB = np.angle(np.exp(1j * (thB - qW)))
        sel = self.in_window
        t = self.t_s[sel] - nvals["t_cmd"]
        tl_m = latch_time(t, qB[sel])
        ang_m = float(np.degrees(np.interp(tl_m, t[np.isfinite(qW[sel])], qW[sel][np.isfinite(qW[sel])]))) \
            if np.isfinite(tl_m) and np.isfinite(qW[sel]).sum() >= 2 else float("nan")
        return [event_error("latch_time", tl_m, sims["latch_time_s"], "s"),
                event_error("latch_angle", ang_m, sims["latch_angle_deg"], "deg")]

    def phases(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[Phase]:
        sims = self._sims(mvals, nvals)
        tc = nvals["t_cmd"]
        w0, w1 = self.window
        clip = lambda s: min(max(tc + s, w0), w1)  # noqa: E731
        tl = sims["latch_time_s"]
        out_idx = np.flatnonzero(sims["L_I"] <= 0.0)
        t_em = float(sims["t"][out_idx[0]]) if out_idx.size else float("inf")
        if not math.isfinite(tl):
            e = clip(t_em) if math.isfinite(t_em) else w1
            return [Phase("emergence", w0, e), Phase("pre-latch", e, w1)]
        a = clip(min(t_em, tl - 0.02))
        return [Phase("emergence", w0, a), Phase("pre-latch", a, clip(tl - 0.02)),
                Phase("latch", clip(tl - 0.02), clip(tl + 0.05)), Phase("post-latch", clip(tl + 0.05), w1)]


def _build(trial: Trial, model: Any, options: Mapping[str, Any]) -> list[Measurement]:
    return [TakeoffMeasurement(trial, model, trial.name, options)]


def _required(tab: Any, cols: Mapping[str, Any]) -> list[str]:
    """The marker table's first three coordinates (occluded samples are gaps, allowed)."""
    if tab.name != "trajectories":
        return []
    return [c for c in cols if c.rsplit(".", 1)[-1] in "xyz"][:3] or ["<markers>.x"]


#: the marker tables (``trajectories``, ``objects``); marker tracks, so occlusions are gaps by design
DATA = DataLayout(lambda rec: [rec.tables[n] for n in ("trajectories", "objects") if n in rec.tables] or list(rec),
                  _required, gaps_by_design=True)

KIND = TrialKind("takeoff", TakeoffModel, _build, CONFIG_PARAMS, fitted=(), results=(), order=2, data=DATA,
                 sweep=("qC", math.radians(-12.0), 0.0), colour="tab:green",
                 doc="a motion-capture takeoff: wing, body and arm markers from rest to after the latch")
