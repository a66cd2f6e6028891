"""The default marker set of docs/model.md §6: where the Vicon markers sit on the wing and the body.

Foundation (like :mod:`~suwave_analysis.units`): the takeoff model builds its
:data:`~suwave_analysis.models.takeoff.DEFAULT_MARKERS` from it, and the sidecar/campaign resolution of
:mod:`~suwave_analysis.ingest` completes partial ``[markers.NAME]`` tables with it, so it lives below both.

>>> DEFAULT_MARKERS["W1"]["u_mm"]
-30.0
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, Mapping

__all__ = ["DEFAULT_MARKERS"]

#: docs/model.md §6 default marker set: name -> body, u_mm, v_mm, z_mm (body-frame positions, mm)
DEFAULT_MARKERS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    "W1": MappingProxyType({"body": "W", "u_mm": -30.0, "v_mm": 12.0, "z_mm": 0.0}),
    "W2": MappingProxyType({"body": "W", "u_mm": -280.0, "v_mm": 12.0, "z_mm": 220.0}),
    "W3": MappingProxyType({"body": "W", "u_mm": -280.0, "v_mm": 12.0, "z_mm": -220.0}),
    "B1": MappingProxyType({"body": "B", "u_mm": 15.0, "v_mm": 30.0, "z_mm": 0.0}),
    "B2": MappingProxyType({"body": "B", "u_mm": 15.0, "v_mm": -30.0, "z_mm": 0.0}),
    "B3": MappingProxyType({"body": "B", "u_mm": -120.0, "v_mm": 30.0, "z_mm": 15.0}),
})
