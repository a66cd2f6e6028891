"""Sensor simulation: what motion capture, a drop accelerometer and a thrust stand would record.

The functions here take the *truth* (model outputs on a time grid, or a thrust function of time) and
return what the instrument writes, in SI: sampling on the instrument's clock, noise, bias, quantisation,
clipping, occlusion and dropouts. They know no model and no file format (see :mod:`.writers`), so they can
be tested on analytic signals. All randomness comes from the ``rng`` argument (a ``numpy.random.Generator``).

Conventions (docs/model.md §6):

* Vicon lab axes: X = x̂N, Y = −ẑN, Z = ŷN + water level; markers below the water surface (ŷN < 0) are
  not seen by the cameras.
* Accelerometers measure specific force: 0 in free fall, +1 g along the upward axis at rest; along the dive
  axis f = a_dec + g once the wing is in the water.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Callable, Mapping

import numpy as np

from ..units import G

__all__ = [
    "Noise",
    "vicon_from_newtonian",
    "capture_frames",
    "capture_markers",
    "drop_timeline",
    "accelerometer",
    "throttle_step",
    "thrust_stand",
    "thrust_stand_rcbenchmark",
    "AXES",
]

G0 = 9.80665  #: 1 g as accelerometers define it [m/s^2]
AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Noise:
    """Instrument imperfections (SI). ``Noise.preset("realistic" | "low" | "high" | "none")``.

    Attributes
    ----------
    mocap_m : float
        White noise of each marker coordinate [m] (Vicon: ~0.5 mm).
    mocap_dropouts_per_s : float
        Mean rate of random short dropouts per marker [1/s] (besides underwater occlusion).
    mocap_dropout_frames : tuple of int
        Inclusive range of a dropout's length [frames].
    accel_g : float
        White noise of each accelerometer axis [g].
    accel_bias_g : float
        Per-axis bias drawn uniformly in ±accel_bias_g [g].
    accel_bits : int or None
        ADC resolution over the full range (None: no quantisation).
    accel_cross_axis : float
        Largest cross-axis coupling (fraction of the dive-axis signal seen on the other axes).
    thrust_N : float
        White noise of the load cell [N].
    thrust_vibration_N : float
        Amplitude of the propeller vibration at full thrust [N] (at the rotor frequency).
    thrust_tare_N : float
        Largest load-cell offset before taring [N].
    timing_jitter : float
        Jitter of the RCbenchmark app's row times, as a fraction of the row period.
    speed_mps : float
        Error (standard deviation) of the measured water-entry speed written to a drop's sidecar [m/s] (also
        the noise of a flight log's EKF velocity).
    baro_m : float
        White noise of a flight log's barometric altitude [m] (an MS5611 at its highest oversampling: ~0.1 m).
    """

    mocap_m: float = 0.5e-3
    mocap_dropouts_per_s: float = 0.4
    mocap_dropout_frames: tuple[int, int] = (1, 6)
    accel_g: float = 0.02
    accel_bias_g: float = 0.03
    accel_bits: int | None = 16
    accel_cross_axis: float = 0.08
    thrust_N: float = 0.02
    thrust_vibration_N: float = 0.05
    thrust_tare_N: float = 0.4
    timing_jitter: float = 0.25
    speed_mps: float = 0.01
    baro_m: float = 0.1

    @classmethod
    def preset(cls, name: "str | Noise") -> "Noise":
        """The named preset; a :class:`Noise` is returned as is."""
        if isinstance(name, Noise):
            return name
        if name == "realistic":
            return cls()
        if name == "none":
            return cls(**{f.name: (None if f.name == "accel_bits" else
                                   (0, 0) if f.name == "mocap_dropout_frames" else 0.0) for f in fields(cls)})
        if name in ("low", "high"):
            k = 0.3 if name == "low" else 3.0
            base = cls()
            return replace(base, mocap_m=base.mocap_m * k, mocap_dropouts_per_s=base.mocap_dropouts_per_s * k,
                           accel_g=base.accel_g * k, thrust_N=base.thrust_N * k,
                           thrust_vibration_N=base.thrust_vibration_N * k)
        raise ValueError(f"unknown noise preset {name!r}; expected 'realistic', 'low', 'high', 'none' or a Noise")

    def to_dict(self) -> dict[str, object]:
        """Plain values (for manifests and sidecar notes)."""
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in fields(self)}


# --------------------------------------------------------------------------------------------------------------
# motion capture
# --------------------------------------------------------------------------------------------------------------
def vicon_from_newtonian(p_N: np.ndarray, water_level_m: float = 0.0) -> np.ndarray:
    """N-frame positions (x, y, z) [m] -> Vicon lab axes (X, Y, Z) [m]: X = x, Y = −z, Z = y + water level."""
    p = np.asarray(p_N, dtype=float)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1] + water_level_m], axis=-1)


def capture_frames(rate_hz: float, t_command_s: float, t_end_model_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times of a capture in the file's clock and the matching model times.

    Frames are at ``k / rate_hz`` (k = 0, 1, ...) up to ``t_command_s + t_end_model_s``. Model time is
    ``t_file − t_command_s`` clipped at 0 (the vehicle is still before the command).

    Returns
    -------
    t_file_s, t_model_s : ndarray
    """
    n = int(np.floor((t_command_s + t_end_model_s) * rate_hz + 1e-9)) + 1
    t_file = np.arange(n) / rate_hz
    return t_file, np.clip(t_file - t_command_s, 0.0, None)


