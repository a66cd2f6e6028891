"""The task interface: a registry of steps per trial kind, and the built-in steps.

A :class:`Step` is registered under ``(kind, name)``, e.g. ``("thrust", "fit")``. It has up to two
callables with the same signature ``fn(trials, settings) -> result``, where ``result`` has ``.to_dict()``:

* ``trial``: run once per trial (``trials`` holds that one trial); each is its own Dask task;
* ``pooled``: run once per campaign with every trial of the kind (pooled thrust fit, global impact fit,
  diagnosis), as its own task after the per-trial tasks.

``figures(result, trials, scope, settings)`` returns figure specs (plain dicts, :mod:`suwave_analysis.report.specs`)
built by the ``report/specs_*.py`` modules; the report draws them with Bokeh, and with matplotlib on
request (``--static``). The built-in steps call the library entry points named in the API
contract (``fit.thrust.fit_thrust``, ``fit.impact.fit_impact``, ``compare.compare``, ``compare.diagnose``),
imported only when the step runs; a step whose module is not installed is reported as skipped.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from ..ingest.campaign import Trial
from ..kinds.registry import declared, kind_names
from ..report.summary import pooled_exclude

__all__ = ["Step", "register_step", "get_step", "registered_steps", "unregister_step", "step_kwargs"]

StepFn = Callable[[Sequence[Any], Mapping[str, Any]], Any]
FigureFn = Callable[[Any, Sequence[Any], str, Mapping[str, Any]], list]  # -> figure specs


@dataclass(frozen=True)
class Step:
    """One analysis step of a trial kind.

    Parameters
    ----------
    kind : str
        ``"takeoff"``, ``"impact"`` or ``"thrust"``.
    name : str
        ``"fit"``, ``"compare"`` or ``"diagnose"`` (the step table name in a pipeline file).
    trial, pooled : callable, optional
        ``fn(trials, settings) -> result`` per trial / per campaign; at least one is given.
    figures : callable, optional
        ``fn(result, trials, scope, settings) -> [figure spec, ...]`` (:mod:`suwave_analysis.report.specs`).
    param_exclude : tuple of str
        Keys of a *pooled* ``result.to_dict()`` whose subtrees are not catalogued (e.g. the per-log part
        of the pooled thrust fit, already catalogued by the per-trial tasks).
    requires : tuple of str
        Modules that must be importable for the step to run.
    doc : str
        One line for ``docs/pipelines.md`` and the report.
    """

    kind: str
    name: str
    trial: StepFn | None = None
    pooled: StepFn | None = None
    figures: FigureFn | None = None
    param_exclude: tuple[str, ...] = ()
    requires: tuple[str, ...] = ()
    doc: str = ""

    @property
    def key(self) -> tuple[str, str]:
        """``(kind, name)``, the step's key in the registry."""
        return (self.kind, self.name)

    def unavailable(self) -> str | None:
        """Why the step cannot run here (a missing module), or None."""
        for mod in self.requires:
            try:
                found = importlib.util.find_spec(mod) is not None
            except ModuleNotFoundError:
                found = False
            if not found:
                return f"module {mod} is not available in this installation"
        return None


_STEPS: dict[tuple[str, str], Step] = {}


def register_step(step: Step) -> Step:
    """Add (or replace) a step under ``(step.kind, step.name)``."""
    if step.trial is None and step.pooled is None:
        raise ValueError(f"step {step.key}: give a trial or a pooled callable")
    _STEPS[step.key] = step
    return step


def unregister_step(kind: str, name: str) -> None:
    """Remove the step ``(kind, name)`` from the registry (nothing happens when it is not there)."""
    _STEPS.pop((kind, name), None)


def get_step(kind: str, name: str) -> Step:
    """The registered step ``(kind, name)``; ``KeyError`` when there is none."""
    return _STEPS[(kind, name)]


def registered_steps() -> dict[tuple[str, str], Step]:
    """A copy of the registry: ``(kind, name) -> Step``."""
    return dict(_STEPS)


