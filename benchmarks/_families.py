"""Random families of hidden effects for the generalization benchmark (issue 13, item 5).

The effects here are written as a user would write them (``Effect`` subclasses with ``forces`` or
``measure`` hooks), NOT taken from the catalogue or from ``synth``; each family draws its shape
(exponents, signs, orders, frequencies, damping) at random, and its strength so that the effect
changes the measured channel by ``U(2, 10)`` times the sensor noise (rms over every trial of the
campaign). A family lists the catalogue names that describe its law exactly or observationally
(e.g. a third rotor pole: ``second_order``); when it lists none, only a discovered term can explain
it.

Trial-to-trial variation (every campaign, clean ones too): takeoff ±0.5° initial body angle (at
rest) and ±1 % thrust per trial; impact ±1 % drop speed (the sidecar gives the nominal speed);
thrust ±1 % thrust per log and a command time that differs per log (never written to a sidecar).
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from suwave_analysis.ingest.sidecar import DEFAULT_MARKERS
from suwave_analysis.models.effects import Effect
from suwave_analysis.models.effects.filters import lowpass1, resonator2
from suwave_analysis.models.params import Parameter
from suwave_analysis.synth import campaign as synth_campaign
from suwave_analysis.synth import writers
from suwave_analysis.synth.sensors import Noise

#: sensor noise of the realistic preset, per kind, in the measured channel's SI unit
NOISE = Noise.preset("realistic")
SIGMA = {"takeoff": NOISE.mocap_m, "impact": NOISE.accel_g * 9.80665, "thrust": NOISE.thrust_N}
N_TRIALS = {"takeoff": 3, "impact": 5, "thrust": 4}


# ======================================================================= user-style effects
class UserHingeTorque(Effect):
    """Hinge torque Q = -c sgn(qB - 90°)^i |qB - 90°|^a * qB_dot^j |qB_dot|^k (until the latch)."""

    name = "user_hinge"
    kinds = ("takeoff",)
    PARAMS = (Parameter("c", 0.0, "1", -1e3, 1e3), Parameter("a", 0.0, "1", 0.0, 3.0, vary=False),
              Parameter("i", 0.0, "1", 0.0, 1.0, vary=False), Parameter("j", 1.0, "1", 0.0, 1.0, vary=False),
              Parameter("k", 0.0, "1", 0.0, 3.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        Q = np.zeros(5)
        if state.latched:
            return Q
        d, w = state.q[3] - math.pi / 2, state.qd[3]
        ang = (math.copysign(1.0, d) if p["i"] else 1.0) * abs(d) ** p["a"]
        rate = (math.copysign(1.0, w) if p["j"] else 1.0) * abs(w) ** p["k"]
        Q[3] = -p["c"] * ang * rate
        return Q


class UserHeaveForce(Effect):
    """Heave force F_y = -c L_I^a * y_dot^b |y_dot|^k (immersed length L_I, climb rate y_dot)."""

    name = "user_heave"
    kinds = ("takeoff",)
    PARAMS = (Parameter("c", 0.0, "1", -1e4, 1e4), Parameter("a", 1.0, "1", 0.0, 3.0, vary=False),
              Parameter("b", 1.0, "1", 0.0, 1.0, vary=False), Parameter("k", 0.0, "1", 0.0, 3.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        Q = np.zeros(5)
        v = state.qd[1]
        Q[1] = -p["c"] * max(state.L_I, 0.0) ** p["a"] * (v if p["b"] else 1.0) * abs(v) ** p["k"]
        return Q


def _thrust_line(state: Any, dT: float) -> np.ndarray:
    xb, _ = state.unit("B")
    ang = state.thetaB + state.params["qC"]
    return state.point_force(dT * np.array([math.cos(ang), math.sin(ang)]), state.params["L_BM"] * xb, "B")


class UserThrustTime(Effect):
    """Time-varying takeoff thrust along the thrust line: dT = eps T g(t), g a ramp, a build-up or a wave."""

    name = "user_thrust_t"
    kinds = ("takeoff",)
    PARAMS = (Parameter("eps", 0.0, "1", -1.0, 1.0), Parameter("shape", 0.0, "1", 0.0, 2.0, vary=False),
              Parameter("tc", 0.3, "s", 0.01, 5.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        t, tc = max(state.t, 0.0), p["tc"]
        g = (t / tc, 1.0 - math.exp(-t / tc), math.sin(2 * math.pi * t / tc))[int(p["shape"])]
        return _thrust_line(state, p["eps"] * state.T * g)


class UserRotorTakeoff(Effect):
    """Takeoff rotor of higher order: the first-order thrust passed through n - 1 extra lags (along the thrust line)."""

    name = "user_rotor_tk"
    kinds = ("takeoff",)
    PARAMS = (Parameter("tau2", 0.0, "s", 0.0, 1.0), Parameter("tau3", 0.0, "s", 0.0, 1.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> Any:
        v = state.params
        s = state.t - v["t0"]
        if s <= 0.0:
            return np.zeros(5)
        want = v["T_ss"] * _lag_step(np.array([s]), [v["tau"], p["tau2"], p["tau3"]])[0]
        return _thrust_line(state, want - state.T)


def _lag_step(s: np.ndarray, taus: list[float]) -> np.ndarray:
    """Unit step response of prod 1/(tau_i s + 1) (taus distinct; zeros ignored)."""
    taus = [float(t) for t in taus if t > 1e-6]
    for i in range(len(taus)):  # keep them distinct
        for j in range(i):
            if abs(taus[i] - taus[j]) < 1e-4 * taus[j]:
                taus[i] *= 1.001
    sp = np.maximum(s, 0.0)
    out = np.ones_like(sp)
    for i, ti in enumerate(taus):
        w = ti ** (len(taus) - 1) / math.prod(ti - tj for j, tj in enumerate(taus) if j != i)
        out -= w * np.exp(-sp / ti)
    return np.where(s >= 0, out, 0.0)


class UserWetForce(Effect):
    """Impact force F = -c m x^a v^b |v|^k while wet (random exponents and sign)."""

    name = "user_wet"
    kinds = ("impact",)
    PARAMS = (Parameter("c", 0.0, "1", -1e6, 1e6), Parameter("a", 1.0, "1", 0.0, 3.0, vary=False),
              Parameter("b", 1.0, "1", 0.0, 1.0, vary=False), Parameter("k", 0.0, "1", 0.0, 3.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> float:
        if state.x <= 0.0:
            return 0.0
        v = state.v
        return -p["c"] * state.params["m"] * state.x ** p["a"] * (v if p["b"] else 1.0) * abs(v) ** p["k"]


class UserRotor(Effect):
    """Thrust-stand rotor of random order (1 + up to two extra lags) or shape T_ss(1 - exp(-(s/tau)^p))."""

    name = "user_rotor"
    kinds = ("thrust",)
    PARAMS = (Parameter("tau2", 0.0, "s", 0.0, 1.0), Parameter("tau3", 0.0, "s", 0.0, 1.0, vary=False),
              Parameter("p", 1.0, "1", 0.2, 5.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        v = state.params
        s = np.asarray(state.t, float) - v["t0"]
        T = np.asarray(state.thrust, float)
        if p["p"] != 1.0:
            shape = 1.0 - np.exp(-(np.maximum(s, 0.0) / v["tau"]) ** p["p"])
        else:
            shape = _lag_step(s, [v["tau"], p["tau2"], p["tau3"]])
        return np.where(s >= 0, v["T_ss"] * shape, 0.0) - T


class UserThrustVarying(Effect):
    """Time-varying stand thrust T (1 + eps g(s)): a power-law sag s^q, a build-up 1 - e^(-s/tc), or a slow wave."""

    name = "user_thrust_var"
    kinds = ("thrust",)
    PARAMS = (Parameter("eps", 0.0, "1", -1.0, 1.0), Parameter("shape", 0.0, "1", 0.0, 2.0, vary=False),
              Parameter("tc", 0.5, "s", 0.01, 10.0, vary=False), Parameter("q", 1.0, "1", 0.2, 3.0, vary=False))

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        s = np.maximum(np.asarray(state.t, float) - state.params["t0"], 0.0)
        tc = p["tc"]
        g = ((s / tc) ** p["q"], -np.expm1(-s / tc), np.sin(2 * np.pi * s / tc))[int(p["shape"])]
        return np.asarray(state.thrust, float) * p["eps"] * g


class UserSensor(Effect):
    """SENSOR on the measured channel: gain, drift, n-th order low-pass or a resonance (f_n, zeta)."""

    name = "user_sensor"
    sensor = True
    kinds = ("impact", "thrust")
    PARAMS = (Parameter("mode", 0.0, "1", 0.0, 3.0, vary=False), Parameter("x", 0.0, "1", -1e3, 1e3),
              Parameter("order", 1.0, "1", 1.0, 3.0, vary=False), Parameter("f_n", 20.0, "Hz", 1.0, 200.0, vary=False),
              Parameter("zeta", 0.05, "1", 0.0, 1.0, vary=False))
    channel = "thrust_N"

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        ch = "thrust_N" if hasattr(result, "thrust_N") else "specific_force_mps2"
        t = np.asarray(result.t_s, float)
        y = np.asarray(getattr(result, ch), float)
        mode = int(p["mode"])
        if mode == 0:                       # gain
            out = y * (1.0 + p["x"])
        elif mode == 1:                     # drift from the start of the record
            out = y + p["x"] * (t - t[0])
        elif mode == 2:                     # n-th order low-pass, time constant x
            out = y
            for _ in range(int(p["order"])):
                out = lowpass1(t, out, abs(p["x"]))
        else:                               # resonance excited by the signal, strength x
            out = y + p["x"] * (resonator2(t, y, p["f_n"], p["zeta"]) - y)
        return result.replace(**{ch: out})


# ======================================================================= families
@dataclass
class Drawn:
    """One drawn hidden effect: the effect class, its values, the catalogue names that describe it."""

    family: str
    kind: str
    cls: type[Effect] | None
    values: dict[str, float]
    names: tuple[str, ...]
    strength: str = ""           #: the parameter scaled to the target rms
    ratio: float = 0.0           #: target rms change / sensor noise
    info: dict[str, Any] = field(default_factory=dict)

    def effect(self, scale: float = 1.0) -> Effect | None:
        if self.cls is None:
            return None
        v = dict(self.values)
        if self.strength:
            v[self.strength] = v[self.strength] * scale
        return self.cls(**v)


def _sign(rng: np.random.Generator) -> float:
    return float(rng.choice([-1.0, 1.0]))


def draw(kind: str, rng: np.random.Generator) -> Drawn:
    """A random family instance of ``kind`` (unit strength; :func:`calibrate` scales it)."""
    if kind == "takeoff":
        fam = str(rng.choice(["hinge", "heave", "thrust_time", "rotor"]))
        if fam == "hinge":
            form = str(rng.choice(["rate", "angle", "both"]))
            a = float(rng.uniform(0.5, 2.0)) if form != "rate" else 0.0
            k = float(rng.uniform(0.0, 2.0)) if form != "angle" else 0.0
            vals = {"c": 1e-4, "a": a, "i": 1.0 if form != "rate" else 0.0, "j": 0.0 if form == "angle" else 1.0, "k": k}
            # rate power ~0 is a viscous hinge, angle power ~1 a spring; other laws are named nowhere
            names = ("hinge_viscous",) if form == "rate" and k < 0.3 else \
                ("hinge_spring",) if form == "angle" and abs(a - 1) < 0.3 else ()
            return Drawn(fam, kind, UserHingeTorque, vals, names, "c", info={"form": form})
        if fam == "heave":
            vals = {"c": 1.0 * _sign(rng), "a": float(rng.uniform(0.0, 2.5)), "b": float(rng.integers(0, 2)),
                    "k": float(rng.uniform(0.0, 2.0))}
            return Drawn(fam, kind, UserHeaveForce, vals, (), "c")
        if fam == "thrust_time":
            vals = {"eps": 0.05 * _sign(rng), "shape": float(rng.integers(0, 3)), "tc": float(rng.uniform(0.15, 1.0))}
            return Drawn(fam, kind, UserThrustTime, vals, (), "eps")
        vals = {"tau2": 0.02, "tau3": float(rng.choice([0.0, 1.0])) * 0.015}
        return Drawn(fam, kind, UserRotorTakeoff, vals, (), "tau2", info={"order": 3 if vals["tau3"] else 2})
    if kind == "impact":
        fam = str(rng.choice(["force_law", "resonance", "lowpass", "drift", "gain"]))
        if fam == "force_law":
            vals = {"c": 1.0 * _sign(rng), "a": float(rng.uniform(0.0, 2.5)), "b": float(rng.integers(0, 2)),
                    "k": float(rng.uniform(0.0, 2.0))}
            return Drawn(fam, kind, UserWetForce, vals, (), "c")
        return _sensor(fam, kind, rng, {"resonance": ("mount_resonance",), "lowpass": ("accel_lowpass",),
                                        "drift": ("bias_drift",), "gain": ("entry_angle",)})
    fam = str(rng.choice(["rotor_order", "rotor_shape", "varying", "resonance", "lowpass", "drift"]))
    if fam == "rotor_order":
        order = int(rng.integers(2, 4))
        vals = {"tau2": 0.03, "tau3": 0.02 if order == 3 else 0.0, "p": 1.0}
        # a second pole and a load-cell lag give the same step response (docs/diagnose.md)
        return Drawn(fam, kind, UserRotor, vals, ("second_order", "loadcell_lowpass"), "tau2", info={"order": order})
    if fam == "rotor_shape":
        p = float(rng.choice([rng.uniform(0.6, 0.85), rng.uniform(1.2, 2.0)]))
        return Drawn(fam, kind, UserRotor, {"tau2": 0.0, "tau3": 0.0, "p": p}, (), "", info={"p": p})
    if fam == "varying":
        shape = int(rng.integers(0, 3))
        vals = {"eps": 0.02 * _sign(rng), "shape": float(shape), "tc": float(rng.uniform(0.3, 3.0)),
                "q": float(rng.uniform(0.5, 2.0))}
        names = ("battery_sag",) if shape == 0 else ("prop_wash",) if shape == 1 else ()
        return Drawn(fam, kind, UserThrustVarying, vals, names, "eps", info={"shape": shape})
    return _sensor(fam, kind, rng, {"resonance": ("loadcell_resonance",), "lowpass": ("loadcell_lowpass",
                                                                                      "second_order"),
                                    "drift": ()})


def _sensor(fam: str, kind: str, rng: np.random.Generator, names: Mapping[str, tuple[str, ...]]) -> Drawn:
    if fam == "resonance":
        vals = {"mode": 3.0, "x": 0.1, "f_n": float(rng.uniform(5.0, 80.0)), "zeta": float(rng.uniform(0.02, 0.3))}
        return Drawn(fam, kind, UserSensor, vals, names[fam], "x", info={"f_n": vals["f_n"], "zeta": vals["zeta"]})
    if fam == "lowpass":
        order = int(rng.integers(1, 3))
        vals = {"mode": 2.0, "x": 0.002, "order": float(order)}
        nm = names[fam] if order == 1 else ()
        return Drawn(fam, kind, UserSensor, vals, nm, "x", info={"order": order})
    if fam == "drift":
        return Drawn(fam, kind, UserSensor, {"mode": 1.0, "x": 0.1 * _sign(rng)}, names[fam], "x")
    vals = {"mode": 0.0, "x": -0.01}  # a gain below one (a tilted sensor, a miscalibration)
    return Drawn(fam, kind, UserSensor, vals, names[fam], "x")


# ======================================================================= calibration of the strength
def _windows(kind: str, speeds: list[float]) -> list[float]:
    """End of the comparison window of the clean model (docs/compare.md): takeoff the latch + 0.2 s,
    impact point C + 30 ms per speed, thrust 2 s after the command."""
    from suwave_analysis.kinds.registry import make_model as resolve_model

    base = resolve_model(kind)
    if kind == "takeoff":
        tl = float(base.simulate(None, t_end=1.2).latch_time_s)
        return [min(1.2, tl + 0.2) if math.isfinite(tl) else 1.2]
    if kind == "impact":
        return [float(base.simulate(None, v0).t_C_s) + 0.03 for v0 in speeds]
    return [2.05]


def _signal(kind: str, model: Any, overrides: Mapping[str, float], speeds: list[float],
            ends: list[float]) -> np.ndarray:
    """The measured channel of ``model`` without sensor noise over the clean model's comparison windows
    (``ends``): what the strength is scaled against."""
    if kind == "thrust":
        t = np.arange(0.0, ends[0], 1e-3)
        return np.asarray(model.simulate(dict(overrides), t).thrust_N, float)
    if kind == "impact":
        out = []
        for v0, end in zip(speeds, ends):
            res = model.simulate(dict(overrides), v0, t_end=end, t_eval=np.arange(0.0, end, 1 / 512))
            out.append(np.nan_to_num(np.asarray(res.specific_force_mps2, float)))
        return np.concatenate(out)
    t = np.arange(0.0, ends[0], 1 / 200)
    res = model.simulate(dict(overrides), t_end=ends[0], t_eval=t)
    pos = synth_campaign.marker_positions_of(res, DEFAULT_MARKERS, np.asarray(res.t_s, float))
    out = np.full((len(pos), t.size, 3), np.nan)  # a run that stops early leaves NaN
    for j, p in enumerate(pos.values()):
        out[j, : min(t.size, len(p))] = p[: t.size]
    return out.ravel()


def calibrate(d: Drawn, rng: np.random.Generator, speeds: list[float]) -> Drawn:
    """Scale the strength so that the effect changes the noise-free channel by U(2, 10) x the sensor noise
    (rms over the clean model's comparison windows, where the diagnosis looks)."""
    from suwave_analysis.kinds.registry import make_model as resolve_model

    d.ratio = float(rng.uniform(2.0, 10.0))
    target = d.ratio * SIGMA[d.kind]
    base = resolve_model(d.kind)
    ends = _windows(d.kind, speeds)
    y0 = _signal(d.kind, base, {}, speeds, ends)

    def rms(scale: float) -> float:
        try:
            y = _signal(d.kind, base + d.effect(scale), {}, speeds, ends)
        except Exception:  # noqa: BLE001 - a strength that breaks the simulation is too strong
            return math.inf
        r = y - y0
        ok = np.isfinite(r)
        return float(np.sqrt(np.mean(r[ok] ** 2))) if ok.any() else math.inf

    if not d.strength:  # a shape family: its strength is the shape itself (reported, not scaled)
        d.info["rms_over_noise"] = rms(1.0) / SIGMA[d.kind]
        return d
    s, prev = 1.0, None
    for _ in range(8):  # secant in log-log (rms ~ scale^p), starting from the linear guess
        r = rms(s)
        if not math.isfinite(r) or r == 0.0:
            s, prev = s * 0.1, None
            continue
        if abs(r / target - 1.0) < 0.05:
            break
        p = 1.0
        if prev is not None and prev[0] != s and prev[1] > 0:
            p = math.log(r / prev[1]) / math.log(s / prev[0]) if prev[1] != r else 1.0
            p = min(max(p, 0.3), 3.0)
        prev = (s, r)
        s *= (target / r) ** (1.0 / p)
    d.values[d.strength] = d.values[d.strength] * s
    d.info["rms_over_noise"] = rms(1.0) / SIGMA[d.kind]
    return d


# ======================================================================= writing a campaign
class _TrialModel:
    """A model seen by one trial: its own thrust level and (takeoff) initial body angle."""

    def __init__(self, model: Any, overrides: Mapping[str, float], z0: Any = None) -> None:
        self._m, self._o, self._z0 = model, dict(overrides), z0

    def simulate(self, params: Any = None, *args: Any, **kw: Any) -> Any:
        if self._z0 is not None:
            kw["z0"] = self._z0
        return self._m.simulate({**dict(params or {}), **self._o}, *args, **kw)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._m, name)


