"""The embedded physical models of docs/model.md §1–4 and their effects (§5).

* :mod:`.params`   — :class:`Parameter` / :class:`Parameters` (value, unit, bounds, vary, doc, source)
* :mod:`.base`     — :class:`Model` (parameters + effects composed with ``+``), :class:`SimulationResult`
* :mod:`.thrust`   — thrust step (§1): :func:`thrust_step`, :class:`ThrustModel`
* :mod:`.takeoff`  — planar two-body takeoff with water particle, latch and outcome (§2)
* :mod:`.impact`   — nose-first water impact, wedge or cone (§3)
* :mod:`.structure` — wing root stress and safety factor (§4)
* :mod:`.sweep`    — parameter sweeps and the acceptable range by bisection
* :mod:`.effects`  — the effect API, registry (:func:`catalogue`) and loader (:func:`load_effect`)

Models are pure: ``rhs(t, x, u, params)``-style kernels (:mod:`._kernels`) integrated either by a
compiled Dormand–Prince 5(4) (:mod:`._dopri`, the fast path) or by scipy's ``solve_ivp`` with the
same equations in Python (the reference path).

A model by kind name (``"takeoff"``) plus effects comes from the one factory,
:func:`suwave_analysis.kinds.registry.make_model`.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from .params import Parameter, Parameters

__all__ = ["Parameter", "Parameters", "Model", "SimulationResult", "ThrustModel", "thrust_step",
           "ImpactModel", "ImpactResult", "characteristic_points", "TakeoffModel", "TakeoffResult",
           "root_stress", "catalogue", "load_effect", "Effect", "register_effect"]

_LAZY = {
    "Model": ".base", "SimulationResult": ".base",
    "ThrustModel": ".thrust", "thrust_step": ".thrust",
    "ImpactModel": ".impact", "ImpactResult": ".impact", "characteristic_points": ".impact",
    "TakeoffModel": ".takeoff", "TakeoffResult": ".takeoff",
    "root_stress": ".structure",
    "catalogue": ".effects", "load_effect": ".effects", "Effect": ".effects", "register_effect": ".effects",
}


def __getattr__(name: str) -> Any:  # lazy: numba kernels compile/load only when a model is used
    if name in _LAZY:
        return getattr(import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