def step_kwargs(settings: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """Keyword arguments for a library call: the listed settings that are set, plus ``options``."""
    out = {k: settings[k] for k in keys if k in settings}
    out.update(settings.get("options", {}))
    return out


# ------------------------------------------------------------------------------------------------- figures

def _call_specs(module: str, calls: Sequence[tuple[str, str, tuple]]) -> list[dict[str, Any]]:
    """``module.func(*args)`` for each ``(func, title, args)`` of ``calls``: the figure specs made.

    A function may return one spec or a list. One that raises gives an empty spec whose title keeps
    the error, for the report's log (figures never break a run).
    """
    mod = importlib.import_module(module)
    out: list[dict[str, Any]] = []
    for func, title, args in calls:
        try:
            made = getattr(mod, func)(*args)
        except Exception as exc:  # noqa: BLE001 - a broken figure must not fail the analysis
            out.append({"id": func, "title": f"{title} (figure failed: {type(exc).__name__}: {exc})",
                        "panels": []})
            continue
        out.extend(made if isinstance(made, list) else [made])
    return out


_SPECS_FIT = "suwave_analysis.report.specs_fit"


def _thrust_fit_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    if scope == "trial":  # one figure of every log, drawn by the pooled fit (no near-identical copies)
        return []
    return _call_specs(_SPECS_FIT, [("thrust_spec", "Fig. 4", (result,))])


def _impact_fit_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    if scope == "trial":  # every drop is in the pooled Fig. 13
        return []
    return _call_specs(_SPECS_FIT, [("impact_decel_spec", "Fig. 13", (result,)),
                                    ("impact_peaks_spec", "Fig. 14", (result,))])


def _compare_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    return _call_specs("suwave_analysis.report.specs_compare",
                       [("compare_spec", f"{t.name}: model vs measurement", (result, t.name)) for t in trials])


def _diagnose_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    kind = trials[0].kind if trials else "model"
    specs = _call_specs("suwave_analysis.report.specs_compare", [("story_specs", "before and after", (result, str(kind)))])
    if kind in declared("sweep"):
        specs += _call_specs(_SPECS_FIT, [("takeoff_range_spec", "Figs. 8-9", (_sweeps(result, str(kind)),))])
    return specs


def _sweeps(diag: Any, kind: str) -> list[tuple[str, dict[str, Any]]]:
    """The acceptable range of the kind's declared sweep parameter (``TrialKind.sweep``: the takeoff's qC,
    docs/model.md Figs. 8-9) for the base model and for the best ladder rung."""
    from ..kinds.registry import get_kind, make_model
    from ..models.sweep import acceptable_range

    name, low, high = get_kind(kind).sweep
    out = []
    rungs = [diag.ladder.steps[0]] + ([diag.ladder.steps[-1]] if len(diag.ladder.steps) > 1 else [])
    for step in rungs:
        if step.effect_objs is None:
            continue
        model = make_model(kind)
        for e in step.effect_objs:
            model = model + e
        values = {k: v for k, v in step.values.items() if k in model.params() and k != name}
        out.append((step.model, acceptable_range(model, name, low, high, points=49, params=values)))
    return out


# ------------------------------------------------------------------------------------------- built-in steps

def _fit_thrust(trials: Sequence[Trial], settings: Mapping[str, Any]) -> Any:
    from ..fit.thrust import fit_thrust
    return fit_thrust(list(trials), **step_kwargs(settings, ("filter_order", "cutoff_hz", "t0_free")))


def _fit_impact(trials: Sequence[Trial], settings: Mapping[str, Any]) -> Any:
    from ..fit.impact import fit_impact
    return fit_impact(list(trials), **step_kwargs(settings, ()))


def _compare_fn(kind: str) -> StepFn:
    def run(trials: Sequence[Trial], settings: Mapping[str, Any]) -> Any:
        from ..compare import compare
        kw = step_kwargs(settings, ())
        if settings.get("effects"):
            kw["effects"] = tuple(settings["effects"])
        if settings.get("fit"):
            kw["fit"] = list(settings["fit"])
        return compare(list(trials), model=kind, **kw)
    return run


def _diagnose_fn(kind: str) -> StepFn:
    def run(trials: Sequence[Trial], settings: Mapping[str, Any]) -> Any:
        from ..compare import diagnose
        kw = step_kwargs(settings, ())
        if settings.get("candidates"):
            kw["candidates"] = list(settings["candidates"])
        if settings.get("fit"):
            kw["fit"] = list(settings["fit"])
        return diagnose(list(trials), model=kind, **kw)
    return run


def _register_builtins() -> None:
    register_step(Step("thrust", "fit", trial=_fit_thrust, pooled=_fit_thrust, figures=_thrust_fit_figures,
                       param_exclude=pooled_exclude("thrust"), requires=("suwave_analysis.fit.thrust",),
                       doc="docs/model.md §1.3 step fit per log (T_ss, tau, t0) and the pooled fit of all logs"))
    register_step(Step("impact", "fit", trial=_fit_impact, pooled=_fit_impact, figures=_impact_fit_figures,
                       requires=("suwave_analysis.fit.impact",),
                       doc="docs/model.md §3.3 per drop, and the global least-squares fit of C_B, C_V to all drops"))
    for kind in kind_names():
        register_step(Step(kind, "compare", trial=_compare_fn(kind), figures=_compare_figures,
                           requires=("suwave_analysis.compare",),
                           doc="model vs measurement per trial: RMSE, fit %, where it fails"))
        register_step(Step(kind, "diagnose", pooled=_diagnose_fn(kind), figures=_diagnose_figures,
                           requires=("suwave_analysis.compare.diagnose",),
                           doc="which physical effect the model is missing, across the campaign's trials"))


_register_builtins()
