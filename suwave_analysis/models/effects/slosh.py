"""``slosh``: the lifted water P moves along the body on a damped spring (extra DOF, docs/model.md §5)."""

from __future__ import annotations

from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["Slosh"]


@register_effect("takeoff")
class Slosh(Effect):
    """Sloshing of the lifted water: P gets its own coordinate s along the body.

    r_P = −(L_P + s) x̂B; the restoring force on s is −m_P (ω_s² s + 2 ζ_s ω_s ṡ), ω_s = 2π f_s. The
    s-row of the equations is written per unit mass (s̈ − x̂B·a_Wo-terms = g sinθB + (L_P+s)θ̇B² −
    ω_s² s − 2ζ_s ω_s ṡ) so it stays well posed while m_P → 0. Physically: the water column lifted
    inside the body is not rigidly attached; it lags and oscillates as the body pitches.
    Compiled (fast path); the state gains ``s`` and ``sd``.
    """

    name = "slosh"
    kernel = "slosh"
    equation = "r_P = -(L_P + s) xB; s-force = -m_P (w_s^2 s + 2 zeta_s w_s s'), w_s = 2 pi f_s"
    PARAMS = (
        Parameter("f_s", 4.0, "Hz", 0.05, 100.0, doc="slosh natural frequency", source="docs/model.md §5"),
        Parameter("zeta_s", 0.15, "1", 0.0, 5.0, doc="slosh damping ratio", source="docs/model.md §5"),
    )
