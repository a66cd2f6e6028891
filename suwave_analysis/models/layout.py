"""The array layout of the compiled kernels, public for effect terms written outside ``models``.

An effect hook or a discovered term compiled with numba reads the model's values from the parameter
array ``p`` by index (docs/model.md names in :data:`TK_NAMES` / :data:`IM_NAMES` order) and the derived
signals from ``aux`` (:data:`AUX_NAMES`). The indices are defined once in the kernels (a private module
of ``models``); this module is their public face. :func:`add_body_force` adds a force applied at a
point of the body to the generalised forces ``Q`` of the takeoff kernel.

>>> TK_NAMES[QC], IM_NAMES[IM_M]
('qC', 'm')
"""

from __future__ import annotations

from ._kernels import AUX_NAMES, EFFECT_SIG, IM_M, IM_NAMES, L_BM, N_AUX, QC, T0, T_SS, TAU, TK_NAMES
from .effects.takeoff_extra import add_body_force

__all__ = ["TK_NAMES", "IM_NAMES", "AUX_NAMES", "N_AUX", "QC", "L_BM", "IM_M", "T_SS", "TAU", "T0", "EFFECT_SIG",
           "add_body_force"]
