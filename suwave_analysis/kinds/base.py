"""Measurement models: how a model's simulation becomes what a sensor of one trial measured.

A :class:`Measurement` is one trial (or one drop table of a multi-drop file) seen through its sensor:

* the measured channels on one time base ``t_s`` (the file's clock, inside the comparison window),
  gaps as NaN (missing data, never zeros), each with its noise floor σ estimated from the data;
* the per-trial NUISANCE parameters a user would fit (time offsets, biases, frame offsets), with
  starting values estimated from the data and where each came from;
* ``predict(model_values, nuisance_values)``: the predicted channels at ``t_s``;
* ``signals(...)``: the model's states, inputs and derived signals at ``t_s`` (for residual regression);
* ``events(...)`` and ``phases(...)``: event errors and the physical phases of docs/model.md.

Subclasses live in the kind modules (``kinds.thrust``, ...), whose ``KIND`` names them
(:mod:`.registry`); :func:`build_measurements` picks them. Simulations are cached on identical parameter vectors, so a
change of a nuisance parameter alone (a time offset, a bias) never re-simulates.
"""

from __future__ import annotations

import copy
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Mapping, Sequence

import numpy as np

from ..errors import FitError, SuwaveError
from ..ingest.campaign import Trial
from ..models.params import Parameter, Parameters
from ..signals.noise import noise_floor, noise_floor_dof
from .registry import kind_of

__all__ = ["Phase", "event_error", "config_values", "LibraryTerm", "DirectLibrary", "finite_gradient", "ChannelData", "Measurement", "build_measurements", "model_kind", "rebind"]


@dataclass(frozen=True)
class Phase:
    """A named time range [s, in the file's clock]."""

    name: str
    t_start_s: float
    t_end_s: float

    def to_dict(self) -> dict[str, Any]:
        """The phase as a JSON-ready dict."""
        return {"phase": self.name, "t_start_s": self.t_start_s, "t_end_s": self.t_end_s}


def event_error(name: str, measured: float | None, predicted: float | None, unit: str) -> dict[str, Any]:
    """One event compared: ``{"event", "measured", "predicted", "error", "unit"}`` (error = predicted − measured).

    Missing values (None or NaN) give ``error = None``.
    """
    def _f(v: float | None) -> float | None:
        return None if v is None or not np.isfinite(v) else float(v)

    m, p = _f(measured), _f(predicted)
    return {"event": name, "measured": m, "predicted": p,
            "error": None if m is None or p is None else p - m, "unit": unit}


@dataclass(frozen=True)
class LibraryTerm:
    """A candidate term of direct discovery (``compare.discover``): what it depends on, in words, its unit."""

    depends_on: str
    words: str
    unit: str


@dataclass(frozen=True)
class DirectLibrary:
    """How a kind whose measured channel is a force is searched for a missing term (``compare.discover.direct``).

    Attributes
    ----------
    terms : mapping of str to LibraryTerm
        The library's candidate terms, by key.
    columns : callable
        ``columns(t_s, signals, keys=None) -> {key: column}``: each term (or only ``keys``) evaluated on the
        model's signals (``kinds.basis.direct_library`` builds them from the declared basis).
    result_signals : callable
        ``result_signals(simulation_result) -> signals`` for :attr:`columns`.
    measured_signals : callable
        ``measured_signals(get) -> signals``, ``get(name)`` a comparison's signal (zeros when absent); the
        key ``"chan"`` is the predicted measured channel.
    channel : str
        The simulation result's attribute the terms are added to (``"thrust_N"``).
    """

    terms: Mapping[str, LibraryTerm]
    columns: Callable[..., dict[str, np.ndarray]]
    result_signals: Callable[[Any], dict[str, np.ndarray]]
    measured_signals: Callable[[Callable[[str], np.ndarray]], dict[str, np.ndarray]]
    channel: str


