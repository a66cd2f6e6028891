"""``water_inertia``: inertia of the neutrally buoyant water inside the immersed body (docs/model.md §5)."""

from __future__ import annotations

from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["WaterInertia"]


@register_effect("takeoff")
class WaterInertia(Effect):
    """The water in the immersed part of the body moves with it: inertia without weight.

    A point mass m_in = χ (1 − η) ρ S_B L_I at the immersed centre r_c on B enters the mass matrix
    and the inertial (centripetal) bias terms but not gravity (it is neutrally buoyant). Physically:
    the paper names the added inertia of the water inside the body as a reason why the pre-latch
    angles differ from the measurements. Compiled (fast path).
    """

    name = "water_inertia"
    kernel = "water_inertia"
    equation = "m_in = chi (1 - eta) rho S_B L_I at r_c (on B), in M and bias terms, no weight"
    PARAMS = (
        Parameter("chi", 0.3, "1", 0.0, 3.0, doc="fraction of the inner water that moves with the body",
                  source="docs/model.md §5"),
    )