def capture_markers(
    positions_N: Mapping[str, np.ndarray],
    *,
    rate_hz: float,
    water_level_m: float,
    noise: Noise,
    rng: np.random.Generator,
    occlude_underwater: bool = True,
) -> dict[str, np.ndarray]:
    """What the cameras see of each marker, in the Vicon lab axes [m], NaN where it is not seen.

    Parameters
    ----------
    positions_N : mapping of str to ndarray, shape (n, 3)
        True marker positions in the N frame [m] at the capture frames.
    rate_hz : float
        Capture rate [Hz] (sets the dropout probability per frame).
    water_level_m : float
        Height of the water surface in the capture volume [m] (Vicon Z of the N-frame y = 0).
    noise : Noise
        ``mocap_m`` white noise per coordinate, ``mocap_dropouts_per_s`` random gaps.
    rng : numpy.random.Generator
        Random source.
    occlude_underwater : bool
        Make markers below the surface (N-frame y < 0) gaps.

    Returns
    -------
    dict of str to ndarray
        ``(n, 3)`` positions [m] per marker, NaN where unseen.
    """
    out: dict[str, np.ndarray] = {}
    for name, p in positions_N.items():
        p = np.asarray(p, dtype=float)
        v = vicon_from_newtonian(p, water_level_m)
        if noise.mocap_m > 0:
            v = v + rng.normal(0.0, noise.mocap_m, v.shape)
        hidden = np.zeros(p.shape[0], dtype=bool)
        if occlude_underwater:
            hidden |= p[:, 1] < 0.0
        if noise.mocap_dropouts_per_s > 0 and p.shape[0]:
            starts = rng.random(p.shape[0]) < noise.mocap_dropouts_per_s / rate_hz
            lo, hi = noise.mocap_dropout_frames
            for s in np.flatnonzero(starts):
                hidden[s: s + int(rng.integers(lo, hi + 1))] = True
        v[hidden] = np.nan
        out[name] = v
    return out


