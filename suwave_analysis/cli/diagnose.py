"""``suwave diagnose DATA... --model KIND``: which physical effect is the model missing?"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from .. import progress
from ..kinds.registry import kind_names
from ._common import DataPath, json_option, segment_option, set_overrides, with_segment, write_json


def _split(values: tuple[str, ...]) -> list[str]:
    return [n.strip() for v in values for n in v.split(",") if n.strip()]


def _g(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _print(d: dict[str, Any]) -> None:
    b = d["baseline"]
    unit = d.get("unit", "")
    click.echo(f"model: {d['model']}   trials: {len(d['trials'])}   noise floor {_g(d['noise_rms'])} {unit}"
               + "".join(f", {_g(s)} {u}" for u, s in (d.get("noise_floors") or {}).items() if u != unit))
    click.echo(f"baseline: rmse {_g(b['rmse'])} {unit} ({_g(b['rms_over_noise'], 3)} x noise), n {b['n']}, "
               f"n_eff {_g(b['n_eff'], 4)}")
    click.echo("BIC = n_eff ln(RSS/n) + k ln n_eff; each dBIC uses the n_eff of the richer model's residual "
               "(docs/diagnose.md)")
    click.echo("candidates (best first; dBIC against the baseline, with the candidate's n_eff):")
    for c in d["candidates"]:
        mark = "*" if c["significant"] else " "
        if c["refitted"]:
            ps = ", ".join(f"{k} = {_g(v['value'])} +/- {_g(v['stderr'], 2)}" for k, v in c["params"].items())
            click.echo(f" {mark} {c['effect']:<20} rmse {_g(c['rmse']):>9}  dBIC {_g(c['delta_bic'], 5):>8}  "
                       f"dAICc {_g(c['delta_aicc'], 5):>8}  n_eff {_g(c['n_eff'], 4):>5}  {ps}")
        else:
            click.echo(f"   {c['effect']:<20} screened: linearised dBIC {_g(c['screen_delta_bic'], 4)}"
                       + (f"  ({c['error']})" if c.get("error") else ""))
    for t in d["discovered"]:
        unit = f" {t['unit']}" if t["unit"] not in ("", "1") else ""
        refit = (f"refitted {_g(t['coefficient_refit'])} +/- {_g(t['coefficient_stderr'], 2)}{unit}, rmse "
                 f"{_g(t['rmse_refit'])}{' (pays)' if t['significant'] else ' (does not pay)'}"
                 if t["significant"] is not None else f"coefficient {_g(t['coefficient'])}{unit} (first order)")
        click.echo(f" discovered: {t['term']} (depends on {t['depends_on']}): {t['description']}; {refit}, "
                   f"stability {_g(t['stability'], 2)}")
    ladder = d["ladder"]
    top = _g(ladder[-1]["n_eff"], 4) if ladder else "-"
    click.echo(f"ladder (dBIC against the rung above; every rung with n_eff {top}, the last rung's):")
    for s in ladder:
        click.echo(f"   {s['model']:<50} rmse {_g(s['rmse']):>9}  dBIC {_g(s['delta_bic'], 6):>9}")
    v = d["verdict"]
    click.echo(f"verdict: {v['missing_effect'] or 'none'} (confidence {_g(v['confidence'], 2)})   status: "
               f"{v.get('status') or '-'}, {_g(v.get('remaining_over_noise'), 3)} x noise remains")
    for w in v.get("where") or []:
        click.echo(f"  remains in trial {w['trial']}, {w['phase']} {_g(w['t_start_s'])}-{_g(w['t_end_s'])} s, "
                   f"channel {w['channel']}: {_g(w['ratio'], 3)} x its noise floor")
    click.echo(f"  {v['explanation']}")


@click.command("diagnose")
@click.argument("data", nargs=-1, required=True, type=DataPath(path_type=Path, exists=True))
@click.option("--model", "model", type=click.Choice(kind_names()), required=True,
              help="The model to diagnose.")
@click.option("--effect", "effects", multiple=True, metavar="SPEC",
              help="An effect already in the model (catalogue name or path/to/file.py:ClassName; repeatable).")
@click.option("--fit", "fit", multiple=True, metavar="NAME,...",
              help="Model parameters freed in every hypothesis (default: thrust T_ss,tau,t0; impact C_B,C_V; "
                   "takeoff none). Nuisance parameters are always fitted.")
@click.option("--candidate", "candidates", multiple=True, metavar="NAME,...",
              help="Test only these catalogue effects (default: all of the model's catalogue).")
@click.option("--set", "set_items", multiple=True, metavar="KEY=VALUE",
              help="Override a sidecar key for every file (repeatable), as 'suwave compare --set': "
                   "drop_height_m=1.0, nose=cone, vehicle.T_ss=8.3.")
@click.option("--plot", "plot_dir", type=click.Path(path_type=Path, file_okay=False), default=None,
              help="Write the ladder and candidate figures (PNG) to DIR.")
@segment_option()
@json_option
def command(data: tuple[Path, ...], model: str, effects: tuple[str, ...], fit: tuple[str, ...],
            candidates: tuple[str, ...], set_items: tuple[str, ...], plot_dir: Path | None, segment: str | None,
            json_path: str | None) -> None:
    """Find which physical effect a model is missing from measurements (files or campaign directories).

    Every catalogue effect of the model is refitted with the nuisance parameters and ranked by delta
    BIC (with the effective sample size of correlated residuals); the verdict names the missing effect
    only when it is significant; otherwise sparse regression of the residual names what it depends on.
    Files that cannot be read are listed (stderr, one line each) and the others are diagnosed (exit 1);
    exit 2 when no trial is left or on a usage error.
    """
    from ..compare.diagnose import diagnose
    from ..compare.problem import load_trials_for
    from ..errors import FitError
    from ..kinds.trials import nothing_fitted_reason

    skipped: list[tuple[str, str]] = []
    progress.status(f"diagnose {model}: reading the trials")
    trials, failed = load_trials_for(list(data), model, with_segment(set_overrides(set_items, model), segment), on_error="collect",
                                     skipped=skipped)
    for _, err in failed:
        click.echo(f"not diagnosed: {err}", err=True)
    if not trials:
        why = nothing_fitted_reason(model, len(failed), failed, skipped)
        raise FitError(f"no {model} trials to diagnose in {', '.join(map(str, data))}: {why}")
    report = diagnose(trials, model=model, effects=effects, fit=_split(fit) or None,
                      candidates=_split(candidates) or None)
    d = report.to_dict()
    if json_path != "-":
        _print(d)
    write_json(d, json_path)
    if plot_dir is not None:
        from ..report.figures_diagnose import save_figures

        for path in save_figures(report, plot_dir):
            if json_path != "-":
                click.echo(f"figure: {path}")
    if failed:
        click.echo(f"{len(failed)} file(s) not diagnosed (listed above); the others are diagnosed", err=True)
        raise SystemExit(1)
