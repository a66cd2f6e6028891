"""``suwave sweep takeoff|impact``: sweep a parameter (or the entry speed) and tabulate the outcome."""

from __future__ import annotations

import math

import click
import numpy as np

from ..errors import ParameterError
from ._common import QuantityType, json_option, parse_set, write_json
from ..kinds.registry import make_model
from .simulate import _effect, _plot, _save, _set


# Upper bounds of --points (measured with the base models on a shared 2-core machine). A takeoff point
# is one latch simulation (1.5-2.5 ms) and ~200 bytes of JSON: 5001 points took 14 s, so 100001 take a
# few minutes and write ~20 MB. An impact point is a whole drop simulation (1.5-6 ms) and a console
# row: 1001 points took 6 s, so 10001 take about a minute. Past these an extra digit typed by mistake
# would keep the shell busy for hours instead of refining anything a plot or a table can show.
MAX_TAKEOFF_POINTS = 100_001
MAX_IMPACT_POINTS = 10_001


def _show(value: float, unit: str) -> str:
    """``-0.2094 rad`` as ``-12 deg (-0.20944 rad)``; other units as ``0.34 m``."""
    if unit == "rad":
        return f"{math.degrees(value):.6g} deg ({value:.6g} rad)"
    return f"{value:.6g} {unit}".rstrip()


def check_range(lo_opt: str, lo: float, hi_opt: str, hi: float, unit: str) -> None:
    """Both sweeps run upwards: ParameterError (one line, user's units) unless ``hi > lo``."""
    if not hi > lo:
        raise ParameterError(f"{hi_opt} {_show(hi, unit)} must be greater than {lo_opt} {_show(lo, unit)}: "
                             f"a sweep runs from {lo_opt} up to {hi_opt} (swap the two values)",
                             option=hi_opt, found=hi, expected=f"> {lo}")


@click.group("sweep")
def command() -> None:
    """Sweep a parameter of a model and find the acceptable range."""


@command.command("takeoff")
@click.option("--param", default="qC", show_default=True, help="Parameter to sweep (docs/model.md symbol).")
@click.option("--from", "lo", type=QuantityType(), default="-12deg", show_default=True,
              help="First value (SI, or with a unit).")
@click.option("--to", "hi", type=QuantityType(), default="0deg", show_default=True, help="Last value.")
@click.option("--points", type=click.IntRange(min=2, max=MAX_TAKEOFF_POINTS), default=121, show_default=True,
              help="Grid points.")
@_set
@_effect
@json_option
@_plot
def takeoff(param, lo, hi, points, sets, effects, json_path, plot) -> None:
    """Outcome and latch angle per value, and the acceptable range (latch qW in [40, 60] deg) by bisection.

    --to must be greater than --from (the sweep runs upwards; angles may be given in deg).
    """
    from ..models.sweep import acceptable_range

    model = make_model("takeoff", effects)
    spec = model.params()
    if param in spec:  # an unknown name is reported by the sweep itself
        check_range("--from", lo, "--to", hi, spec[param].unit)
    res = acceptable_range(model, param, lo, hi, points=points, params=parse_set(sets))
    table = res["table"]
    is_angle = f"{param}_deg" in table.columns
    rows = []
    for r in table.itertuples(index=False):
        d = r._asdict()
        row = {"value": d[param], "outcome": d["outcome"],
               "latch_time_s": None if not math.isfinite(d["latch_time_s"]) else d["latch_time_s"],
               "latch_angle_deg": None if not math.isfinite(d["latch_angle_deg"]) else d["latch_angle_deg"]}
        if is_angle:
            row["value_deg"] = d[f"{param}_deg"]
        rows.append(row)
    out = {"param": param, "points": rows, "boundaries": res["boundaries"],
           "acceptable_range": res["acceptable_range"], "effects": [e.name for e in model.effects]}
    if is_angle:
        out["acceptable_range_deg"] = res["acceptable_range_deg"]
        out["boundaries_deg"] = res["boundaries_deg"]
    if json_path != "-":
        counts = table["outcome"].value_counts().to_dict()
        rng = out.get("acceptable_range_deg") if is_angle else out["acceptable_range"]
        unit = "deg" if is_angle else "(SI)"
        shown = "none" if rng is None else f"[{rng[0]:.4f}, {rng[1]:.4f}] {unit}"
        click.echo(f"sweep {param}: {points} points, outcomes {counts}; acceptable range {shown}")
    write_json(out, json_path)
    if plot:
        from ..report.figures_models import takeoff_sweep_figure

        _save(takeoff_sweep_figure(res), plot)


@command.command("impact")
@click.option("--velocity-from", "v_lo", type=QuantityType(), default=2.0, show_default=True, help="[m/s]")
@click.option("--velocity-to", "v_hi", type=QuantityType(), default=10.0, show_default=True, help="[m/s]")
@click.option("--points", type=click.IntRange(min=1, max=MAX_IMPACT_POINTS), default=9, show_default=True,
              help="Velocities (1: --velocity-from only).")
@click.option("--geometry", type=click.Choice(["wedge", "cone"]), default="wedge", show_default=True)
@_set
@_effect
@json_option
@_plot
def impact(v_lo, v_hi, points, geometry, sets, effects, json_path, plot) -> None:
    """docs/model.md §3.2's table (peak, plateau, point C, depth, root stress) per entry velocity; Fig. 14.

    Like ``sweep takeoff``, the range runs upwards: --velocity-to must be greater than --velocity-from
    (with --points 1 only --velocity-from is used).
    """
    from ..models.sweep import impact_sweep

    if points > 1:
        check_range("--velocity-from", v_lo, "--velocity-to", v_hi, "m/s")
    model = make_model("impact", effects, geometry=geometry)
    velocities = np.linspace(v_lo, v_hi, points) if points > 1 else np.array([v_lo])
    table = impact_sweep(model, velocities, parse_set(sets))
    rows = [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
            for r in table.astype(object).where(table.notna(), None).to_dict("records")]
    out = {"rows": rows, "geometry": geometry, "effects": [e.name for e in model.effects]}
    if json_path != "-":
        click.echo(f"{'v [m/s]':>8} {'peak [m/s2]':>11} {'[g]':>6} {'t_peak [s]':>10} {'x_peak [m]':>10} "
                   f"{'plateau':>8} {'a_C':>7} {'x_max [m]':>9} {'stress [kPa]':>12} {'SF':>5}")
        for r in rows:
            pl = "-" if r["plateau_mps2"] is None else f"{r['plateau_mps2']:.1f}"
            click.echo(f"{r['velocity_mps']:8.3g} {r['peak_decel_mps2']:11.1f} {r['peak_decel_g']:6.2f} "
                       f"{r['t_peak_s']:10.4f} {r['x_peak_m']:10.3f} {pl:>8} {r['a_C_mps2']:7.1f} "
                       f"{r['max_depth_m']:9.3f} {r['root_stress_pa'] / 1e3:12.1f} {r['safety_factor']:5.2f}")
    write_json(out, json_path)
    if plot:
        from ..report.figures_models import impact_sweep_figure

        _save(impact_sweep_figure(table), plot)
