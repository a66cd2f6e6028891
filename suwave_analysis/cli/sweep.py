"""``suwave sweep takeoff|righting|impact``: sweep a parameter (or the entry speed) and tabulate the outcome."""

from __future__ import annotations

import math

import click
import numpy as np

from ..errors import ParameterError
from ..units import Quantity
from ._common import (QuantityType, effect_option, figure_option, json_option, parse_set, save_figure, set_option,
                      write_json)
from ..kinds.registry import make_model
from .simulate import righting_model


# Upper bounds of --points (measured with the base models on a shared 2-core machine). A takeoff point
# is one latch simulation (1.5-2.5 ms) and ~200 bytes of JSON: 5001 points took 14 s, so 100001 take a
# few minutes and write ~20 MB. An impact point is a whole drop simulation (1.5-6 ms) and a console
# row: 1001 points took 6 s, so 10001 take about a minute. Past these an extra digit typed by mistake
# would keep the shell busy for hours instead of refining anything a plot or a table can show.
MAX_TAKEOFF_POINTS = 100_001
MAX_IMPACT_POINTS = 10_001
# A righting point is a whole 4 s run (~10 ms compiled) plus ~10 bisection runs per edge: 10001 points
# take a few minutes.
MAX_RIGHTING_POINTS = 10_001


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
@set_option
@effect_option
@json_option
@figure_option
def takeoff(param, lo, hi, points, sets, effects, json_path, plot) -> None:
    """Outcome and latch angle per value, and the acceptable range (latch qW in [40, 60] deg) by bisection.

    --to must be greater than --from (the sweep runs upwards; angles may be given in deg).
    """
    from ..models.sweep import acceptable_range

    model = make_model("takeoff", effects)
    spec = model.params()
    if param in spec:  # an unknown name is reported by the sweep itself; units are checked against it
        lo = spec[param].coerce(lo) if not isinstance(lo, Quantity) else lo.to(spec[param].unit, name="--from")
        hi = spec[param].coerce(hi) if not isinstance(hi, Quantity) else hi.to(spec[param].unit, name="--to")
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
        unit_p = spec[param].unit if param in spec else ""
        click.echo(f"{param + (' [deg]' if is_angle else f' [{unit_p}]'):>14} {'outcome':<9} {'latch [s]':>9} "
                   f"{'latch qW [deg]':>14}")
        for r in rows:
            v = r["value_deg"] if is_angle else r["value"]
            lt = "-" if r["latch_time_s"] is None else f"{r['latch_time_s']:.4f}"
            la = "-" if r["latch_angle_deg"] is None else f"{r['latch_angle_deg']:.2f}"
            click.echo(f"{v:14.5g} {r['outcome']:<9} {lt:>9} {la:>14}")
        click.echo(f"sweep {param}: {points} points, outcomes {counts}; acceptable range {shown} "
                   f"(latch times in model time, 0 at the motor command)")
    write_json(out, json_path)
    if plot:
        from ..report.figures_models import takeoff_sweep_figure

        save_figure(takeoff_sweep_figure(res), plot)


def _display(value: float | None, unit: str) -> float | None:
    return None if value is None else (math.degrees(value) if unit == "rad" else value)


@command.command("righting")
@click.option("--param", default="qC", show_default=True,
              help="Parameter to sweep: qC, t_c, T_ss or any docs/model.md symbol of the righting model.")
@click.option("--from", "lo", type=QuantityType(), default="-20deg", show_default=True,
              help="First value (SI, or with a unit).")
@click.option("--to", "hi", type=QuantityType(), default="10deg", show_default=True, help="Last value.")
@click.option("--points", type=click.IntRange(min=2, max=MAX_RIGHTING_POINTS), default=31, show_default=True,
              help="Grid points.")
@click.option("--tol", type=QuantityType(), default=None,
              help="Bisection tolerance (SI or with a unit; default qC 0.0005deg, t_c 20us, T_ss 0.0002N, "
                   "else 1e-6 of the span).")
@set_option
@effect_option
@json_option
@figure_option
def righting(param, lo, hi, points, tol, sets, effects, json_path, plot) -> None:
    """Outcome per value and the acceptable (righted) range by bisection (docs/model.md §8.8, Fig. 9 analogue).

    Each grid point is a full righting run (docs/model.md §8); every change between righted and another
    outcome is bisected. --to must be greater than --from; angles may be given in deg.
    """
    from ..models.righting_sweep import righting_range

    model = righting_model(effects)
    spec = model.params()
    if param in spec:
        check_range("--from", lo, "--to", hi, spec[param].unit)
    res = righting_range(model, param, lo, hi, points=points, params=parse_set(sets), tol=tol)
    unit = res["unit"]
    shown = "deg" if unit == "rad" else unit

    def opt(v):
        return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else v

    rows = []
    for r in res["table"].to_dict("records"):
        rows.append({"value": _display(r[param], unit), "value_si": r[param], "outcome": r["outcome"],
                     **{k: opt(r[k]) for k in ("t_vertical_s", "t_righted_s", "t_settled_s", "latch_face",
                                               "latch_time_s", "latch_angle_deg", "qW_min_deg")}})
    rng = res["acceptable_range"]
    out = {"param": param, "unit": shown, "points": rows,
           "boundaries": [_display(b, unit) for b in res["boundaries"]],
           "acceptable_range": None if rng is None else [_display(v, unit) for v in rng],
           "acceptable_range_unit": shown, "acceptable_range_si": rng, "si_unit": unit,
           "effects": [e.name for e in model.effects]}
    if json_path != "-":
        click.echo(f"{param + ' [' + shown + ']':>14} {'outcome':>12} {'t_V [s]':>8} {'t_U [s]':>8} latch")
        for r in rows:
            latch = "-" if r["latch_face"] is None else f"{r['latch_face']} {r['latch_time_s']:.4f} s"
            tv = "-" if r["t_vertical_s"] is None else f"{r['t_vertical_s']:.4f}"
            tu = "-" if r["t_righted_s"] is None else f"{r['t_righted_s']:.4f}"
            click.echo(f"{r['value']:14.6g} {r['outcome']:>12} {tv:>8} {tu:>8} {latch}")
        lo_hi = out["acceptable_range"]
        text = "none" if rng is None else f"[{lo_hi[0]:.6g}, {lo_hi[1]:.6g}] {shown}"
        click.echo(f"acceptable range (righted) of {param}: {text}")
    write_json(out, json_path)
    if plot:
        from ..report.figures_righting import righting_sweep_figure

        save_figure(righting_sweep_figure(res), plot)


@command.command("impact")
@click.option("--velocity-from", "v_lo", type=QuantityType("m/s"), default=2.0, show_default=True, help="[m/s]")
@click.option("--velocity-to", "v_hi", type=QuantityType("m/s"), default=10.0, show_default=True, help="[m/s]")
@click.option("--points", type=click.IntRange(min=1, max=MAX_IMPACT_POINTS), default=9, show_default=True,
              help="Velocities (1: --velocity-from only).")
@click.option("--geometry", type=click.Choice(["wedge", "cone"]), default="wedge", show_default=True)
@set_option
@effect_option
@json_option
@figure_option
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

        save_figure(impact_sweep_figure(table), plot)
