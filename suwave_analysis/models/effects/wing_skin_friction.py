"""``wing_skin_friction``: skin friction of the wetted wing (docs/model.md §7 item 15), righting model."""

from __future__ import annotations

import math
from typing import Any, ClassVar, Mapping

import numpy as np

from .. import _kernels as K
from .. import _righting_kernels as R
from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["WingSkinFriction"]


def _wing_skin_friction_jit(t, z, aux, p, P, latched, Q, M):
    """P = (C_f,): F = -½ ρ C_f w_W ℓ_wet |v_t| v_t x̂W on W (along the chord: no moment about Wo)."""
    lw = aux[R.A_LWET]
    if lw <= 0.0:
        return
    c = math.cos(z[2])
    s = math.sin(z[2])
    vt = z[5] * c + z[6] * s
    F = -0.5 * p[K.RHO] * P[0] * p[R.W_W] * lw * abs(vt) * vt
    Q[0] += F * c
    Q[1] += F * s


@register_effect("righting")
class WingSkinFriction(Effect):
    """Skin friction of the wetted wing: Eqs. 6–7 give no force on a plate sliding along itself.

    ``F = −½ ρ C_f w_W ℓ_wet |v_t| v_t x̂W`` on the wing, with ℓ_wet the wetted chord length of
    docs/model.md §8.2 and v_t the chord-wise velocity (the same at every station). The force acts
    along the chord line, so it has no moment about Wo. Physically: a righted, floating vehicle
    without it keeps its horizontal speed (0.84 m/s in §8.8); with C_f ≈ 0.005–0.01 it slows down.
    Compiled (fast path).
    """

    name = "wing_skin_friction"
    category: ClassVar[str] = "hydrodynamic"
    equation = "F = -0.5 rho C_f w_W l_wet |v_t| v_t xW on W (l_wet: wetted chord, v_t: chord-wise speed)"
    PARAMS = (Parameter("C_f", 0.0075, "1", 0.0, 0.1, doc="skin-friction coefficient of the wetted wing",
                        source="docs/model.md §7 item 15"),)
    diagnose_free: ClassVar[tuple[str, ...]] = ("C_f",)
    null_values: ClassVar[dict[str, float]] = {"C_f": 0.0}

    jit = staticmethod(_wing_skin_friction_jit)

    def forces(self, state: Any, p: Mapping[str, float]) -> np.ndarray | None:
        """The same force from a :class:`~suwave_analysis.models.righting.RightingState` (readable form)."""
        aux_lw = float(state.l_wet)
        if aux_lw <= 0.0:
            return None
        xW, _ = state.unit("W")
        vt = float(np.dot(state.qd[:2], xW))
        F = -0.5 * state.params["rho"] * p["C_f"] * state.params["w_W"] * aux_lw * abs(vt) * vt
        return state.point_force(F * xW, (0.0, 0.0), "W")