# --------------------------------------------------------------------------------------------------------------
# drop accelerometer
# --------------------------------------------------------------------------------------------------------------
def drop_timeline(
    v_impact_mps: float,
    impact_force: Callable[[np.ndarray], np.ndarray],
    t_stop_s: float,
    *,
    t_model_end_s: float | None = None,
    rate_hz: float = 512.0,
    rest_before_s: float = 0.4,
    rest_after_s: float = 0.6,
    settle_s: float = 0.05,
    t_phase: float = 0.0,
    fall_s: float | None = None,
    descent_accel_mps2: float = 4.0,
) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """Specific force along the dive axis over a whole drop, on the logger's sample clock.

    The logger is held at rest (1 g) for ``rest_before_s``, released from rest and falls freely (0 g) for
    ``v_impact_mps / g`` (a drop from ``v²/2g``); with ``fall_s`` shorter than that, a powered dive: it first
    accelerates downwards at ``descent_accel_mps2`` (reading ``g - descent_accel_mps2``) to
    ``v_impact_mps - g fall_s``, then falls freely for ``fall_s``. Then it reads ``impact_force`` (the impact model's
    ``a_dec + g``) from entry through the stop (point C, ``t_stop_s`` after entry) until ``t_model_end_s``
    after entry, and then relaxes to 1 g (floating at rest) with time constant ``settle_s``.

    Parameters
    ----------
    impact_force : callable
        ``f(t_since_entry_s) -> specific force [m/s^2]`` for 0 <= t <= t_model_end_s (e.g. the impact
        model's specific force on those times).
    t_stop_s : float
        Time of point C after entry [s].
    t_model_end_s : float, optional
        How long after entry the model is followed (default ``t_stop_s``) [s].
    t_phase : float
        Fraction of a sample period by which the entry falls after a sample (0 <= t_phase < 1), so that
        entry is not aligned with the clock.
    v_impact_mps : float
        Entry speed [m/s] (sets the free-fall time).
    rate_hz : float
        Sample rate [Hz].
    rest_before_s : float
        Time at rest (1 g) before the release [s].
    rest_after_s : float
        Time floating at rest after the impact [s].
    settle_s : float
        Time constant of the relaxation to 1 g [s].
    fall_s : float, optional
        Free-fall time before the entry [s] (default, and at most, ``v_impact_mps / g``).
    descent_accel_mps2 : float
        Downward acceleration of the powered dive before the free fall [m/s^2].

    Returns
    -------
    t_s : ndarray
        Sample times [s] from the first sample.
    f_mps2 : ndarray
        True specific force along the dive axis [m/s^2].
    events : dict
        ``t_release_s``, ``t_entry_s``, ``t_stop_s`` (point C), ``t_model_end_s``, ``t_descent_s`` (start of
        the powered dive; the release without one) (file clock), ``v_release_mps`` and ``drop_height_m``
        (release to entry).
    """
    t_end_rel = t_stop_s if t_model_end_s is None else max(float(t_model_end_s), t_stop_s)
    t_ff = v_impact_mps / G if fall_s is None else min(float(fall_s), v_impact_mps / G)
    v_rel = v_impact_mps - G * t_ff
    t_pd = v_rel / descent_accel_mps2 if v_rel > 0 else 0.0
    t_release = rest_before_s if t_pd == 0 else max(rest_before_s, t_pd + 0.3)
    t_entry = t_release + t_ff
    # put the entry t_phase of a period after a sample
    t_entry = (np.floor(t_entry * rate_hz) + t_phase) / rate_hz
    t_release = t_entry - t_ff
    t_end = t_entry + t_end_rel
    n = int(np.floor((t_end + rest_after_s) * rate_hz)) + 1
    t = np.arange(n) / rate_hz
    f = np.full(n, G)
    f[(t >= t_release) & (t < t_entry)] = 0.0
    f[(t >= t_release - t_pd) & (t < t_release)] = G - descent_accel_mps2
    wet = (t >= t_entry) & (t <= t_end)
    f[wet] = impact_force(t[wet] - t_entry)
    after = t > t_end
    f_end = float(impact_force(np.array([t_end_rel]))[0])
    f[after] = G + (f_end - G) * np.exp(-(t[after] - t_end) / settle_s)
    events = {"t_release_s": float(t_release), "t_entry_s": float(t_entry), "t_stop_s": float(t_entry + t_stop_s),
              "t_model_end_s": float(t_end), "t_descent_s": float(t_release - t_pd), "v_release_mps": float(v_rel),
              "drop_height_m": float(v_rel * t_ff + 0.5 * G * t_ff ** 2)}
    return t, f, events