def write_campaign(out: Path, kind: str, drawn: Drawn | None, seed: int, tilt_deg: float = 0.0) -> dict[str, Any]:
    """Write one campaign of ``kind`` (real formats, realistic noise, trial-to-trial variation).

    ``tilt_deg``: each drop enters with its sensing axis tilted by U(0, tilt_deg) from the vertical (the
    entry attitude, docs/model.md §6), in a random direction (drawn from a generator of its own, so the
    other draws do not change).
    """
    from suwave_analysis.kinds.registry import make_model as resolve_model

    rng = np.random.default_rng([seed, 77])
    if out.exists():
        shutil.rmtree(out)
    n = N_TRIALS[kind]
    model = resolve_model(kind)
    eff = drawn.effect() if drawn is not None else None
    if eff is not None:
        model = model + eff
    hidden = synth_campaign.effect_truth(eff, kind) if eff is not None else None
    var: dict[str, Any] = {"write_t_command": False}
    truth = []
    speeds = list(np.clip(np.linspace(2.5, 9.0, n) + rng.uniform(-0.3, 0.3, n), 2.0, 10.0))
    v_true = [v * (1 + rng.uniform(-0.01, 0.01)) for v in speeds]  # ±1 % drop speed
    trng = np.random.default_rng([seed, 78])  # entry attitude: tilt and its direction per drop [deg]
    tilts = [(float(a), float(b)) for a, b in zip(trng.uniform(0.0, tilt_deg, n), trng.uniform(0.0, 360.0, n))]
    if kind == "takeoff":
        var["takeoff_format"] = str(rng.choice(["vicon", "mcap"]))
    for i in range(n):
        ov = {"T_ss": float(model.params()["T_ss"].value) * (1 + rng.uniform(-0.01, 0.01))} if kind != "impact" else {}
        z0 = None
        if kind == "takeoff":
            dq = math.radians(float(rng.uniform(-0.5, 0.5)))
            z0 = np.array([0.0, 0.0, 0.0, math.pi / 2 + dq, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            ov["_dqB"] = dq
        tm = _TrialModel(model, {k: v for k, v in ov.items() if not k.startswith("_")}, z0)
        s = int(np.random.SeedSequence([seed, i]).generate_state(1)[0])
        r = np.random.default_rng(s)
        if kind == "thrust":
            var = dict(var, t_command_s=float(rng.uniform(0.3, 1.0)), thrust_format="rcbenchmark" if i % 4 == 3 else "plain")
            tt = synth_campaign._thrust_trial(out / kind, i, n, tm, hidden, r, s, NOISE, var, seed)
        elif kind == "impact":
            ov["_tilt_deg"] = tilts[i][0]
            tt = synth_campaign._impact_trial(out / kind, i, n, tm, hidden, r, s, NOISE,
                                              dict(var, velocities=v_true, tilts_deg=tilts), seed)
            _set_sidecar(tt.sidecar, "impact_velocity_mps", round(speeds[i], 2))  # the nominal speed
        else:
            tt = synth_campaign._takeoff_trial(out / kind, i, n, tm, hidden, r, s, NOISE, var, seed)
        truth.append({**{k: v for k, v in ov.items()}, "file": tt.path.name})
    camp = {"name": out.name, "description": f"generalization benchmark campaign (seed {seed})"}
    if kind == "takeoff":
        camp.update(subject="SUWAVE", water_level_mm=0.0)
    writers.write_campaign_toml(out, camp)
    return {"trials": truth, "speeds": speeds if kind == "impact" else None}


def _set_sidecar(path: Path, key: str, value: float) -> None:
    lines = path.read_text(encoding="utf-8").splitlines()
    out = [f"{key} = {value}" if ln.split("=")[0].strip() == key else ln for ln in lines]
    path.write_text("\n".join(out) + "\n", encoding="utf-8")


def family_sampler(kind: str, seed: int) -> tuple[Drawn, list[float]]:
    """The hidden effect of campaign ``seed`` (drawn and calibrated) and the nominal impact speeds."""
    rng = np.random.default_rng([seed, 13])
    d = draw(kind, rng)
    srng = np.random.default_rng([seed, 77])
    n = N_TRIALS[kind]
    speeds = list(np.clip(np.linspace(2.5, 9.0, n) + srng.uniform(-0.3, 0.3, n), 2.0, 10.0))
    return calibrate(d, rng, speeds), speeds


FAMILIES: dict[str, Callable[..., Drawn]] = {"draw": draw}
