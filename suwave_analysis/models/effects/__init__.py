"""Effects: physical and sensor effects a base model lacks, composed with ``model + effect``.

See :mod:`suwave_analysis.models.effects.base` for the API. Built-in effect modules are listed in
:data:`~suwave_analysis.models.effects.base.BUILTIN_MODULES`; adding one is adding its module name
there (each module registers its classes with ``@register_effect(kind)``).
"""

from __future__ import annotations

from .base import BUILTIN_MODULES, ENTRY_POINT_GROUP, Effect, catalogue, load_effect, register_effect

__all__ = ["Effect", "register_effect", "catalogue", "load_effect", "ENTRY_POINT_GROUP", "BUILTIN_MODULES"]
