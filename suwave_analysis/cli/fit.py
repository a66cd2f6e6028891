"""``suwave fit``: fit thrust steps (docs/model.md §1.3) or impact coefficients (§3.3) to trials.

    suwave fit thrust FILES_OR_CAMPAIGN... [--filter-order 6 --cutoff 8] [--json PATH|-] [--plot PNG]
    suwave fit impact FILES_OR_CAMPAIGN... [--mass 0.584kg --nose wedge|cone|sphere ...] [--json PATH|-] [--plot PNG]

The library does the work (:func:`suwave_analysis.fit.thrust.fit_thrust`,
:func:`suwave_analysis.fit.impact.fit_impact`); this module parses options and prints.
Trials that cannot be fitted are listed (stderr, one line each, and ``"failures"`` in the JSON) while the
others are still fitted. A result that is not an estimate (a parameter on its bound, an impact window without
deceleration) is FLAGGED on the console and under ``"flags"`` in the JSON. Exit codes: 0 every trial fitted,
1 some failed (the others fitted) or a result is flagged, 2 nothing could be fitted or a usage error.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from typing import Any, Iterator

import click

from .. import progress
from ..errors import FitError
from ..units import UnitError, parse_quantity
from ._common import DataPath, QuantityType, json_option, plot_option, segment_option, with_segment, write_json



@contextlib.contextmanager
def _one_line_warnings() -> Iterator[None]:
    """Show the library's warnings (``warnings.warn``) as one ``warning: <message>`` line each on stderr,
    without the source file and line that Python's default display prints; repeats are shown once."""
    seen: set[str] = set()

    def show(message: Any, category: Any, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
        text = str(message)
        if text not in seen:
            seen.add(text)
            click.echo(f"warning: {text}", err=True)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        yield


EXIT_OK, EXIT_PARTIAL = 0, 1  #: every trial fitted / some failed (listed); nothing fitted: FitError -> exit 2
EXIT_FLAGGED = 1  #: a result is flagged (a parameter on its bound, a window without its feature): fit/flags.py


def _finish(report: Any, json_path: str | None, plot: str | None, figure: Any, what: str, kind: str) -> None:
    """Print, write JSON/figure, and exit: 0 all fitted, 1 some trials failed or a result is flagged, 2 (FitError)
    nothing fitted."""
    n_ok = len(report.logs if hasattr(report, "logs") else report.drops)
    if json_path is not None:
        write_json(report.to_dict(), json_path)
    if json_path != "-" and n_ok:  # nothing fitted: no empty table, only the reason (below)
        click.echo(report.text(failures=False))
    else:
        for msg in getattr(report, "flags", []):
            click.echo(f"flagged: {msg}", err=True)
        for msg in getattr(report, "warnings", []):
            if msg not in getattr(report, "flags", []):
                click.echo(f"warning: {msg}", err=True)
    for f, e in report.failures:
        click.echo(f"not fitted: {e}", err=True)
    if plot and n_ok:
        fig = figure(report)
        fig.savefig(plot, dpi=120)
        if json_path != "-":
            click.echo(f"figure written to {plot}")
    if n_ok == 0:
        from ..kinds.trials import nothing_fitted_reason

        why = nothing_fitted_reason(kind, getattr(report, "n_trials", 0), report.failures,
                                    getattr(report, "skipped", []))
        raise FitError(f"no {what} could be fitted: {why}")
    if report.failures:
        click.echo(f"{len(report.failures)} trial(s) not fitted (listed above); the others are fitted", err=True)
        raise SystemExit(EXIT_PARTIAL)
    flags = getattr(report, "flags", [])
    if flags:
        click.echo(f"{len(flags)} flag(s): the flagged values are not estimates (listed above)", err=True)
        raise SystemExit(EXIT_FLAGGED)


def _check_t0(ctx: Any, param: Any, value: float | None) -> float | None:
    """--t0-fixed within the documented −0.1 … 0.5 s (docs/model.md §1.3)."""
    if value is None:
        return None
    from ..fit.thrust import t0_bounds

    lo, hi = t0_bounds()
    if not lo <= value <= hi:
        raise click.BadParameter(f"{value:g} s is outside the documented range {lo:g} ... {hi:g} s", ctx=ctx,
                                 param=param)
    return value


@click.group(name="fit")
def command() -> None:
    """Fit thrust responses or impact coefficients to trials."""


@command.command("thrust")
@click.argument("paths", nargs=-1, required=True, type=DataPath(exists=True))
@click.option("--filter-order", default=6, show_default=True, type=click.IntRange(min=1),
              help="Design order of the zero-phase Butterworth (run forward-backward: effective order 2x).")
@click.option("--cutoff", "cutoff_hz", default=8.0, show_default=True, type=click.FloatRange(min=0, min_open=True),
              help="Cutoff [Hz] of the filter (the forward-backward gain there is -6 dB).")
@click.option("--t0-fixed", "t0_fixed", type=QuantityType("s"), default=None, metavar="SECONDS", callback=_check_t0,
              help="Hold the onset latency t0 at this value (e.g. 50ms; within -0.1 ... 0.5 s) instead of fitting it.")
@click.option("--t-command", "t_command", type=QuantityType("s"), default=None, metavar="SECONDS",
              help="Time of the throttle step in the files' clock (overrides sidecars).")
@click.option("--no-pooled", is_flag=True, help="Skip the pooled (joint) fit of all steps.")
@click.option("--bootstrap", "n_boot", default=0, show_default=True, type=click.IntRange(min=0),
              help="Trial-level bootstrap replicates of the pooled fit (0: none).")
@click.option("--seed", default=0, show_default=True, type=int, help="Bootstrap seed.")
@segment_option()
@json_option
@plot_option(help="Write the raw/filtered/fit figure (the paper's Fig. 4); the suffix picks the format.")
def thrust(paths: tuple[str, ...], filter_order: int, cutoff_hz: float, t0_fixed: float | None,
           t_command: float | None, no_pooled: bool, n_boot: int, seed: int, segment: str | None,
           json_path: str | None, plot: str | None) -> None:
    """Fit T_ss, tau and t0 of every throttle step in FILES or campaign directories.

    JSON: {"logs": [{"file", "T_ss_N": {"value", "stderr", "ci95"}, "tau_s", "t0_s", "rms_N", ...}],
    "pooled": {...}, "failures": [{"file", "error"}]}.
    """
    from ..fit.thrust import fit_thrust
    from ..report.figures_fit import thrust_fit_figure

    overrides = with_segment({"t_command_s": t_command} if t_command is not None else None, segment)
    progress.status(f"fit thrust: {len(paths)} path(s), every step and the pooled fit")
    with _one_line_warnings():
        report = fit_thrust(list(paths), filter_order=filter_order, cutoff_hz=cutoff_hz, t0_free=t0_fixed is None,
                            t0_s=t0_fixed, pooled=not no_pooled, bootstrap=n_boot, seed=seed, overrides=overrides)
        _finish(report, json_path, plot, thrust_fit_figure, "thrust step", "thrust")


@command.command("impact")
@click.argument("paths", nargs=-1, required=True, type=DataPath(exists=True))
@click.option("--mass", type=QuantityType("kg"), default=None, metavar="KG",
              help="Vehicle mass [kg] (overrides mass_kg).")
@click.option("--nose", type=click.Choice(["wedge", "cone", "sphere"]), default=None,
              help="Nose geometry (overrides the sidecar's nose; default wedge). sphere: a hemisphere on a "
                   "cylinder of the same radius (--radius).")
@click.option("--radius", type=QuantityType("m"), default=None, metavar="M",
              help="Radius of the sphere nose, e.g. 22.225mm (default R_nose = 22.225 mm, or [vehicle] R_nose).")
@click.option("--cone-half-angle", type=str, default=None, metavar="ANGLE",
              help="Cone half-angle, e.g. 45deg or 0.785rad (a bare number is read as degrees).")
@click.option("--velocity", type=QuantityType("m/s"), default=None, metavar="M/S",
              help="Entry speed [m/s] for every drop (overrides impact_velocity_mps).")
@click.option("--drop-height", type=QuantityType("m"), default=None, metavar="M",
              help="Drop height [m], used when neither a speed nor a long enough free fall is available.")
@click.option("--max-depth", type=QuantityType("m"), default=None, metavar="M",
              help="End each drop's window at this depth if reached before v = 0 (a short conical nose).")
@click.option("--max-time", type=QuantityType("s"), default=None, metavar="S",
              help="End each drop's window this long after entry if before v = 0 (e.g. before the arrest).")
@click.option("--skip-time", type=QuantityType("s"), default=None, metavar="S",
              help="Leave the first S after each entry out of the global fit (a blunt nose's slamming peak).")
@click.option("--despike", is_flag=True, help="Replace isolated single-sample outliers of the dive axis first.")
@click.option("--fix-cb", is_flag=True, help="Hold C_B at 0.6 and fit C_V only (shallow windows).")
@click.option("--no-entry-offsets", is_flag=True,
              help="Do not fit a per-drop entry-time correction in the global fit.")
@click.option("--bootstrap", "n_boot", default=0, show_default=True, type=click.IntRange(min=0),
              help="Drop-level bootstrap replicates of the global fit (0: none).")
@click.option("--seed", default=0, show_default=True, type=int, help="Bootstrap seed.")
@segment_option()
@json_option
@plot_option(help="Write the paper's Figs. 13 and 14 (deceleration vs time, peaks vs speed); the suffix picks "
                  "the format.")
def impact(paths: tuple[str, ...], mass: float | None, nose: str | None, radius: float | None,
           cone_half_angle: str | None, velocity: float | None, drop_height: float | None, max_depth: float | None,
           max_time: float | None, skip_time: float | None, despike: bool, fix_cb: bool, no_entry_offsets: bool,
           n_boot: int, seed: int, segment: str | None, json_path: str | None, plot: str | None) -> None:
    """Identify C_B and C_V from drop accelerometer FILES or campaign directories.

    JSON: {"C_B": {"value", "stderr", "ci95"}, "C_V": {...}, "paper_procedure": {"C_B", "C_V"},
    "drops": [{"file", "impact_velocity_mps", "peak_decel_mps2", "t_peak_s", "max_depth_m", ...}],
    "failures": [{"file", "error"}]}.
    """
    from ..fit.impact import fit_impact
    from ..report.figures_fit import impact_fit_figure

    overrides: dict[str, Any] = {}
    if mass is not None:
        overrides["mass_kg"] = mass
    if nose is not None:
        overrides["nose"] = nose
    if radius is not None:
        if not radius > 0:
            raise click.BadParameter(f"{radius!r}: expected a positive radius", param_hint="--radius")
        overrides["nose_radius_m"] = radius
    if cone_half_angle is not None:
        try:
            overrides["cone_half_angle_deg"] = math.degrees(parse_quantity(cone_half_angle, "deg"))
        except UnitError as exc:
            raise click.BadParameter(str(exc), param_hint="--cone-half-angle") from None
    if velocity is not None:
        overrides["impact_velocity_mps"] = velocity
    if drop_height is not None:
        overrides["drop_height_m"] = drop_height
    progress.status(f"fit impact: {len(paths)} path(s), every drop and the global fit")
    with _one_line_warnings():
        report = fit_impact(list(paths), overrides=with_segment(overrides or None, segment), bootstrap=n_boot, seed=seed,
                            max_depth_m=max_depth, fit_C_B=not fix_cb, entry_offsets=not no_entry_offsets,
                            max_time_s=max_time, despike=despike, skip_s=skip_time)
        _finish(report, json_path, plot, impact_fit_figure, "drop", "impact")
