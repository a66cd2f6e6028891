"""The task interface: a registry of steps per trial kind, and the built-in steps.

A :class:`Step` is registered under ``(kind, name)``, e.g. ``("thrust", "fit")``. It has up to two
callables with the same signature ``fn(trials, settings) -> result``, where ``result`` has ``.to_dict()``:

* ``trial``: run once per trial (``trials`` holds that one trial); each is its own Dask task;
* ``pooled``: run once per campaign with every trial of the kind (pooled thrust fit, global impact fit,
  diagnosis), as its own task after the per-trial tasks.

``figures(result, trials, scope, settings)`` returns ``[(title, matplotlib.figure.Figure), ...]`` drawn by
the ``report/figures_*.py`` modules. The built-in steps call the library entry points named in the API
contract (``fit.thrust.fit_thrust``, ``fit.impact.fit_impact``, ``compare.compare``, ``compare.diagnose``),
imported only when the step runs; a step whose module is not installed is reported as skipped.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from ..ingest.campaign import Trial
from ..kinds.registry import kind_names

__all__ = ["Step", "register_step", "get_step", "registered_steps", "unregister_step", "step_kwargs"]

StepFn = Callable[[Sequence[Any], Mapping[str, Any]], Any]
FigureFn = Callable[[Any, Sequence[Any], str, Mapping[str, Any]], list]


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
        ``fn(result, trials, scope, settings) -> [(title, Figure), ...]``.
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
    _STEPS.pop((kind, name), None)


def get_step(kind: str, name: str) -> Step:
    return _STEPS[(kind, name)]


def registered_steps() -> dict[tuple[str, str], Step]:
    return dict(_STEPS)


def step_kwargs(settings: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """Keyword arguments for a library call: the listed settings that are set, plus ``options``."""
    out = {k: settings[k] for k in keys if k in settings}
    out.update(settings.get("options", {}))
    return out


# ------------------------------------------------------------------------------------------------- figures

def _as_list(obj: Any) -> list:
    if obj is None:
        return []
    if isinstance(obj, (list, tuple)):
        return list(obj)
    if isinstance(obj, dict):
        return list(obj.values())
    return [obj]


def _call_figures(module: str, calls: Sequence[tuple[str, str, tuple]]) -> list[tuple[str, Any]]:
    """``module.func(*args)`` for each existing ``(func, title, args)`` of ``calls``, keeping the figures made.

    A figure module that is not there, or a function it lacks, gives no figure; a function that raises
    is left out too (figures never break a run), its error kept in the title for the report's log.
    """
    try:
        mod = importlib.import_module(module)
    except ImportError:
        return []
    out: list[tuple[str, Any]] = []
    for func, title, args in calls:
        fn = getattr(mod, func, None)
        if fn is None:
            continue
        try:
            made = _as_list(fn(*args))
        except Exception as exc:  # noqa: BLE001 - a broken figure must not fail the analysis
            out.append((f"{title} (figure failed: {type(exc).__name__}: {exc})", None))
            continue
        for i, fig in enumerate(made):
            out.append((title if len(made) == 1 else f"{title} ({i + 1})", fig))
    return out


_FIT_MODULE = "suwave_analysis.report.figures_fit"


def _thrust_fit_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    if scope != "trial":  # every log is drawn by its own per-trial task
        return []
    return _call_figures(_FIT_MODULE, [("thrust_fit_figure", "Thrust step: raw, filtered and fitted (Fig. 4)",
                                        (result,))])


def _impact_fit_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    if scope == "trial":
        return _call_figures(_FIT_MODULE, [("impact_deceleration_figure", "Deceleration and model (Fig. 13)",
                                            (result,))])
    return _call_figures(_FIT_MODULE, [("impact_fit_figure",
                                        "All drops and the global fit: deceleration (Fig. 13), peaks (Fig. 14)",
                                        (result,))])


def _compare_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    calls = []
    for t in trials:
        calls += [("overlay_figure", f"{t.name}: model vs measurement", (result, t.name)),
                  ("residual_figure", f"{t.name}: residuals and noise band", (result, t.name))]
    return _call_figures("suwave_analysis.report.figures_compare", calls)


def _diagnose_figures(result: Any, trials: Sequence[Trial], scope: str, settings: Mapping[str, Any]) -> list:
    figs = _call_figures("suwave_analysis.report.figures_diagnose",
                         [("ladder_figure", "Model ladder", (result,)),
                          ("candidates_figure", "Candidate effects (ΔBIC)", (result,))])
    if not any(f is not None for _, f in figs):  # no diagnosis figures: draw the ladder from the JSON contract
        from ..report.figures_pipeline import ladder_figure
        fig = ladder_figure(result.to_dict())
        figs = [] if fig is None else [("Model ladder (RMSE per step)", fig)]
    return figs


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
                       param_exclude=("logs",), requires=("suwave_analysis.fit.thrust",),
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
