"""``added_mass``: hydrodynamic added mass growing with depth in a dive (docs/model.md §5)."""

from __future__ import annotations

from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["AddedMass"]


@register_effect("impact")
class AddedMass(Effect):
    """Added mass m_a = μ_a x of the water set in motion by the entering wing.

    (m + μ_a x) d²x/dt² = m g − F_B − F_V − μ_a |v| v: the momentum given to an added mass that has
    no weight. Physically: the wing accelerates the water around it, which brakes it beyond the
    buoyancy and drag terms of Eq. 12, most at entry. Compiled (fast path).
    """

    name = "added_mass"
    kernel = "added_mass"
    equation = "(m + mu_a x) x'' = m g - F_B - F_V - mu_a |v| v"
    PARAMS = (
        Parameter("mu_a", 0.3, "kg/m", 0.0, 100.0, doc="added mass per submerged length", source="docs/model.md §5"),
    )