def finite_gradient(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``dy/dt`` over the finite samples of ``y`` (NaN elsewhere, all NaN with fewer than three)."""
    out = np.full_like(np.asarray(y, float), np.nan)
    ok = np.isfinite(y)
    if ok.sum() >= 3:
        out[ok] = np.gradient(np.asarray(y, float)[ok], np.asarray(t, float)[ok])
    return out


@dataclass(frozen=True)
class ChannelData:
    """One measured channel on its measurement's time base.

    Attributes
    ----------
    name : str
        ``"thrust"``, ``"specific_force"``, ``"B1.x"`` ...
    y : ndarray
        Measured values (NaN = gap), SI.
    sigma : float
        Noise floor (standard deviation of the measurement noise), SI.
    unit : str
        SI unit.
    sigma_dof : float
        Degrees of freedom of the noise-floor estimate (for F tests of the error against it).
    """

    name: str
    y: np.ndarray
    sigma: float
    unit: str
    sigma_dof: float = float("nan")

    @property
    def mask(self) -> np.ndarray:
        """Where the channel has a measurement (finite values)."""
        return np.isfinite(self.y)


class _Cache:
    """A small LRU cache keyed by a tuple of floats."""

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._d: OrderedDict[tuple, Any] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, key: tuple, make: Callable[[], Any]) -> Any:
        if key in self._d:
            self._d.move_to_end(key)
            self.hits += 1
            return self._d[key]
        self.misses += 1
        val = make()
        self._d[key] = val
        if len(self._d) > self.size:
            self._d.popitem(last=False)
        return val


def config_values(values: Mapping[str, float], get: Callable[[str], Any],
                  config_params: Mapping[str, tuple[str, Callable[[float], float]]],
                  skip: Callable[[str], bool] = lambda key: False) -> dict[str, float]:
    """``values`` with every sidecar key of ``config_params`` that ``get`` finds converted to SI on top.

    The one sidecar-to-SI mapping of a kind (``phi_deg`` -> ``phi`` in rad, ``mass_kg`` -> ``m``): the kind's
    ``CONFIG_PARAMS``. Keys that are unset (None), name no parameter of ``values`` or that ``skip`` rejects
    are left out.
    """
    out = dict(values)
    for key, (pname, conv) in config_params.items():
        val = get(key)
        if val is None or pname not in out or skip(key):
            continue
        out[pname] = float(conv(float(val)))
    return out


def model_kind(model: Any) -> str:
    """The kind a model object declares (its ``kind`` class attribute, checked against the registry)."""
    return kind_of(model).name


class Measurement:
    """Base of the measurement models (see the module docstring).

    Parameters
    ----------
    trial : Trial
        The trial (``suwave_analysis.ingest.campaign.Trial`` or anything with ``name``, ``path``, ``kind``,
        ``recording``, ``config``, ``vehicle``, ``get``).
    model : Model
        The model (base plus effects) to compare with.
    name : str
        Unique name of this measurement (the trial's name, ``"<trial>/<table>"`` for multi-drop files).
    table : str, optional
        The recording's table this measurement reads, when the kind allows several.
    options : mapping, optional
        Kind-specific settings (``after_C_s`` for impact, ``after_latch_s`` for takeoff, ``duration_s``
        for thrust: the end of the comparison window).

    Attributes
    ----------
    t_s : ndarray
        Sample times in the file's clock [s] used by the fit: the comparison :attr:`window` and a lead-in
        before it where the kind needs one (thrust tare, takeoff rest, impact free fall).
    channels : dict of str to ChannelData
    nuisance : Parameters
        Per-measurement nuisance parameters (plain names such as ``"t_cmd"``).
    nuisance_source : dict of str to str
        Where each nuisance start value came from (``"sidecar"``, ``"command column"``, ``"estimated"``).
    alternative_starts : dict of str to float
        A second, data-only start of some nuisances (used by the diagnosis's cold restarts).
    window : tuple of float
        Comparison window (start, end) in the file's clock [s].
    window_s : float
        Rolling-window width for :func:`~suwave_analysis.compare.locate.window_findings` [s].
    t_ref_s : float
        All times of the measurement are the file's clock minus this (0 except for epoch clocks, see
        :meth:`_rebase`).
    """

    kind: ClassVar[str] = ""
    #: sidecar key -> (model parameter, conversion to SI)
    config_params: ClassVar[dict[str, tuple[str, Callable[[float], float]]]] = {}
    #: nuisances that, free in every trial, together trade with a gain the trials share: the comparison
    #: holds each in one trial (:meth:`~suwave_analysis.compare.problem.ComparisonProblem._hold_one`)
    hold_one: ClassVar[tuple[str, ...]] = ()

    def __init__(self, trial: Trial, model: Any, name: str, table: str | None = None,
                 options: Mapping[str, Any] | None = None) -> None:
        self.options = dict(options or {})
        self.trial = trial
        self.model = model
        self.name = name
        self.table = table
        self.model_params: Parameters = model.params()
        self.base_values = self._trial_values()
        self.t_s = np.zeros(0)
        self.channels: dict[str, ChannelData] = {}
        self.nuisance = Parameters()
        self.nuisance_source: dict[str, str] = {}
        #: a second start of some nuisances, from the data alone (impact: the detected entry), for refits
        #: whose model moved the first (a grid search against the base model) into another basin
        self.alternative_starts: dict[str, float] = {}
        self.window = (0.0, 0.0)
        self.window_s = 0.1
        self.t_ref_s = 0.0
        self._cache = _Cache()

    # ------------------------------------------------------------------ values
    def _trial_values(self) -> dict[str, float]:
        """Model values for this trial: defaults < sidecar keys (when not defaults) < ``[vehicle]``."""
        sources = getattr(self.trial, "sources", {}) or {}
        values = config_values(self.model_params.valuesdict(), self.trial.get, self.config_params,
                               skip=lambda key: sources.get(key) == "default")
        # units and bounds are checked here, once, so a bad override names the trial
        try:
            for pname, val in dict(getattr(self.trial, "vehicle", {}) or {}).items():
                if pname in values:  # a value with a unit ("340 mm"): its dimension is checked
                    values[pname] = float(self.model_params[pname].coerce(val))
            self.model_params.copy().update_values(values)
        except Exception as exc:
            raise FitError(f"{self.trial.path}: trial {self.name!r}: {exc}", trial=self.name) from None
        return values

    def values_for(self, shared: Mapping[str, float]) -> dict[str, float]:
        """This trial's model values (:attr:`base_values`) with ``shared`` applied on top.

        The caller passes only the values that must override the trial's own: the fitted parameters and
        any changed from the model's default (see :meth:`~.problem.ComparisonProblem.split`).
        """
        out = dict(self.base_values)
        out.update({k: float(v) for k, v in shared.items() if k in out})
        return out

    def simulate(self, mvals: Mapping[str, float], *extra: float) -> Any:
        """The model's simulation for these values (cached on the value vector and ``extra``)."""
        key = tuple(float(v) for v in mvals.values()) + tuple(float(e) for e in extra)
        return self._cache.get(key, lambda: self._simulate(dict(mvals), *extra))

    # ------------------------------------------------------------------ subclass hooks
    def _simulate(self, mvals: dict[str, float], *extra: float) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def predict(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        """Predicted channels at :attr:`t_s` (SI, same names as :attr:`channels`)."""
        raise NotImplementedError  # pragma: no cover

    def signals(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> dict[str, np.ndarray]:
        """Model states, inputs and derived signals at :attr:`t_s`."""
        raise NotImplementedError  # pragma: no cover

    def events(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[dict[str, Any]]:
        """Event errors (:func:`~event_error` records)."""
        return []

    def phases(self, mvals: Mapping[str, float], nvals: Mapping[str, float]) -> list[Phase]:
        """Physical phases in the file's clock."""
        return [Phase("all", float(self.window[0]), float(self.window[1]))]

    # ------------------------------------------------------------------ helpers
    def _rebase(self, t: np.ndarray) -> np.ndarray:
        """Times relative to :attr:`t_ref_s`: the first sample's whole second when the clock is an epoch.

        Log times of ROS 2/MCAP recordings are seconds since 1970 (1.7e9 s); a least-squares solver's
        relative steps and tolerances are meaningless there, so such clocks are shifted by a whole number of
        seconds (``t_ref_s``, reported) and every time of the comparison is relative to it. Ordinary
        files (clocks starting near 0) keep ``t_ref_s = 0``: their times are the file's clock.
        """
        t = np.asarray(t, dtype=float)
        fin = t[np.isfinite(t)]
        self.t_ref_s = float(np.floor(fin[0])) if fin.size and abs(fin[0]) > 1e5 else 0.0
        return t - self.t_ref_s

    def _config_time(self, key: str) -> float | None:
        """A sidecar time (``t_command_s``) in the rebased clock, or None."""
        v = self.trial.get(key)
        return None if v is None else float(v) - self.t_ref_s

    def _add_nuisance(self, name: str, value: float, lower: float, upper: float, unit: str, doc: str,
                      source: str, vary: bool = True) -> None:
        lo, hi = min(lower, value), max(upper, value)
        self.nuisance.add(Parameter(name, float(value), unit, float(lo), float(hi), vary=vary, doc=doc,
                                    source=source))
        self.nuisance_source[name] = source

    def _add_channel(self, name: str, y: np.ndarray, unit: str, source: np.ndarray | None = None,
                     sigma: float | None = None) -> None:
        """Add a measured channel; its noise floor is ``sigma`` or estimated from ``source`` (default ``y``)."""
        y = np.asarray(y, dtype=float)
        src = y if source is None else np.asarray(source, dtype=float)
        s = noise_floor(src) if sigma is None or not np.isfinite(sigma) else float(sigma)
        self.channels[name] = ChannelData(name, y, s, unit, noise_floor_dof(src))

    def _fill_sigmas(self, fallback: float) -> None:
        """Channels whose noise floor could not be estimated take the median of the others (or ``fallback``)."""
        good = [c for c in self.channels.values() if np.isfinite(c.sigma) and c.sigma > 0]
        sub = float(np.median([c.sigma for c in good])) if good else fallback
        dof = float(min(c.sigma_dof for c in good)) if good else float("nan")
        for k, c in list(self.channels.items()):
            if not (np.isfinite(c.sigma) and c.sigma > 0):
                self.channels[k] = ChannelData(c.name, c.y, sub, c.unit, dof)

    @property
    def in_window(self) -> np.ndarray:
        """Samples of :attr:`t_s` inside the comparison window (the fit may also use a lead-in before it)."""
        return (self.t_s >= self.window[0]) & (self.t_s <= self.window[1])

    @property
    def n_samples(self) -> int:
        """The number of measured values over all channels."""
        return int(sum(c.mask.sum() for c in self.channels.values()))


def rebind(measurements: Sequence[Any], model: Any) -> list[Any] | None:
    """The measurements seen by another model (same kind), reusing their data and nuisance estimates.

    Each is a shallow copy with the model's values for its trial and a fresh simulation cache; None when
    one of them is not a :class:`Measurement` (it cannot be rebound).
    """
    out = []
    for m in measurements:
        new = copy.copy(m)
        try:
            new.model = model
            new.model_params = model.params()
            new.base_values = new._trial_values()
            new._cache = _Cache()
            new.nuisance = m.nuisance.copy()
        except (AttributeError, TypeError):
            return None
        out.append(new)
    return out


def build_measurements(trials: Sequence[Trial], model: Any, options: Mapping[str, Any] | None = None,
                       failures: list[tuple[str, SuwaveError]] | None = None) -> list[Measurement]:
    """The measurements of ``trials`` seen by ``model`` (one per trial; one per drop table for impact).

    With a ``failures`` list, a trial whose measurement cannot be built (no entry speed, a bad
    ``decel_axis``, no marker of the set, ...) is appended to it as ``(file, error)`` and left out;
    without one, the first such error is raised.
    """
    spec = kind_of(model)
    kind = spec.name
    out: list[Measurement] = []
    for trial in trials:
        tk = getattr(trial, "kind", kind)
        try:
            if tk != kind:
                raise FitError(f"{trial.path}: trial {trial.name!r} is a {tk} trial; expected a {kind} trial "
                               f"for a {kind} model", trial=trial.name)
            out.extend(spec.measurements(trial, model, dict(options or {})))
        except SuwaveError as exc:
            if failures is None:
                raise
            failures.append((str(getattr(trial, "path", trial.name)), exc))
    names = [m.name for m in out]
    if len(set(names)) != len(names):
        seen: dict[str, int] = {}
        for m in out:
            seen[m.name] = seen.get(m.name, 0) + 1
            if seen[m.name] > 1:
                m.name = f"{m.name}#{seen[m.name]}"
    return out
