"""Takeoff effects beyond the seed (``wing_aero``, ``water_inertia``, ``slosh``): hinge, water and air.

Each effect adds generalised forces on (x, y, qW, qB, s) through its ``jit`` hook, a scalar function
that numba compiles (``docs/models.md``, "Fast path for any effect"), so the model keeps the compiled
integrator (the reference path calls the same function uncompiled). The ``forces`` method beside it is
the same force written with :class:`~suwave_analysis.models.takeoff.TakeoffState` (``point_force(F, r,
body)``, ``velocity(r, body)``): the readable form, which ``tests/models/test_effects_jit.py`` checks
the hook against. The model never calls it (a ``jit`` hook takes precedence).

Index conventions of the hooks: ``z = [x, y, qW, qB, s, xd, yd, qWd, qBd, sd]``; ``aux`` in the order
of :data:`~suwave_analysis.models._kernels.AUX_NAMES` (``aux[0]`` thetaB, ``aux[1]`` L_I, ``aux[4]`` T,
``aux[5]`` y_S, ``aux[14:16]`` r_c, ``aux[16:18]`` r_S); ``p`` the kernel's parameter vector
(:data:`~suwave_analysis.models._kernels.TK_NAMES`); ``P`` the effect's values in ``PARAMS`` order. A
force F at r (from Wo, N frame) on body W adds (Fx, Fy, -r_y Fx + r_x Fy) to (x, y, qW), on body B
also the last term to qB.

Hinge torques act on the qB coordinate only (an internal W-B torque) and vanish once latched.
The class attributes ``diagnose_free``, ``null_values`` and ``category`` are read by ``compare.diagnose.catalogue``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Mapping

import numpy as np
from numba import njit

from .. import _kernels as K
from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["HingeViscous", "HingeCoulomb", "HingeSpring", "WingSuction", "BodySurfaceDrag",
           "ThrustNearWater", "BodyDragAir"]

RHO_AIR = 1.225


@njit(cache=True)
def _add_body_force(rx: float, ry: float, Fx: float, Fy: float, Q: np.ndarray) -> None:
    """Add a force (Fx, Fy) at r = (rx, ry) from Wo on body B to the generalised forces (x, y, qW, qB)."""
    tq = -ry * Fx + rx * Fy
    Q[0] += Fx
    Q[1] += Fy
    Q[2] += tq
    Q[3] += tq


@njit(cache=True)
def _body_quadratic_drag(z: np.ndarray, rx: float, ry: float, k: float, Q: np.ndarray) -> None:
    """Add F = -k |v| v at the body-fixed point r = (rx, ry) of B, v its velocity."""
    w = z[7] + z[8]  # the body's angular rate
    vx = z[5] - ry * w
    vy = z[6] + rx * w
    cs = -k * math.hypot(vx, vy)
    _add_body_force(rx, ry, cs * vx, cs * vy, Q)


def _hinge(state: Any, torque: float) -> np.ndarray:
    Q = np.zeros(5)
    if not state.latched:
        Q[3] = torque
    return Q


def _hinge_viscous_jit(t, z, aux, p, P, latched, Q, M):
    """P = (c_h,): Q_qB += -c_h qBd until the latch."""
    if latched == 0:
        Q[3] += -P[0] * z[8]


@register_effect("takeoff")
class HingeViscous(Effect):
    """Viscous friction in the wing-body hinge: a torque opposing the hinge rate.

    ``Q_qB = -c_h dqB/dt`` (``c_h`` [N m s/rad]) until the latch.
    """

    name = "hinge_viscous"
    category: ClassVar[str] = "mechanical"
    equation = "Q_qB = -c_h qB_dot"
    PARAMS = (Parameter("c_h", 0.0005, "N*m*s/rad", -0.05, 0.2, doc="viscous friction coefficient of the hinge"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("c_h",)
    null_values: ClassVar[dict[str, float]] = {"c_h": 0.0}

    jit = staticmethod(_hinge_viscous_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        return _hinge(state, -p["c_h"] * state.qd[3])


def _hinge_coulomb_jit(t, z, aux, p, P, latched, Q, M):
    """P = (tau_c, w_eps): Q_qB += -tau_c tanh(qBd / w_eps) until the latch."""
    if latched == 0:
        Q[3] += -P[0] * math.tanh(z[8] / P[1])


@register_effect("takeoff")
class HingeCoulomb(Effect):
    """Dry (Coulomb) friction in the hinge: a constant torque against the direction of the hinge rate.

    ``Q_qB = -tau_c tanh(qB_dot / w_eps)`` (``tau_c`` [N m]; ``w_eps`` [rad/s] smooths the sign).
    """

    name = "hinge_coulomb"
    category: ClassVar[str] = "mechanical"
    equation = "Q_qB = -tau_c tanh(qB_dot / w_eps)"
    PARAMS = (Parameter("tau_c", 0.002, "N*m", -0.2, 0.5, doc="Coulomb friction torque of the hinge"),
              Parameter("w_eps", 0.5, "rad/s", 1e-3, 10.0, vary=False, doc="rate that smooths sign(qB_dot)"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("tau_c",)
    null_values: ClassVar[dict[str, float]] = {"tau_c": 0.0}

    jit = staticmethod(_hinge_coulomb_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        return _hinge(state, -p["tau_c"] * math.tanh(state.qd[3] / p["w_eps"]))


def _hinge_spring_jit(t, z, aux, p, P, latched, Q, M):
    """P = (k_h, qB_0): Q_qB += -k_h (qB - qB_0) until the latch."""
    if latched == 0:
        Q[3] += -P[0] * (z[3] - P[1])


@register_effect("takeoff")
class HingeSpring(Effect):
    """A spring in the hinge (cables, a return spring): a torque pulling the body back to hanging.

    ``Q_qB = -k_h (qB - qB_0)`` with ``qB_0 = 90 deg`` (the body hanging below the wing); ``k_h``
    [N m/rad].
    """

    name = "hinge_spring"
    category: ClassVar[str] = "mechanical"
    equation = "Q_qB = -k_h (qB - qB_0)"
    PARAMS = (Parameter("k_h", 0.005, "N*m/rad", -0.5, 2.0, doc="stiffness of the hinge spring"),
              Parameter("qB_0", math.pi / 2, "rad", -math.pi, math.pi, vary=False, doc="rest angle of the spring"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("k_h",)
    null_values: ClassVar[dict[str, float]] = {"k_h": 0.0}

    jit = staticmethod(_hinge_spring_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        return _hinge(state, -p["k_h"] * (state.q[3] - p["qB_0"]))


def _wing_suction_jit(t, z, aux, p, P, latched, Q, M):
    """P = (c_s,): F = (0, -c_s max(0, ydot_S)) at r_S on W while y_S < 0."""
    if aux[5] >= 0.0:
        return
    rSx = aux[16]
    ydS = z[6] + z[7] * rSx  # the tip's vertical velocity (the W point at r_S)
    Fy = -P[0] * max(0.0, ydS)
    Q[1] += Fy
    Q[2] += rSx * Fy


@register_effect("takeoff")
class WingSuction(Effect):
    """Suction/adhesion at the wing-tip trailing edge: the water resists the tip leaving it.

    While W_S is wet (``y_S < 0``) and rising: ``F = -c_s max(0, ydot_S) yN`` at W_S on the wing
    (``c_s`` [N s/m]); the base contact model's max(0, .) forbids any pull.
    """

    name = "wing_suction"
    category: ClassVar[str] = "hydrodynamic"
    equation = "F = -c_s max(0, ydot_S) yN at W_S while y_S < 0"
    PARAMS = (Parameter("c_s", 10.0, "N*s/m", -5.0, 50.0, doc="suction damping of the wet wing tip"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("c_s",)
    null_values: ClassVar[dict[str, float]] = {"c_s": 0.0}

    jit = staticmethod(_wing_suction_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray | None:
        if state.y_S >= 0.0:
            return None
        v = state.velocity(state.r_S, "W")
        return state.point_force((0.0, -p["c_s"] * max(0.0, float(v[1]))), state.r_S, "W")


def _surface_drag_jit(t, z, aux, p, P, latched, Q, M):
    """P = (c_w,): F = -c_w |v_c| v_c at r_c on B while 0 < L_I < L_BS."""
    LI = aux[1]
    if not (0.0 < LI < p[K.L_BS]):
        return
    _body_quadratic_drag(z, aux[14], aux[15], P[0], Q)


@register_effect("takeoff")
class BodySurfaceDrag(Effect):
    """Wave and surface-tension drag on the body where it pierces the surface.

    ``F = -c_w |v_c| v_c`` at the immersed centre r_c while the body is partly immersed
    (``0 < L_I < L_BS``); ``c_w`` [kg/m] lumps wave-making and meniscus drag.
    """

    name = "surface_drag"
    category: ClassVar[str] = "hydrodynamic"
    equation = "F = -c_w |v_c| v_c at r_c while 0 < L_I < L_BS"
    PARAMS = (Parameter("c_w", 0.5, "kg/m", -5.0, 50.0, doc="wave/surface-tension drag coefficient"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("c_w",)
    null_values: ClassVar[dict[str, float]] = {"c_w": 0.0}

    jit = staticmethod(_surface_drag_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray | None:
        L_BS = state.params["L_BS"]
        if not (0.0 < state.L_I < L_BS):
            return None
        v = state.velocity(state.r_c, "B")
        return state.point_force(-p["c_w"] * float(np.hypot(*v)) * v, state.r_c, "B")


def _thrust_near_water_jit(t, z, aux, p, P, latched, Q, M):
    """P = (eps, h_0): F = eps exp(-h/h_0) T (cos, sin)(thetaB + qC) at B_M = L_BM xB on B."""
    th = aux[0]
    rMx = p[K.L_BM] * math.cos(th)
    rMy = p[K.L_BM] * math.sin(th)
    h = max(0.0, z[1] + rMy)
    ang = th + p[K.QC]
    dT = P[0] * math.exp(-h / P[1]) * aux[4]
    _add_body_force(rMx, rMy, dT * math.cos(ang), dT * math.sin(ang), Q)


@register_effect("takeoff")
class ThrustNearWater(Effect):
    """Thrust changes while the propeller is close to the water (ground effect > 0, spray/ingestion < 0).

    ``F = eps exp(-h / h_0) T (cos(thetaB + qC), sin(thetaB + qC))`` at B_M, with h the height of the
    propeller B_M above the surface (h < 0 counts as 0); ``eps`` [1], ``h_0`` [m].
    """

    name = "thrust_near_water"
    category: ClassVar[str] = "aerodynamic"
    equation = "dT = eps exp(-h/h_0) T along the thrust line, h = height of B_M"
    PARAMS = (Parameter("eps", -0.15, "1", -1.0, 1.0, doc="fractional thrust change at the surface"),
              Parameter("h_0", 0.05, "m", 1e-3, 1.0, vary=False, doc="decay height of the change"))
    diagnose_free: ClassVar[tuple[str, ...]] = ("eps",)
    null_values: ClassVar[dict[str, float]] = {"eps": 0.0}

    jit = staticmethod(_thrust_near_water_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray:
        v = state.params
        xb, _ = state.unit("B")
        r_M = v["L_BM"] * xb
        h = max(0.0, float(state.q[1] + r_M[1]))
        ang = state.thetaB + v["qC"]
        F = p["eps"] * math.exp(-h / p["h_0"]) * state.T * np.array([math.cos(ang), math.sin(ang)])
        return state.point_force(F, r_M, "B")


def _body_drag_air_jit(t, z, aux, p, P, latched, Q, M):
    """P = (CdA,): F = -1/2 rho_air CdA |v_B| v_B at B_CM = -Lx_B xB + Ly_B yB on B while L_I = 0."""
    if aux[1] > 0.0:
        return
    th = aux[0]
    c = math.cos(th)
    s = math.sin(th)
    rx = -p[K.LX_B] * c - p[K.LY_B] * s
    ry = -p[K.LX_B] * s + p[K.LY_B] * c
    _body_quadratic_drag(z, rx, ry, 0.5 * RHO_AIR * P[0], Q)


@register_effect("takeoff")
class BodyDragAir(Effect):
    """Aerodynamic drag of the body pod once it is out of the water.

    ``F = -1/2 rho_air CdA |v_B| v_B`` at B_CM while ``L_I = 0`` (``CdA`` [m^2] drag area).
    """

    name = "body_drag_air"
    category: ClassVar[str] = "aerodynamic"
    equation = "F = -1/2 rho_air CdA |v_B| v_B at B_CM when out of the water"
    PARAMS = (Parameter("CdA", 0.01, "m^2", -0.1, 1.0, doc="drag area of the body in air"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("CdA",)
    null_values: ClassVar[dict[str, float]] = {"CdA": 0.0}

    jit = staticmethod(_body_drag_air_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray | None:
        if state.L_I > 0.0:
            return None
        v = state.params
        xb, yb = state.unit("B")
        r_B = -v["Lx_B"] * xb + v["Ly_B"] * yb
        vel = state.velocity(r_B, "B")
        return state.point_force(-0.5 * RHO_AIR * p["CdA"] * float(np.hypot(*vel)) * vel, r_B, "B")
