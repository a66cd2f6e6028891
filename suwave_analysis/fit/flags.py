"""Flags: fitted results that are not estimates and must not pass unnoticed.

A result is flagged when a fitted parameter ended on a bound (its value is where the optimiser was stopped, its
interval is meaningless: the model does not describe the window) or when the window holds none of the feature
the fit is about (an impact window without deceleration). Flags are listed under ``"flags"`` in the JSON of
``suwave fit`` and ``suwave compare``, printed as ``FLAGGED: ...`` lines, shown in the HTML report's summary,
and make the batch commands (``suwave fit``, ``suwave compare``, ``suwave run``) exit with
:data:`EXIT_FLAGGED`. Warnings (a defaulted mass, entry-time corrections on their bound) are only printed.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

__all__ = ["EXIT_FLAGGED", "bound_flags", "no_deceleration_flags", "flags_of"]

EXIT_FLAGGED = 1  #: exit code of a batch command whose results carry a flag (as a partial failure)


def bound_flags(result: Any, names: Iterable[str] | None = None, who: str = "global fit",
                bounds: Mapping[str, Sequence[float]] | None = None) -> list[str]:
    """One flag per fitted parameter of ``result`` (a :class:`~.engine.FitResult`) that ended on a bound.

    ``names`` restricts the check (nuisance parameters are left to the caller); ``bounds`` gives
    ``{name: (lower, upper)}`` for the message when the result does not carry them.
    """
    if result is None:
        return []
    keep = None if names is None else set(names)
    out = []
    for n in getattr(result, "at_bound", []) or []:
        if keep is not None and n not in keep:
            continue
        spec = (bounds or {}).get(n)
        where = f" [{spec[0]:g}, {spec[1]:g}]" if spec is not None else ""
        unit = getattr(result, "units", {}).get(n, "")
        out.append(f"{who}: {n} = {result.values[n]:.4g}{f' {unit}' if unit and unit != '1' else ''} ended on its "
                   f"bound{where}: its value and interval are not an estimate (the model does not describe the "
                   "window)")
    return out


def no_deceleration_flags(drops: Iterable[Any]) -> list[str]:
    """One flag per impact drop whose fitted window holds no deceleration (peak deceleration <= 0: the specific
    force never exceeds 1 g), so that C_B and C_V fitted on it describe nothing."""
    out = []
    for d in drops:
        peak = float(getattr(d, "peak_decel_mps2", float("nan")))
        if peak <= 0.0:
            out.append(f"{d.name}: the window holds no deceleration (peak deceleration {peak:.3g} m/s² <= 0: the "
                       f"specific force never exceeds 1 g between entry and {float(d.t_s[-1]):.4g} s after it): the "
                       "impact coefficients fitted on it are not estimates")
    return out


def flags_of(doc: Any) -> list[str]:
    """The ``"flags"`` a JSON result document lists (empty when it lists none)."""
    flags = doc.get("flags") if isinstance(doc, Mapping) else None
    return [str(f) for f in flags] if isinstance(flags, list) else []
