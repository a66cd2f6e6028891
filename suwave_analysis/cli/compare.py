"""``suwave compare DATA... --model KIND``: a model against measurements, per channel, phase and window."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ..errors import FitError, ParameterError
from ..kinds.registry import kind_names
from ._common import DataPath, json_option, segment_option, set_overrides, with_segment, write_json


def _split_names(values: tuple[str, ...]) -> list[str]:
    return [n.strip() for v in values for n in v.split(",") if n.strip()]


EXIT_PARTIAL = 1  #: some trials could not be compared (listed); as ``suwave fit``: 0 all, 2 none or usage
EXIT_FLAGGED = 1  #: a fitted model parameter ended on its bound (fit/flags.py)


def check_plot_dir(path: Path | None) -> None:
    """Refuse a ``--plot`` value that is not a directory (one line, before anything is computed).

    The figures are PNG files written into the directory; a path with a suffix (``figs.pdf``,
    ``out.xyz``) that is not an existing directory is almost surely meant as a figure file: it is refused
    (ParameterError) instead of becoming a directory of that name. So is a path below an existing file.
    """
    if path is None or path.is_dir():
        return
    suffix = path.suffix.lower().lstrip(".")
    if suffix:
        from ._common import plot_formats

        found = (f"a figure file name (.{suffix})" if suffix in plot_formats()
                 else f"a name with the unsupported suffix '.{suffix}'")
        raise ParameterError(f"--plot {str(path)!r}: found {found}; expected a directory (the figures are written "
                             f"as DIR/<trial>_overlay.png and DIR/<trial>_residuals.png)", option="--plot",
                             found=str(path))
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ParameterError(f"--plot {str(path)!r}: {str(parent)!r} is a file; expected a directory",
                                     option="--plot", found=str(path))
            break


def _g(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


#: the time base of each timed event (windows and findings are always in the file's clock)
_EVENT_BASE = {"latch_time": "after the command t_cmd", "t_peak": "after the water entry",
               "t_C": "after the water entry", "rise_time": "a duration"}


def _print(report: Any) -> None:
    d = report.to_dict()
    before = {t["name"]: t for t in (d["before"] or {}).get("trials", [])} if d.get("before") else {}
    click.echo(f"model: {d['model']}   fitted: {', '.join(d['fit']) or 'nuisance only'}   "
               f"weighted rmse: {_g(d['fit_summary'].get('weighted_rmse'))} (1 = noise level)")
    for name, p in d["parameters"].items():
        lo, hi = p["ci95"]
        click.echo(f"  {name} = {_g(p['value'], 6)} {p['unit']}  (95 % CI {_g(lo, 6)} .. {_g(hi, 6)}; "
                   f"default {_g(p['default'], 6)}){'  AT ITS BOUND' if p.get('at_bound') else ''}")
    for msg in d.get("flags", []):
        click.echo(f"FLAGGED: {msg}")
    for t in d["trials"]:
        w = t["window"]
        click.echo(f"{t['name']}  window {w['t_start_s']:.4f}..{w['t_end_s']:.4f} s (file clock)  "
                   f"weighted rmse {_g(t['weighted_rmse'])}")
        if t.get("model_values") or (t.get("model") and t["model"] not in d["model"].split(" | ")[:1]):
            mv = ", ".join(f"{k}={_g(v['value'], 6)} {v['unit']}" for k, v in t["model_values"].items())
            click.echo(f"  model: {t['model']}" + (f"  {mv}" if mv else ""))
        nu = ", ".join(f"{k}={_g(v['value'], 6)} {v['unit']} ({v.get('label') or v['source']})"
                       for k, v in t["nuisance"].items())
        click.echo(f"  nuisance: {nu}")
        for comp, c in (t.get("clocks") or {}).items():
            se = "declared" if c["stderr"] is None else f"± {_g(c['stderr'], 3)} s"
            ref = c.get("refined")
            more = f"; refined by the fitted command: {_g(ref['value'], 10)} ± {_g(ref['stderr'], 3)} s" if ref else ""
            click.echo(f"  clock: {comp} -> {t['name']}: {_g(c['value'], 10)} s ({se}, {c['source']}){more}")
        if t.get("v0_source"):
            click.echo(f"  entry speed from: {t['v0_source']} ({t.get('v0_label', '')})")
        for c, m in t["channels"].items():
            extra = ""
            if t["name"] in before and c in before[t["name"]]["channels"]:
                extra = f"  (before: rmse {_g(before[t['name']]['channels'][c]['rmse'])})"
            click.echo(f"  {c:<16} rmse {_g(m['rmse']):>10} {m['unit']:<6} fit {_g(m['fit_percent']):>7} %  "
                       f"noise {_g(m['noise_floor']):>9}  ratio {_g(m['ratio'], 3):>6}{extra}")
        for e in t["events"]:
            base = f" ({e['unit']}, {_EVENT_BASE[e['event']]})" if e["event"] in _EVENT_BASE else ""
            click.echo(f"  event {e['event']}{base}: measured {_g(e['measured'], 5)}, predicted "
                       f"{_g(e['predicted'], 5)}, error {_g(e['error'], 3)} {e['unit']}")
        sig = [f for f in t["findings"] if f["significant"]]
        for f in sorted(sig, key=lambda f: -f["ratio"])[:12]:
            click.echo(f"  FAILS {f['phase']:<12} {f['t_start_s']:.4f}..{f['t_end_s']:.4f} s (file clock)  "
                       f"{f['channel']}: "
                       f"rmse {_g(f['rmse'])} {f['unit']} = {_g(f['ratio'], 3)} x noise")
        if len(sig) > 12:
            click.echo(f"  ... {len(sig) - 12} more significant findings (see --json)")
        if not sig:
            click.echo("  no significant finding: the error is at the noise level in every phase and window")


@click.command("compare")
@click.argument("data", nargs=-1, required=True, type=DataPath(path_type=Path, exists=True))
@click.option("--model", "model", type=click.Choice(kind_names()), required=True,
              help="The model to compare with.")
@click.option("--effect", "effects", multiple=True, metavar="SPEC",
              help="Add an effect: a catalogue name or 'path/to/file.py:ClassName' (repeatable). The report "
                   "shows the error before and after.")
@click.option("--fit", "fit", multiple=True, metavar="NAME,...",
              help="Model parameters to fit, shared by the trials (comma-separated or repeated): exactly "
                   "these are freed. Without --fit, an added effect's free parameters are fitted. Nuisance "
                   "parameters (time offsets, biases, frame offsets) are always fitted.")
@click.option("--set", "set_items", multiple=True, metavar="KEY=VALUE",
              help="Override a sidecar key for every file (repeatable), as 'suwave ingest --set': "
                   "drop_height_m=1.0, nose=cone, vehicle.T_ss=8.3.")
@click.option("--plot", "plot_dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              help="Write overlay and residual figures (PNG) per trial to DIR (a directory: a name with a "
                   "suffix such as figs.pdf is refused unless it is an existing directory).")
@segment_option()
@json_option
def command(data: tuple[Path, ...], model: str, effects: tuple[str, ...], fit: tuple[str, ...],
            set_items: tuple[str, ...], plot_dir: Path | None, segment: str | None, json_path: str | None) -> None:
    """Compare a model with measurements (files or campaign directories).

    Prints, per trial and channel, the RMSE, the fit % (MATLAB compare NRMSE), the noise floor
    estimated from the data and their ratio; the event errors; the nuisance estimates; and where the
    model fails (phases and windows whose error is significantly above the noise). A file whose kind is
    given nowhere (sidecar, campaign.toml, directory name) is read as a MODEL trial. Trials that cannot
    be compared are listed (stderr, and "failures" in the JSON) while the others are compared. A fitted
    parameter that ends on its bound is FLAGGED (console, "flags" in the JSON). Exit codes as ``suwave fit``:
    0 every trial compared, 1 some could not be (listed) or a result is flagged, 2 none could be, or a usage
    error.
    """
    from ..compare.report import compare
    from ..kinds.trials import nothing_fitted_reason

    check_plot_dir(plot_dir)
    try:
        report = compare(list(data), model=model, effects=effects, fit=_split_names(fit),
                         overrides=with_segment(set_overrides(set_items, model), segment))
    except FitError as exc:
        if not hasattr(exc, "failures"):
            raise
        for _, err in exc.failures:  # one line each, then why nothing was compared (exit 2)
            click.echo(f"not compared: {err}", err=True)
        why = nothing_fitted_reason(model, exc.n_trials, exc.failures, exc.skipped)
        raise FitError(f"no {model} trials to compare: {why}") from None
    if json_path != "-":
        _print(report)
    write_json(report.to_dict(), json_path)
    for f in report.failures:
        click.echo(f"not compared: {f['error']}", err=True)
    if plot_dir is not None:
        from ..report.figures_compare import save_figures

        for path in save_figures(report, plot_dir):
            if json_path != "-":
                click.echo(f"figure: {path}")
    if json_path == "-":
        for msg in report.flags:
            click.echo(f"flagged: {msg}", err=True)
    if report.failures:
        click.echo(f"{len(report.failures)} trial(s) not compared (listed above); the others are compared", err=True)
        raise SystemExit(EXIT_PARTIAL)
    if report.flags:
        click.echo(f"{len(report.flags)} flag(s): the flagged values are not estimates (listed above)", err=True)
        raise SystemExit(EXIT_FLAGGED)
