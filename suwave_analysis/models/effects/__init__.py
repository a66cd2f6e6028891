"""Effects: physical and sensor effects a base model lacks, composed with ``model + effect``.

See :mod:`suwave_analysis.models.effects.base` for the API. Built-in effect modules are listed in
:data:`BUILTIN_MODULES`; adding one is adding its module name there (each module registers its
classes with ``@register_effect(kind)``).
"""

from __future__ import annotations

import importlib

from .base import ENTRY_POINT_GROUP, Effect, catalogue, load_effect, register_effect

__all__ = ["Effect", "register_effect", "catalogue", "load_effect", "ENTRY_POINT_GROUP", "BUILTIN_MODULES"]

#: modules under ``models/effects/`` imported by :func:`catalogue` (one line per module)
BUILTIN_MODULES: list[str] = [
    "wing_aero",
    "water_inertia",
    "slosh",
    "added_mass",
    "dead_time",
    # catalogue growth (diagnose area): one module per model kind and family
    "thrust_extra",
    "impact_extra",
    "takeoff_extra",
    "wing_skin_friction",  # righting model (docs/model.md §7 item 15)
]

_loaded = False


def _load_builtins() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for name in BUILTIN_MODULES:
        importlib.import_module(f"{__name__}.{name}")
