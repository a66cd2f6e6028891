"""``wing_aero``: aerodynamic normal force (and optional pitching couple) on the wing (docs/model.md §5)."""

from __future__ import annotations


from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["WingAero"]


@register_effect("takeoff")
class WingAero(Effect):
    """Flat-plate aerodynamics of the wing: the base takeoff model flies in a vacuum.

    At r_A = −L_AC x̂W (on W), with v_A the velocity of that point:
    F = −ρ_air A_W |v_A| (v_A·ŷW) ŷW (Eqs. 6–7 in air, a pure normal force), plus a pitching couple
    ½ ρ_air |v_A|² A_W c̄ C_m0 on qW. Physically: the wing's lift and drag damp the post-latch
    pitching and are what the paper says makes the simulation diverge after ~1 s without them.
    Compiled (fast path).
    """

    name = "wing_aero"
    kernel = "wing_aero"
    equation = "F = -rho_air A_W |v_A| (v_A.yW) yW at r_A = -L_AC xW; M = 0.5 rho_air |v_A|^2 A_W c_bar C_m0"
    PARAMS = (
        Parameter("A_W", 0.12, "m^2", 0.0, 2.0, doc="wing planform area", source="docs/model.md §5"),
        Parameter("L_AC", 0.17, "m", 0.0, 1.0, doc="aerodynamic centre aft of Wo", source="docs/model.md §5"),
        Parameter("rho_air", 1.225, "kg/m^3", 0.0, 2.0, vary=False, doc="air density", source="docs/model.md §5"),
        Parameter("c_bar", 0.2, "m", 0.0, 2.0, vary=False, doc="mean aerodynamic chord", source="docs/model.md §5"),
        Parameter("C_m0", 0.0, "1", -1.0, 1.0, doc="pitching-moment coefficient (nose up > 0)",
                  source="docs/model.md §5"),
    )