def accelerometer(
    f_axis_mps2: np.ndarray,
    *,
    decel_axis: str = "+x",
    noise: Noise,
    rng: np.random.Generator,
    range_g: float | None = 16.0,
    tilt_rad: float = 0.0,
    tilt_azimuth_rad: float = 0.0,
) -> tuple[np.ndarray, dict[str, object]]:
    """Three-axis accelerometer samples [m/s^2] from the specific force along the dive axis.

    The dive-axis signal goes on ``decel_axis`` (``"+x"``, ``"-z"``, ...: the axis that reads positive while
    the wing decelerates); the other two axes see a fixed cross-axis fraction of it. A drop's entry
    attitude (docs/model.md §6) tilts the sensing axis by ``tilt_rad`` from the direction of the specific
    force (the vertical, at rest and in the water): that axis reads ``f cos(tilt)`` and the other two share
    ``f sin(tilt)`` by ``tilt_azimuth_rad``. Then per-axis bias, white noise, clipping at ±``range_g`` and
    quantisation to ``noise.accel_bits`` over the full range.

    Returns
    -------
    a_mps2 : ndarray, shape (n, 3)
        What the sensor writes, SI.
    truth : dict
        ``bias_mps2`` (3,), ``cross_axis`` (3,), ``lsb_mps2``, ``clipped`` (number of clipped samples).
    """
    if len(decel_axis) != 2 or decel_axis[0] not in "+-" or decel_axis[1] not in AXES:
        raise ValueError(f"decel_axis {decel_axis!r}; expected '+x', '-x', '+y', '-y', '+z' or '-z'")
    f = np.asarray(f_axis_mps2, dtype=float)
    sign = 1.0 if decel_axis[0] == "+" else -1.0
    k = AXES[decel_axis[1]]
    cross = rng.uniform(-noise.accel_cross_axis, noise.accel_cross_axis, 3) if noise.accel_cross_axis else np.zeros(3)
    cross[k] = sign * math.cos(tilt_rad)
    others = [j for j in range(3) if j != k]
    cross[others[0]] += math.sin(tilt_rad) * math.cos(tilt_azimuth_rad)
    cross[others[1]] += math.sin(tilt_rad) * math.sin(tilt_azimuth_rad)
    a = f[:, None] * cross[None, :]
    bias = rng.uniform(-noise.accel_bias_g, noise.accel_bias_g, 3) * G0 if noise.accel_bias_g else np.zeros(3)
    a = a + bias
    if noise.accel_g:
        a = a + rng.normal(0.0, noise.accel_g * G0, a.shape)
    clipped = 0
    lsb = 0.0
    if range_g is not None:
        lim = range_g * G0
        clipped = int(np.count_nonzero(np.abs(a) > lim))
        a = np.clip(a, -lim, lim)
        if noise.accel_bits:
            lsb = 2 * lim / 2 ** noise.accel_bits
            a = np.clip(np.round(a / lsb) * lsb, -lim, lim - lsb)
    return a, {"bias_mps2": bias, "cross_axis": cross, "lsb_mps2": lsb, "clipped": clipped}


# --------------------------------------------------------------------------------------------------------------
# thrust stands
# --------------------------------------------------------------------------------------------------------------
def _rotor(T: np.ndarray, t: np.ndarray, T_full: float, rotor_hz_full: float) -> tuple[np.ndarray, np.ndarray]:
    """Rotor frequency [Hz] (T ∝ ω², so f = f_full sqrt(T / T_full)) and its phase [rad] along t."""
    frac = np.clip(np.asarray(T, float) / T_full, 0.0, None)
    f_rot = rotor_hz_full * np.sqrt(frac)
    phase = np.concatenate([[0.0], np.cumsum(0.5 * (f_rot[1:] + f_rot[:-1]) * np.diff(t))]) * 2 * np.pi
    return f_rot, phase


def throttle_step(t_start_s: float, t_end_s: float, t_step_s: float, rate_hz: float = 50.0
                  ) -> tuple[np.ndarray, np.ndarray]:
    """An autopilot's logged throttle command: 0 before ``t_step_s``, 1 from it, plus one sample at the step
    itself (the loop tick that changed it).

    Parameters
    ----------
    t_start_s, t_end_s : float
        First sample, and the end (excluded) of the regular samples [s].
    t_step_s : float
        Time of the step [s].
    rate_hz : float
        Logging rate [Hz].

    Returns
    -------
    (ndarray, ndarray)
        Sample times [s] and the command (0 or 1).
    """
    t = np.union1d(np.arange(float(t_start_s), float(t_end_s), 1.0 / rate_hz), [float(t_step_s)])
    return t, (t >= t_step_s).astype(float)


