"""Thrust step model (docs/model.md §1): a first-order response to a full-throttle step.

    T(t) = 0                                  for t < t0
    T(t) = T_ss (1 - exp(-(t - t0)/tau))      for t >= t0

Time is measured from the step command.

>>> round(float(thrust_step(0.2, 8.5, 0.1, 0.05)), 5)
6.60339
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from ..errors import ModelError
from .base import Model, SimulationResult
from .params import Parameter, Parameters

__all__ = ["thrust_step", "thrust_params", "ThrustModel", "ThrustResult"]


def thrust_step(t: Any, T_ss: float, tau: float, t0: float) -> np.ndarray:
    """Thrust [N] at times ``t`` [s, from the command] of a first-order step.

    Parameters
    ----------
    t : float or array_like
        Time from the full-throttle command [s].
    T_ss : float
        Steady thrust [N].
    tau : float
        Time constant [s] (> 0).
    t0 : float
        Onset latency [s].

    Returns
    -------
    ndarray
        Thrust [N], same shape as ``t`` (0-d for a scalar).
    """
    if not tau > 0:
        raise ModelError(f"thrust_step: tau must be > 0 s, found {tau!r}")
    t = np.asarray(t, dtype=float)
    dt = t - t0
    return np.where(dt >= 0.0, T_ss * -np.expm1(-np.maximum(dt, 0.0) / tau), 0.0)


def thrust_params() -> Parameters:
    """T_ss, tau, t0 of docs/model.md §1.1 (shared by the thrust and takeoff models)."""
    return Parameters([
        Parameter("T_ss", 8.5, "N", 0.0, 100.0, doc="steady-state full-throttle thrust",
                  source="ASSUMPTION (docs/model.md §1.1)"),
        Parameter("tau", 0.10, "s", 1e-4, 5.0, doc="first-order spin-up time constant",
                  source="ASSUMPTION (docs/model.md §1.1)"),
        Parameter("t0", 0.05, "s", -0.1, 0.5, doc="ESC/motor onset latency after the command",
                  source="ASSUMPTION (docs/model.md §1.1)"),
    ])


@dataclass(frozen=True)
class ThrustResult(SimulationResult):
    """Simulated thrust: ``t_s`` [s from the command] and ``thrust_N`` [N]."""

    t_s: np.ndarray
    thrust_N: np.ndarray
    params: dict = field(default_factory=dict)
    effects: tuple = ()

    _signals: ClassVar[dict[str, str]] = {"thrust_N": "thrust_N"}

    def replace(self, **changes: Any) -> "ThrustResult":
        """A copy with ``changes`` applied (field name -> value)."""
        return replace(self, **changes)

    def summary(self) -> dict[str, Any]:
        T = np.asarray(self.thrust_N)
        return {"T_ss": self.params.get("T_ss"), "tau": self.params.get("tau"), "t0": self.params.get("t0"),
                "thrust_final_N": float(T[-1]) if T.size else None,
                "params": dict(self.params), "effects": list(self.effects)}


class ThrustModel(Model):
    """The thrust step of docs/model.md §1 plus effects (``dead_time``, ...).

    >>> m = ThrustModel()
    >>> r = m.simulate(None, np.array([0.0, 0.2]))
    >>> [round(float(v), 5) for v in r.thrust_N]
    [0.0, 6.60339]
    """

    kind: ClassVar[str] = "thrust"

    def base_params(self) -> Parameters:
        """The thrust model's parameters (docs/model.md §1), before effects."""
        return thrust_params()

    def simulate(self, params: Any = None, t: Any = None) -> ThrustResult:
        """Thrust at times ``t`` [s from the command]; default 0…1 s every 1 ms."""
        values = self.resolve(params)
        t = np.linspace(0.0, 1.0, 1001) if t is None else np.atleast_1d(np.asarray(t, dtype=float))
        T = thrust_step(t, values["T_ss"], values["tau"], values["t0"])
        for eff in self.effects:
            extra = eff.forces(_ThrustState(t, T, values), eff.local(values))
            if extra is not None:
                T = T + np.asarray(extra, dtype=float)
        res = ThrustResult(t, T, values, tuple(e.name for e in self.effects))
        for eff in self.effects:
            res = eff.measure(res, eff.local(values))
        return res


@dataclass(frozen=True)
class _ThrustState:
    """What a thrust effect's ``forces`` hook sees: times, base thrust and all values."""

    t: np.ndarray
    thrust: np.ndarray
    params: dict
