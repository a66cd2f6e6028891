"""Thrust-stand effects beyond ``dead_time``: actuator dynamics and load-cell sensor effects.

Each effect is one class (equation, units, bounds, a one-line explanation in its docstring, which
``describe()`` reports). The actuator effects return the *change* of thrust through ``forces`` (the
thrust model adds it); the sensor effects transform the measured thrust through ``measure``.
Time ``s = t - t0`` is measured from the thrust onset; everything is zero before it.

The class attributes ``diagnose_free`` (the parameters a diagnosis frees), ``null_values`` (where the
effect vanishes) and ``category`` are read by ``compare.diagnose.catalogue``.
"""

from __future__ import annotations

from typing import Any, ClassVar, Mapping

import numpy as np

from ..params import Parameter
from ._filters import lowpass1, resonator2
from .base import Effect, register_effect

__all__ = ["SecondOrderThrust", "ThrottleSlew", "BatterySag", "EscDeadband", "PropWashRecirculation",
           "LoadCellLowpass", "LoadCellResonance"]


def _onset(state: Any) -> tuple[np.ndarray, np.ndarray, dict]:
    v = state.params
    s = np.asarray(state.t, float) - v["t0"]
    return s, np.asarray(state.thrust, float), v


@register_effect("thrust")
class SecondOrderThrust(Effect):
    """A second, faster pole: the rotor's spin-up is second order, not first order (an S-shaped onset).

    ``T = T_ss [1 - (tau e^(-s/tau) - tau2 e^(-s/tau2)) / (tau - tau2)]`` for ``s = t - t0 >= 0``:
    the first-order step passed through a lag ``tau2`` [s] (motor electrical/ESC ramp). ``tau2 = 0`` is
    the base model.
    """

    name = "second_order"
    category: ClassVar[str] = "actuator"
    equation = "T = T_ss[1 - (tau e^-s/tau - tau2 e^-s/tau2)/(tau - tau2)]"
    PARAMS = (Parameter("tau2", 0.03, "s", 0.0, 0.5, doc="second (faster) time constant of the spin-up"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("tau2",)
    null_values: ClassVar[dict[str, float]] = {"tau2": 0.0}
    diagnose_start: ClassVar[dict[str, float]] = {"tau2": 0.02}  # first order in tau2 it is a pure delay (= t0)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        s, T, v = _onset(state)
        tau, tau2 = v["tau"], max(p["tau2"], 0.0)
        if tau2 < 1e-6:
            return np.zeros_like(T)
        if abs(tau - tau2) < 1e-6 * tau:  # critically damped limit
            tau2 = tau * (1 - 1e-6)
        sp = np.maximum(s, 0.0)
        shape = 1.0 - (tau * np.exp(-sp / tau) - tau2 * np.exp(-sp / tau2)) / (tau - tau2)
        return np.where(s >= 0, v["T_ss"] * shape, 0.0) - T


@register_effect("thrust")
class ThrottleSlew(Effect):
    """A slew-rate limit: the ESC ramps the throttle over ``t_ramp`` instead of stepping it.

    The command rises linearly over ``t_ramp`` [s] and the first-order rotor follows:
    ``T = T_ss (s - tau(1 - e^(-s/tau))) / t_ramp`` for ``s < t_ramp``,
    ``T = T_ss [1 - tau (e^(-(s - t_ramp)/tau) - e^(-s/tau)) / t_ramp]`` after.
    """

    name = "slew_limit"
    category: ClassVar[str] = "actuator"
    equation = "command ramp over t_ramp, first-order rotor"
    PARAMS = (Parameter("t_ramp", 0.08, "s", 0.0, 1.0, doc="throttle ramp duration of the ESC slew limit"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("t_ramp",)
    null_values: ClassVar[dict[str, float]] = {"t_ramp": 0.0}
    diagnose_start: ClassVar[dict[str, float]] = {"t_ramp": 0.04}  # first order in t_ramp it is a pure delay (= t0)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        s, T, v = _onset(state)
        tr, tau = p["t_ramp"], v["tau"]
        if tr < 1e-6:
            return np.zeros_like(T)
        sp = np.maximum(s, 0.0)
        ramp = (sp - tau * -np.expm1(-sp / tau)) / tr
        hold = 1.0 - tau * (np.exp(-np.maximum(sp - tr, 0.0) / tau) - np.exp(-sp / tau)) / tr
        out = np.where(sp < tr, ramp, hold)
        return np.where(s >= 0, v["T_ss"] * out, 0.0) - T


@register_effect("thrust")
class BatterySag(Effect):
    """Battery sag: the pack voltage, hence the thrust, falls steadily at full throttle.

    ``T -> T (1 - k_sag s)`` for ``s = t - t0 >= 0``; ``k_sag`` [1/s] is the fractional loss per second.
    """

    name = "battery_sag"
    category: ClassVar[str] = "actuator"
    equation = "T (1 - k_sag (t - t0))"
    PARAMS = (Parameter("k_sag", 0.02, "1/s", -0.2, 0.5, doc="fractional thrust loss per second at full throttle"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("k_sag",)
    null_values: ClassVar[dict[str, float]] = {"k_sag": 0.0}

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        s, T, _ = _onset(state)
        return -T * p["k_sag"] * np.maximum(s, 0.0)


@register_effect("thrust")
class EscDeadband(Effect):
    """ESC deadband: below ``T_db`` the motor does not turn; the onset is delayed and kinked.

    ``T -> T_ss max(0, T - T_db) / (T_ss - T_db)`` (the steady thrust is unchanged). ``T_db`` [N].
    """

    name = "esc_deadband"
    category: ClassVar[str] = "actuator"
    equation = "T_ss max(0, T - T_db)/(T_ss - T_db)"
    PARAMS = (Parameter("T_db", 0.8, "N", 0.0, 5.0, doc="thrust below which the ESC produces nothing"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("T_db",)
    null_values: ClassVar[dict[str, float]] = {"T_db": 0.0}
    diagnose_start: ClassVar[dict[str, float]] = {"T_db": 0.5}  # a deadband delays a step like t0 does

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        _, T, v = _onset(state)
        T_ss, db = v["T_ss"], min(p["T_db"], 0.95 * v["T_ss"])
        return T_ss * np.maximum(0.0, T - db) / (T_ss - db) - T


@register_effect("thrust")
class PropWashRecirculation(Effect):
    """Prop-wash recirculation on the stand: the wake re-ingested by the rotor costs thrust as it builds up.

    ``T -> T [1 - eps (1 - e^(-s/tau_w))]`` with ``eps`` [1] the loss once the flow is established and
    ``tau_w`` [s] the time the recirculating flow takes to build.
    """

    name = "prop_wash"
    category: ClassVar[str] = "aerodynamic"
    equation = "T [1 - eps (1 - exp(-s/tau_w))]"
    PARAMS = (Parameter("eps", 0.04, "1", -0.3, 0.5, doc="fractional thrust loss of the established recirculation"),
              Parameter("tau_w", 0.4, "s", 0.02, 5.0, vary=False, doc="build-up time of the recirculating flow"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("eps",)
    null_values: ClassVar[dict[str, float]] = {"eps": 0.0}

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        s, T, _ = _onset(state)
        return -T * p["eps"] * -np.expm1(-np.maximum(s, 0.0) / p["tau_w"])


@register_effect("thrust")
class LoadCellLowpass(Effect):
    """The load cell and its amplifier low-pass the force: a first-order lag ``tau_s`` on what is read.

    ``tau_s dT_meas/dt + T_meas = T`` (SENSOR; ``tau_s`` [s], 0 = ideal sensor).
    """

    name = "loadcell_lowpass"
    sensor = True
    category: ClassVar[str] = "sensor"
    equation = "tau_s dTm/dt + Tm = T"
    PARAMS = (Parameter("tau_s", 0.015, "s", 0.0, 0.5, doc="time constant of the load-cell/amplifier low-pass"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("tau_s",)
    null_values: ClassVar[dict[str, float]] = {"tau_s": 0.0}

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        return result.replace(thrust_N=lowpass1(result.t_s, result.thrust_N, p["tau_s"]))


@register_effect("thrust")
class LoadCellResonance(Effect):
    """The stand rings: a lightly damped mode of the load cell + stand, excited by the thrust step.

    ``T_meas = T + g (y - T)`` with ``y'' + 2 zeta w y' + w^2 y = w^2 T``, ``w = 2 pi f_n``; ``g`` [1] is
    how much of the mode the cell sees (0 = none), ``f_n`` [Hz], ``zeta`` [1]. SENSOR.
    """

    name = "loadcell_resonance"
    sensor = True
    category: ClassVar[str] = "sensor"
    equation = "Tm = T + g (H_2(f_n, zeta) T - T)"
    PARAMS = (Parameter("g", 1.0, "1", -0.5, 3.0, doc="fraction of the stand's mode seen by the cell"),
              Parameter("f_n", 40.0, "Hz", 5.0, 200.0, doc="natural frequency of the stand's mode"),
              Parameter("zeta", 0.05, "1", 0.005, 0.3, doc="damping ratio of the mode (a lightly damped mode)"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("g", "f_n")
    null_values: ClassVar[dict[str, float | None]] = {"g": 0.0, "f_n": None}
    #: the fit sticks near its start frequency: spread starts (and the residual's spectral peaks)
    diagnose_multistart: ClassVar[dict[str, tuple[float, float]]] = {"f_n": (5.0, 200.0)}

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        T = np.asarray(result.thrust_N, float)
        y = resonator2(result.t_s, T, p["f_n"], p["zeta"])
        return result.replace(thrust_N=T + p["g"] * (y - T))