def thrust_stand(
    thrust_of_t: Callable[[np.ndarray], np.ndarray],
    *,
    noise: Noise,
    rng: np.random.Generator,
    rate_hz: float = 1000.0,
    t_command_s: float = 0.5,
    duration_s: float = 3.0,
    T_full_N: float = 8.5,
    rotor_hz_full: float = 160.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, float]]:
    """A load-cell stand sampled at ``rate_hz`` through a full-throttle step at ``t_command_s``.

    Measured = true thrust + tare offset + propeller vibration (amplitude ∝ thrust, at the rotor frequency
    f_full sqrt(T/T_full)) + white noise.

    Parameters
    ----------
    thrust_of_t : callable
        True thrust [N] as a function of time since the command [s] (0 before the onset), e.g. the thrust
        model's ``T(t)``.
    noise : Noise
        Sensor noise.
    rng : numpy.random.Generator
        The trial's generator.
    rate_hz : float
        Sample rate [Hz].
    t_command_s : float
        Time of the command step [s].
    duration_s : float
        Length of the log [s].
    T_full_N : float
        Thrust at full throttle [N] (scales the rotor frequency).
    rotor_hz_full : float
        Rotor frequency at full thrust [Hz] (the vibration line).

    Returns
    -------
    t_s, command, thrust_N : ndarray
        Sample times [s], the throttle command [0 or 1] and the measured thrust [N].
    truth : dict
        ``tare_N``, ``vibration_N``, ``rotor_hz_full``, ``t_command_s``.
    """
    n = int(round(duration_s * rate_hz))
    t = np.arange(n) / rate_hz
    tm = t - t_command_s
    T = np.where(tm >= 0, np.asarray(thrust_of_t(np.clip(tm, 0.0, None)), float), 0.0)
    command = (tm >= 0).astype(float)
    tare = float(rng.uniform(-noise.thrust_tare_N, noise.thrust_tare_N)) if noise.thrust_tare_N else 0.0
    _, phase = _rotor(T, t, T_full_N, rotor_hz_full)
    vib = noise.thrust_vibration_N * np.clip(T / T_full_N, 0, None) * np.sin(phase + rng.uniform(0, 2 * np.pi))
    meas = T + tare + vib
    if noise.thrust_N:
        meas = meas + rng.normal(0.0, noise.thrust_N, n)
    return t, command, meas, {"tare_N": tare, "vibration_N": noise.thrust_vibration_N,
                              "rotor_hz_full": rotor_hz_full, "t_command_s": t_command_s}


def thrust_stand_rcbenchmark(
    thrust_of_t: Callable[[np.ndarray], np.ndarray],
    *,
    noise: Noise,
    rng: np.random.Generator,
    rate_hz: float = 50.0,
    t_command_s: float = 1.0,
    duration_s: float = 4.0,
    T_full_N: float = 8.5,
    rotor_hz_full: float = 160.0,
    voltage_V: float = 11.1,
) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """What the RCbenchmark app logs at ~``rate_hz`` (jittery rows) through a full-throttle step.

    Returns
    -------
    columns : dict of ndarray
        ``t_s``, ``esc_us`` (1000 -> 2000 µs at the command), ``thrust_N``, ``torque_Nm``, ``voltage_V``,
        ``current_A``, ``rpm_electrical``, ``accel_g`` (n, 3), ``vibration_g`` -- ready for
        :func:`~suwave_analysis.synth.writers.write_thrust_rcbenchmark`.
    truth : dict
        ``tare_N``, ``t_command_s``.
    """
    period = 1.0 / rate_hz
    n = int(round(duration_s * rate_hz))
    dt = period * (1.0 + rng.uniform(-noise.timing_jitter, noise.timing_jitter, n)) if noise.timing_jitter \
        else np.full(n, period)
    t = np.concatenate([[0.0], np.cumsum(dt[1:])])
    tm = t - t_command_s
    T = np.where(tm >= 0, np.asarray(thrust_of_t(np.clip(tm, 0.0, None)), float), 0.0)
    frac = np.clip(T / T_full_N, 0.0, None)
    tare = float(rng.uniform(-noise.thrust_tare_N, noise.thrust_tare_N)) if noise.thrust_tare_N else 0.0
    f_rot = rotor_hz_full * np.sqrt(frac)
    meas = T + tare + (rng.normal(0.0, noise.thrust_N, n) if noise.thrust_N else 0.0)
    current = 0.2 + 11.0 * frac ** 1.5
    cols = {
        "t_s": t,
        "esc_us": np.where(tm >= 0, 2000.0, 1000.0),
        "thrust_N": meas,
        "torque_Nm": 0.0125 * T + (rng.normal(0.0, 2e-4, n) if noise.thrust_N else 0.0),
        "voltage_V": voltage_V - 0.045 * current,
        "current_A": current,
        "rpm_electrical": np.round(7.0 * 60.0 * f_rot),
        "accel_g": np.column_stack([np.zeros(n), np.zeros(n), -np.ones(n)])
        + (rng.normal(0.0, 0.01 + 0.1 * frac[:, None], (n, 3)) if noise.thrust_N else 0.0),
        "vibration_g": 0.05 + 0.3 * frac,
    }
    return cols, {"tare_N": tare, "t_command_s": t_command_s}
