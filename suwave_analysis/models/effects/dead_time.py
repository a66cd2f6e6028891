"""``dead_time``: extra ESC/motor start-up latency of the thrust (docs/model.md §5)."""

from __future__ import annotations

from ..params import Parameter
from .base import Effect, register_effect

__all__ = ["DeadTime"]


@register_effect("thrust")
class DeadTime(Effect):
    """A pure delay beyond the fitted onset: t0 → t0 + Δt.

    Physically: sensorless ESCs need a start-up sequence before the motor spins, so the thrust of
    a real step starts later than a first-order model with the nominal onset predicts. Also
    applies to the takeoff model (its thrust uses the same t0).
    """

    name = "dead_time"
    kinds = ("thrust", "takeoff")
    equation = "t0 -> t0 + dt"
    PARAMS = (
        Parameter("dt", 0.03, "s", -0.5, 1.0, doc="extra onset delay", source="docs/model.md §5"),
    )

    def adjust(self, values: dict[str, float]) -> dict[str, float]:
        values["t0"] = values["t0"] + values[f"{self.name}.dt"]
        return values
