"""Synthetic flight logs: dives and thrust steps made by the models, written as an autopilot logs them.

* :func:`make_dive_log` -- one long log holding ``n_dives`` dives (the impact model, optionally with a hidden
  effect) between stretches of rest: the IMU at the logger's rate (DataFlash ``IMU`` at 400 Hz or the
  batch sampler ``ISBH``/``ISBD`` at 1 kHz, ROS 2 ``sensor_msgs/Imu`` at 500 Hz, MAVLink ``HIGHRES_IMU``,
  PX4 ``sensor_combined``), the EKF velocity at 25 Hz, the barometer (DataFlash ``BARO`` at 20 Hz, ROS 2
  ``sensor_msgs/FluidPressure`` at 50 Hz; under water it reads the depth's pressure), the flight mode;
  noise, bias, quantisation and clipping through :func:`~.sensors.accelerometer`, and logger dropouts
  (records lost between dives). The vehicle axes are FRD and the dive is nose first: the accelerometer's x
  axis reads ``-f``. A dive is a drop from rest, or with ``fall_s`` a powered dive ending in a short free fall
  (too short for the free-fall speed estimate: the entry speed must come from the EKF or the barometer).
* :func:`make_thrust_log` -- a MAVLink tlog of a stand streaming its load cell as ``NAMED_VALUE_FLOAT``
  ``thrust`` while the autopilot's ``SERVO_OUTPUT_RAW`` steps the throttle.

Both return the truth (parameter values, per-segment events) as a dict; nothing of it is in the log.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from . import sensors
from .campaign import kind_model, trial_values, effect_truth, resolve_effect
from .flight_writers import DataflashStream, write_dataflash, write_tlog, write_ulog, ulog_stream
from .sensors import Noise

__all__ = ["make_dive_log", "make_thrust_log", "DIVE_FORMATS", "DEFAULT_RATES_HZ"]

G0 = 9.80665
DIVE_FORMATS = ("dataflash", "dataflash_isbd", "mcap", "tlog", "ulog")
#: accelerometer rate of each format's default IMU stream [Hz]
DEFAULT_RATES_HZ = {"dataflash": 400.0, "dataflash_isbd": 1000.0, "mcap": 500.0, "tlog": 200.0, "ulog": 250.0}
EKF_RATE_HZ = 25.0  #: rate of the logged EKF velocity [Hz] (XKF1 in ArduPilot logs)
BARO_RATE_HZ = {"dataflash": 20.0, "dataflash_isbd": 20.0, "mcap": 50.0}  #: barometer rate [Hz] (formats with one)
WATER_PER_AIR = 1000.0 / 1.225  #: a metre of water depth reads as this many metres of pressure altitude
BARO_PORT_M = 0.1  #: the barometer's port is this far behind the nose: it reads the water once that deep [m]


def _dive(model: Any, v0: float, rate: float, rng: np.random.Generator, g: float,
          rest_s: tuple[float, float], fall_s: float | None) -> tuple[np.ndarray, ...]:
    first = model.simulate({}, v0)
    t_C = float(first.t_C_s)
    after = model.simulate({}, v0, t_end=t_C + 0.5)
    ta, fa = np.asarray(after.t_s, float), np.asarray(after.specific_force_mps2, float)
    back = np.flatnonzero((ta > t_C) & (fa <= g))
    t_follow = float(ta[back[0]]) if back.size else float(ta[-1])

    def force(t_rel: np.ndarray) -> np.ndarray:
        grid = np.unique(np.clip(np.append(np.asarray(t_rel, float), 0.0), 0.0, t_follow))
        res = model.simulate({}, v0, t_end=t_follow, t_eval=grid)
        return np.interp(t_rel, np.asarray(res.t_s, float), np.asarray(res.specific_force_mps2, float))

    t, f, ev = sensors.drop_timeline(v0, force, t_C, t_model_end_s=t_follow, rate_hz=rate,
                                     rest_before_s=float(rng.uniform(*rest_s)),
                                     rest_after_s=float(rng.uniform(1.5, 2.5)),
                                     t_phase=float(rng.random()), fall_s=fall_s)
    # speed along the dive: 0 at rest, the powered dive's ramp, v_release + g t in the fall, the model's v
    # after entry, 0 once floating
    v = np.zeros_like(t)
    pd = (t >= ev["t_descent_s"]) & (t < ev["t_release_s"])
    if pd.any():
        v[pd] = ev["v_release_mps"] * (t[pd] - ev["t_descent_s"]) / (ev["t_release_s"] - ev["t_descent_s"])
    fall = (t >= ev["t_release_s"]) & (t < ev["t_entry_s"])
    v[fall] = ev["v_release_mps"] + sensors.G * (t[fall] - ev["t_release_s"])
    wet = (t >= ev["t_entry_s"]) & (t <= ev["t_model_end_s"])
    res = model.simulate({}, v0, t_end=t_follow)
    v[wet] = np.clip(np.interp(t[wet] - ev["t_entry_s"], np.asarray(res.t_s), np.asarray(res.v_mps)), 0, None)
    # height of the nose above the water (the entry is at 0); once its port is under water the barometer
    # reads the depth's pressure
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    depth = s - float(np.interp(ev["t_entry_s"], t, s))
    wet_port = np.maximum(depth - BARO_PORT_M, 0.0)
    alt = np.where(wet_port <= 0, -depth, -BARO_PORT_M - wet_port * WATER_PER_AIR)
    return t, f, v, alt, ev, np.asarray(first.x_m)


def make_dive_log(path: str | PathLike[str], fmt: str = "dataflash", n_dives: int = 8, *, seed: int = 0,
                  hidden_effect: Any = None, noise: str | Noise = "realistic", velocities: Any = None,
                  rate_hz: float | None = None, accel_range_g: float | None = 16.0,
                  dropouts: int = 3, rest_s: tuple[float, float] = (2.0, 3.0), fall_s: float | None = None,
                  state: tuple[str, ...] = ("ekf", "baro")) -> dict[str, Any]:
    """Write a flight log with ``n_dives`` dives; return the truth.

    Parameters
    ----------
    fmt : {"dataflash", "dataflash_isbd", "mcap", "tlog", "ulog"}
    velocities : sequence, optional
        Entry speeds [m/s] (default: spread over 2-10 m/s).
    rate_hz : float, optional
        Accelerometer rate (default :data:`DEFAULT_RATES_HZ`).
    dropouts : int
        Logger dropouts (0.05-0.2 s of records lost), placed in the rest between dives.
    rest_s : (float, float)
        Range of the rest before each dive [s] (e.g. (170, 180) for 10 dives in a 30-minute log).
    fall_s : float, optional
        Free fall before every entry [s]; shorter than ``v/g``, the dive is powered until then (default: a
        drop from rest).
    state : tuple of {"ekf", "baro"}
        The vehicle state the log holds: the EKF velocity (every format) and the barometer (DataFlash,
        MCAP).
    path : str or PathLike
        The log to write.
    n_dives : int
        Number of dives.
    seed : int
        Everything is deterministic from it.
    hidden_effect : optional
        Effect composed into the impact model (:func:`~.campaign.resolve_effect`).
    noise : str or Noise
        Sensor noise preset or a :class:`Noise`.
    accel_range_g : float, optional
        Accelerometer range [g] (clipping); None: no clipping.

    Returns
    -------
    dict
        ``values`` (model parameters as simulated), ``hidden`` (effect truth or None), ``dives`` (per dive:
        ``v_impact_mps``, ``t_release_s``, ``t_entry_s``, ...), ``format``, ``rate_hz``, ``path``.
    """
    if fmt not in DIVE_FORMATS:
        raise ValueError(f"fmt {fmt!r}; expected one of {', '.join(DIVE_FORMATS)}")
    rng = np.random.default_rng([int(seed), 16, n_dives])
    nz = Noise.preset(noise)
    eff = resolve_effect(hidden_effect, "impact") if hidden_effect is not None else None
    model = kind_model("impact", eff)
    values = trial_values(model, {})
    g = values.get("g", 9.81)
    rate = float(rate_hz or DEFAULT_RATES_HZ[fmt])
    vs = np.asarray(velocities, float) if velocities is not None else np.clip(
        np.linspace(2.0, 10.0, n_dives) + rng.uniform(-0.25, 0.25, n_dives), 2.0, 10.0)
    ts, fs, vv, hh, dives = [], [], [], [], []
    n0 = int(round(5.0 * rate))  # 5 s on the ground first
    ts.append(np.arange(n0) / rate)
    fs.append(np.full(n0, sensors.G))
    vv.append(np.zeros(n0))
    hh.append(np.zeros(n0))
    for v0 in vs:
        t, f, v, h, ev, x = _dive(model, float(v0), rate, rng, g, rest_s, fall_s)
        off = sum(a.size for a in ts)
        ts.append((off + np.arange(t.size)) / rate)
        fs.append(f)
        vv.append(v)
        hh.append(h)
        dives.append({k: float(val) + off / rate if k.startswith("t_") else float(val) for k, val in ev.items()}
                     | {"v_impact_mps": float(v0), "max_depth_m": float(np.max(x))})
    t, f, v, h = np.concatenate(ts), np.concatenate(fs), np.concatenate(vv), np.concatenate(hh)
    a, sens = sensors.accelerometer(f, decel_axis="-x", noise=nz, rng=rng, range_g=accel_range_g)
    keep = np.ones(t.size, bool)
    lost = []
    for k in range(int(dropouts)):  # records lost in the rest before a dive
        d = dives[k % len(dives)]
        t_lo = d["t_release_s"] - 1.8 + 0.3 * rng.random()
        span = float(rng.uniform(0.05, 0.2))
        keep &= ~((t >= t_lo) & (t < t_lo + span))
        lost.append([t_lo, t_lo + span])
    t_ekf = np.arange(0.0, t[-1], 1.0 / EKF_RATE_HZ) + 0.013
    v_ekf = np.interp(t_ekf, t, v) + (rng.normal(0.0, nz.speed_mps, t_ekf.size) if nz.speed_mps else 0.0)
    baro = None
    if "baro" in state and fmt in BARO_RATE_HZ:
        t_baro = np.arange(0.0, t[-1], 1.0 / BARO_RATE_HZ[fmt]) + 0.007
        h_baro = np.interp(t_baro, t, h) + (rng.normal(0.0, nz.baro_m, t_baro.size) if nz.baro_m else 0.0)
        baro = (t_baro, h_baro + 35.0)  # the field is 35 m above sea level
    ekf = (t_ekf, v_ekf) if "ekf" in state else None
    path = Path(path)
    writer = {"dataflash": _write_df, "dataflash_isbd": _write_df, "mcap": _write_mcap, "tlog": _write_tlog_imu,
              "ulog": _write_ulog}[fmt]
    writer(path, t[keep], a[keep], ekf, baro, fmt)
    return {"path": str(path), "format": fmt, "rate_hz": rate, "values": values, "seed": int(seed),
            "hidden": effect_truth(eff, "impact") if eff is not None else None, "dives": dives,
            "dropouts_s": lost, "state": [s for s, on in (("ekf", ekf), ("baro", baro)) if on is not None], "bias_mps2": sens["bias_mps2"].tolist(), "clipped": sens["clipped"],
            "noise": nz.to_dict()}


def _write_df(path: Path, t: np.ndarray, a: np.ndarray, ekf: Any, baro: Any, fmt: str) -> None:
    boot = 0.8  # the log starts at boot + 0.8 s
    streams = [DataflashStream("MODE", [boot], {"Mode": 0, "ModeNum": 0, "Rsn": 1})]
    if ekf is not None:
        streams.append(DataflashStream("XKF1", ekf[0] + boot, {"C": 0, "VD": ekf[1], "Pitch": -90.0}))
    if baro is not None:
        p = 101325.0 * (1.0 - baro[1] / 44330.8) ** (1.0 / 0.190263)
        streams.append(DataflashStream("BARO", baro[0] + boot, {"I": 0, "Alt": baro[1] - 35.0, "Press": p,
                                                                  "Temp": 25.0, "Health": 1}))
    if fmt == "dataflash":
        streams.insert(0, DataflashStream("IMU", t + boot, {"I": 0, "AccX": a[:, 0], "AccY": a[:, 1],
                                                            "AccZ": a[:, 2], "T": 35.0, "GHz": 400, "AHz": 400}))
    else:  # the batch sampler: blocks of 32 int16 samples per axis, a header every 32 * 32 samples
        mul = 32768.0 / (16 * G0)
        n = (t.size // 32) * 32
        t, a = t[:n], a[:n]
        blocks = n // 32
        hdr_every = 32
        seqno = np.arange(blocks) % hdr_every
        N = np.arange(blocks) // hdr_every
        first = np.flatnonzero(seqno == 0)
        streams.append(DataflashStream("ISBH", t[first * 32] + boot, {
            "N": N[first], "type": 0, "instance": 0, "mul": mul, "smp_cnt": 32 * hdr_every,
            "SampleUS": (t[first * 32] + boot) * 1e6, "smp_rate": 1.0 / np.median(np.diff(t))}))
        streams.append(DataflashStream("ISBD", t[first * 32][N] + boot + 1e-4, {
            "N": N, "seqno": seqno, **{ax: np.round(a[:, i] * mul).reshape(blocks, 32) for i, ax in enumerate("xyz")}}))
        streams.append(DataflashStream("IMU", t[::8] + boot, {"I": 0, "AccX": a[::8, 0], "AccY": a[::8, 1],
                                                              "AccZ": a[::8, 2], "T": 35.0}))
    write_dataflash(path, streams, params={"INS_ACCEL_FILTER": 20.0, "LOG_BITMASK": 176126.0})


def _write_mcap(path: Path, t: np.ndarray, a: np.ndarray, ekf: Any, baro: Any, fmt: str) -> None:
    from .writers_mcap import write_mcap_ros2

    n = t.size
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    frd_to_flu = np.array([1.0, -1.0, -1.0])
    odom = None
    if ekf is not None:  # the EKF state as nav_msgs/Odometry in the body frame (base_link): the dive is along x
        odom_v = np.zeros((ekf[0].size, 3))
        odom_v[:, 0] = ekf[1]
        odom = ("/odometry", ekf[0], odom_v)
    pressure = None
    if baro is not None:  # the barometer as sensor_msgs/FluidPressure [Pa]
        pressure = ("/baro", baro[0], 101325.0 * (1.0 - baro[1] / 44330.8) ** (1.0 / 0.190263))
    write_mcap_ros2(path, {}, imu=("/imu/data", t, quat, np.zeros((n, 3)), a * frd_to_flu), odometry=odom,
                    pressure=pressure)


def _write_tlog_imu(path: Path, t: np.ndarray, a: np.ndarray, ekf: Any, baro: Any, fmt: str) -> None:
    t_ekf, v_ekf = ekf if ekf is not None else (np.zeros(0), np.zeros(0))
    msgs = [(float(ti), "HIGHRES_IMU", {"time_usec": int(ti * 1e6), "xacc": float(x), "yacc": float(y),
                                        "zacc": float(z)}) for ti, (x, y, z) in zip(t, a)]
    msgs += [(float(ti), "LOCAL_POSITION_NED", {"time_boot_ms": int(ti * 1e3), "vz": float(vz)})
             for ti, vz in zip(t_ekf, v_ekf)]
    msgs += [(float(ti), "HEARTBEAT", {"type": 2, "autopilot": 3, "base_mode": 1, "custom_mode": 0,
                                       "system_status": 4, "mavlink_version": 3}) for ti in np.arange(0, t[-1], 1.0)]
    write_tlog(path, msgs)


def _write_ulog(path: Path, t: np.ndarray, a: np.ndarray, ekf: Any, baro: Any, fmt: str) -> None:
    streams = [ulog_stream("sensor_combined", [("float", "gyro_rad", 3), ("float", "accelerometer_m_s2", 3)], t,
                           {"accelerometer_m_s2": a.astype(np.float32)})]
    if ekf is not None:
        streams.append(ulog_stream("vehicle_local_position", [("float", "vx", 0), ("float", "vy", 0),
                                                              ("float", "vz", 0)], ekf[0], {"vz": ekf[1]}))
    write_ulog(path, streams)


def make_thrust_log(path: str | PathLike[str], n_steps: int = 4, *, seed: int = 0, hidden_effect: Any = None,
                    noise: str | Noise = "realistic", thrust_rate_hz: float = 200.0,
                    servo_rate_hz: float = 50.0) -> dict[str, Any]:
    """Write a tlog of ``n_steps`` full-throttle steps (a stand streaming thrust over MAVLink); return the truth.

    The throttle (``SERVO_OUTPUT_RAW.servo3_raw``) steps from 1000 µs to 2000 µs and back every 4 s; the
    stand publishes ``NAMED_VALUE_FLOAT`` ``thrust`` [N] at ``thrust_rate_hz`` (the thrust model's
    response with tare, propeller vibration and noise); the autopilot sends ``HEARTBEAT`` and
    ``SYSTEM_TIME`` once a second.
    """
    rng = np.random.default_rng([int(seed), 17, n_steps])
    nz = Noise.preset(noise)
    eff = resolve_effect(hidden_effect, "thrust") if hidden_effect is not None else None
    model = kind_model("thrust", eff)
    values = trial_values(model, {})
    period, on = 4.0, 2.0
    t_steps = 1.5 + period * np.arange(n_steps) + rng.uniform(0, 1.0 / servo_rate_hz, n_steps)
    dur = float(t_steps[-1] + period)
    t_thr = np.arange(0.0, dur, 1.0 / thrust_rate_hz)
    true = np.zeros_like(t_thr)
    resp = np.asarray(model.simulate({}, np.arange(0.0, on, 1.0 / thrust_rate_hz / 4)).thrust_N, float)
    t_resp = np.arange(0.0, on, 1.0 / thrust_rate_hz / 4)
    for ts in t_steps:
        sel = (t_thr >= ts) & (t_thr < ts + on)
        true[sel] = np.interp(t_thr[sel] - ts, t_resp, resp)
        down = (t_thr >= ts + on) & (t_thr < ts + period)  # spin down (exponential, tau 0.1 s)
        true[down] = resp[-1] * np.exp(-(t_thr[down] - ts - on) / 0.1)
    tare = float(rng.uniform(-nz.thrust_tare_N, nz.thrust_tare_N)) if nz.thrust_tare_N else 0.0
    meas = true + tare + (rng.normal(0.0, nz.thrust_N, t_thr.size) if nz.thrust_N else 0.0)
    meas += nz.thrust_vibration_N * (true / max(float(values.get("T_ss", 8.5)), 1e-9)) * np.sin(2 * np.pi * 160 * t_thr)
    t_srv = np.arange(0.0, dur, 1.0 / servo_rate_hz)
    pwm = np.full(t_srv.size, 1000.0)
    for ts in t_steps:
        pwm[(t_srv >= ts - 1e-9) & (t_srv < ts + on)] = 2000.0
    # the servo output changes at the step: a record is sent at the step itself
    t_srv = np.sort(np.concatenate([t_srv, t_steps, t_steps + on]))
    pwm = np.full(t_srv.size, 1000.0)
    for ts in t_steps:
        pwm[(t_srv >= ts) & (t_srv < ts + on)] = 2000.0
    msgs: list[tuple[float, str, dict[str, Any]]] = []
    msgs += [(float(ti), "SERVO_OUTPUT_RAW", {"time_usec": int(ti * 1e6), "servo3_raw": int(p)})
             for ti, p in zip(t_srv, pwm)]
    msgs += [(float(ti), "NAMED_VALUE_FLOAT", {"time_boot_ms": int(ti * 1e3), "name": b"thrust", "value": float(y)})
             for ti, y in zip(t_thr, meas)]
    for ti in np.arange(0.0, dur, 1.0):
        msgs.append((float(ti), "HEARTBEAT", {"type": 2, "autopilot": 3, "base_mode": 1, "custom_mode": 0,
                                              "system_status": 4, "mavlink_version": 3}))
        msgs.append((float(ti), "SYSTEM_TIME", {"time_unix_usec": int((1.7e9 + ti) * 1e6), "time_boot_ms": int(ti * 1e3)}))
    write_tlog(path, msgs)
    return {"path": str(path), "values": values, "t_steps_s": t_steps.tolist(), "tare_N": tare,
            "hidden": effect_truth(eff, "thrust") if eff is not None else None, "seed": int(seed)}
