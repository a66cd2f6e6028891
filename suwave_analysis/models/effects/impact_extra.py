"""Water-impact effects beyond ``added_mass``: hydrodynamic forces and accelerometer effects.

Forces are in newtons along the dive axis, positive *into* the water (a braking force is negative);
they act only while the nose is wet (``x > 0``). Each force effect has a ``jit`` hook (scalar code that
numba compiles, ``docs/models.md``), so the model keeps the compiled integrator; its ``forces`` method is
the same force over :class:`~suwave_analysis.models.impact.ImpactState`, the readable form that
``tests/models/test_effects_jit.py`` checks the hook against (the model calls the hook on both paths).
In the hooks ``z = [x, v]``, ``aux = [V_S, A_f, F_B, F_V, m_eff, F_net]``, ``p`` the kernel's vector
(:data:`~suwave_analysis.models._kernels.IM_NAMES`) and ``P`` the effect's values in ``PARAMS`` order.
Sensor effects transform the accelerometer's specific force ``specific_force_mps2`` [m/s^2] and never
change the dynamics. Time ``t`` is from entry.

Wetted area (ASSUMPTION, for skin friction): both faces of the wedge, ``S_w = 2 tan(phi) x^2``
(each face a triangle of height x and base x tan phi per side); for a cone the lateral area
``S_w = pi tan(theta) x^2 / cos(theta)``.

The class attributes ``diagnose_free``, ``null_values`` and ``category`` are read by ``compare.diagnose.catalogue``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Mapping

import numpy as np

from .. import _kernels as K
from ..params import Parameter
from ._filters import lowpass1, resonator2
from .base import Effect, register_effect

__all__ = ["SkinFriction", "CavityVentilation", "EntryAngle", "AccelBiasDrift", "AccelLowpass", "MountResonance"]


def _wetted_area(state: Any) -> float:
    """Wetted area [m^2]; the nose shape is told by ``3 V_S / (A_f x)``: 3/2 for a wedge, 1 for a cone."""
    x = max(state.x, 0.0)
    if x <= 0.0 or state.A_f <= 0.0:
        return 0.0
    v = state.params
    if 3.0 * state.V_S / (state.A_f * x) < 1.25:  # cone: lateral area = A_f / sin(theta)
        return state.A_f / math.sin(v["cone_half_angle"])
    return 2.0 * math.tan(v["phi"]) * x * x


def _skin_friction_jit(t, z, aux, p, P, latched, Q, M):
    """P = (C_f,): F = -1/2 rho C_f S_w(x) |v| v while x > 0 (S_w as :func:`_wetted_area`)."""
    x = z[0]
    if x <= 0.0:
        return
    V_S = aux[0]
    A_f = aux[1]
    if A_f <= 0.0:
        return
    if 3.0 * V_S / (A_f * x) < 1.25:  # cone
        S_w = A_f / math.sin(p[K.IM_CONE])
    else:
        S_w = 2.0 * math.tan(p[K.IM_PHI]) * x * x
    v = z[1]
    Q[0] += -0.5 * p[K.IM_RHO] * P[0] * S_w * abs(v) * v


@register_effect("impact")
class SkinFriction(Effect):
    """Skin friction on the wetted faces: a drag proportional to wetted area times velocity squared.

    ``F = -1/2 rho C_f S_w(x) |v| v`` with ``S_w = 2 tan(phi) x^2`` [m^2] (wedge) and ``C_f`` [1] the
    friction coefficient (turbulent flat plate ~0.003).
    """

    name = "skin_friction"
    category: ClassVar[str] = "hydrodynamic"
    equation = "F = -1/2 rho C_f S_w(x) |v| v,  S_w = 2 tan(phi) x^2"
    PARAMS = (Parameter("C_f", 0.003, "1", 0.0, 0.2, doc="skin-friction coefficient of the wetted faces"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("C_f",)
    null_values: ClassVar[dict[str, float]] = {"C_f": 0.0}

    jit = staticmethod(_skin_friction_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> float:
        if state.x <= 0.0:
            return 0.0
        rho = state.params.get("rho", 1000.0)
        return -0.5 * rho * p["C_f"] * _wetted_area(state) * abs(state.v) * state.v


def _cavity_jit(t, z, aux, p, P, latched, Q, M):
    """P = (kappa, v_c): F = kappa |F_B| v^2 / (v^2 + v_c^2) while x > 0."""
    if z[0] <= 0.0:
        return
    v2 = z[1] * z[1]
    Q[0] += P[0] * abs(aux[2]) * v2 / (v2 + P[1] ** 2)


@register_effect("impact")
class CavityVentilation(Effect):
    """Ventilation: an air cavity trails the nose at speed and the buoyancy it displaces is lost.

    ``F = +kappa F_B v^2 / (v^2 + v_c^2)`` (less upward buoyancy, so positive into the water), with
    ``kappa`` [1] the fraction of buoyancy lost in a fully ventilated entry and ``v_c`` [m/s] the speed
    below which the cavity closes.
    """

    name = "cavity"
    category: ClassVar[str] = "hydrodynamic"
    equation = "F = kappa F_B v^2/(v^2 + v_c^2)"
    PARAMS = (Parameter("kappa", 0.3, "1", -0.5, 1.0, doc="fraction of buoyancy lost to the ventilated cavity"),
              Parameter("v_c", 3.0, "m/s", 0.1, 20.0, vary=False, doc="speed below which the cavity closes"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("kappa",)
    null_values: ClassVar[dict[str, float]] = {"kappa": 0.0}

    jit = staticmethod(_cavity_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> float:
        if state.x <= 0.0:
            return 0.0
        v2 = state.v * state.v
        return p["kappa"] * abs(state.F_B) * v2 / (v2 + p["v_c"] ** 2)


@register_effect("impact")
class EntryAngle(Effect):
    """Entry-angle misalignment: the accelerometer axis is tilted by beta from the dive axis.

    ``f_meas = f cos(beta)`` (SENSOR; ``beta`` [rad]): the whole trace scales by the cosine.
    """

    name = "entry_angle"
    sensor = True
    category: ClassVar[str] = "sensor"
    equation = "f_meas = f cos(beta)"
    PARAMS = (Parameter("beta", math.radians(12.0), "rad", -math.radians(60.0), math.radians(60.0),
                        doc="tilt of the sensing axis from the dive axis"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("beta",)
    null_values: ClassVar[dict[str, float]] = {"beta": 0.0}
    diagnose_start: ClassVar[dict[str, float]] = {"beta": math.radians(8.0)}  # cos has no slope at 0

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        return result.replace(specific_force_mps2=np.asarray(result.specific_force_mps2) * math.cos(p["beta"]))


@register_effect("impact")
class AccelBiasDrift(Effect):
    """Accelerometer bias drift: the offset grows linearly after entry (thermal shock, charge drift).

    ``f_meas = f + b_1 t`` (SENSOR; ``b_1`` [m/s^3], t from entry).
    """

    name = "bias_drift"
    sensor = True
    category: ClassVar[str] = "sensor"
    equation = "f_meas = f + b_1 t"
    PARAMS = (Parameter("b_1", 2.0, "m/s^3", -500.0, 500.0, doc="drift rate of the accelerometer bias"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("b_1",)
    null_values: ClassVar[dict[str, float]] = {"b_1": 0.0}

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        t = np.asarray(result.t_s, float)
        return result.replace(specific_force_mps2=np.asarray(result.specific_force_mps2) + p["b_1"] * np.maximum(t, 0.0))


@register_effect("impact")
class AccelLowpass(Effect):
    """The accelerometer's anti-alias filter: a first-order lag ``tau_s`` smooths and delays the peak.

    ``tau_s df_meas/dt + f_meas = f`` (SENSOR; ``tau_s`` [s]; a 100 Hz cutoff is 1.6 ms).
    """

    name = "accel_lowpass"
    sensor = True
    category: ClassVar[str] = "sensor"
    equation = "tau_s df_m/dt + f_m = f"
    PARAMS = (Parameter("tau_s", 0.004, "s", 0.0, 0.1, doc="time constant of the anti-alias low-pass"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("tau_s",)
    null_values: ClassVar[dict[str, float]] = {"tau_s": 0.0}

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        f = np.asarray(result.specific_force_mps2, float)
        return result.replace(specific_force_mps2=lowpass1(result.t_s, f, p["tau_s"]))


@register_effect("impact")
class MountResonance(Effect):
    """Mount compliance: the sensor sits on a lightly damped mount that rings at f_n after the impact.

    ``f_meas = f + g (y - f)``, ``y'' + 2 zeta w y' + w^2 y = w^2 f``, ``w = 2 pi f_n``; ``g`` [1] how
    much of the mount's motion is sensed, ``f_n`` [Hz], ``zeta`` [1] (SENSOR).
    """

    name = "mount_resonance"
    sensor = True
    category: ClassVar[str] = "sensor"
    equation = "f_m = f + g (H_2(f_n, zeta) f - f)"
    PARAMS = (Parameter("g", 1.0, "1", -0.5, 3.0, doc="fraction of the mount's motion the sensor sees"),
              Parameter("f_n", 80.0, "Hz", 10.0, 250.0, doc="natural frequency of the sensor mount"),
              Parameter("zeta", 0.08, "1", 0.005, 0.3, doc="damping ratio of the mount (a lightly damped mode)"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("g", "f_n")
    null_values: ClassVar[dict[str, float | None]] = {"g": 0.0, "f_n": None}
    #: the fit sticks near its start frequency: spread starts (and the residual's spectral peaks)
    diagnose_multistart: ClassVar[dict[str, tuple[float, float]]] = {"f_n": (10.0, 250.0)}

    def measure(self, result: Any, p: Mapping[str, float]) -> Any:
        f = np.asarray(result.specific_force_mps2, float)
        y = resonator2(result.t_s, f, p["f_n"], p["zeta"])
        return result.replace(specific_force_mps2=f + p["g"] * (y - f))
