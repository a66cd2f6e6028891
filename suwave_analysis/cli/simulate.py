"""``suwave simulate takeoff|righting|impact|thrust``: run one model, print the outcome, write JSON/plots/CSV."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import click

from ..kinds.registry import make_model
from ._common import (QuantityType, check_output_samples, effect_option, figure_option, json_option, parse_set,
                      save_figure, set_option, write_json)

_method = click.option("--method", type=click.Choice(["auto", "fast", "reference"]), default="auto",
                       show_default=True, help="Compiled integrator or scipy solve_ivp reference.")


def righting_model(effects: tuple[str, ...]):
    """The righting model (docs/model.md §8) with the effects given on the command line.

    Built directly, not through the kind factory: righting is a model here, not yet a trial kind
    (issue 17 item 3).
    """
    from ..models.effects import load_effect
    from ..models.righting import RightingModel

    model = RightingModel()
    for spec in effects:
        model = model + load_effect(spec, "righting")
    return model


def _write_outputs(res: Any, trajectory: str | None, plot: str | None, module: str, figure: str,
                  markers: bool = True) -> None:
    """A run's ``--trajectory`` CSV (states, signals and, for a planar run, marker positions) and ``--plot``."""
    if trajectory:
        df = res.to_pandas().join(res.marker_positions()) if markers else res.to_pandas()
        Path(trajectory).parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(trajectory)
    if plot:
        import importlib

        save_figure(getattr(importlib.import_module(f"suwave_analysis.report.{module}"), figure)(res), plot)


def _fmt(v: Any) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.6g}"


@click.group("simulate")
def command() -> None:
    """Simulate a model (takeoff, righting, impact, thrust) with optional effects."""


@command.command("takeoff")
@set_option
@effect_option
@click.option("--t-end", type=QuantityType("s"), default=1.2, show_default=True, help="End time [s].")
@_method
@json_option
@figure_option
@click.option("--trajectory", metavar="CSV", default=None, type=click.Path(dir_okay=False),
              help="Write states, derived signals and marker positions (every 1 ms) to CSV.")
def takeoff(sets, effects, t_end, method, json_path, plot, trajectory) -> None:
    """Passive takeoff from the water (docs/model.md §2): outcome, latch time and angle."""
    check_output_samples("--t-end", t_end, 1e-3)  # the 1 ms output grid
    model = make_model("takeoff", effects)
    res = model.simulate(parse_set(sets), t_end=t_end, method=method)
    out = {"outcome": res.outcome,
           "latch_time_s": res.latch_time_s if res.latched else None,
           "latch_angle_deg": res.latch_angle_deg if res.latched else None,
           "qW_max_deg": res.qW_max_deg, "stop_reason": res.stop_reason, "method": res.method,
           "params": res.params, "effects": list(res.effects)}
    if json_path != "-":
        click.echo(f"outcome {res.outcome}: latch at {_fmt(out['latch_time_s'])} s, "
                   f"qW = {_fmt(out['latch_angle_deg'])} deg (max qW {res.qW_max_deg:.2f} deg, "
                   f"stopped: {res.stop_reason})")
    write_json(out, json_path)
    _write_outputs(res, trajectory, plot, "figures_models", "takeoff_figure")


def righting_summary(res: Any, trajectory: bool = False) -> dict[str, Any]:
    """The ``simulate righting --json`` record of a RightingResult (docs/model.md §8.6 events)."""
    out = res.summary()
    keys = ("outcome", "t_vertical_s", "t_righted_s", "t_settled_s", "latch_face", "latch_time_s",
            "initial_state")
    rec = {k: out[k] for k in keys}
    rec.update({k: v for k, v in out.items() if k not in keys})
    if trajectory:
        rec["trajectory"] = {"t_s": res.t_s.tolist(), "x_m": res.x.tolist(), "y_m": res.y.tolist(),
                             "qW_deg": [math.degrees(v) for v in res.qW], "qB_deg": [math.degrees(v) for v in res.qB],
                             "T_N": res.T.tolist()}
    return rec


@command.command("righting")
@set_option
@effect_option
@click.option("--start", type=click.Choice(["hanging", "latched", "forward"]), default="hanging",
              show_default=True, help="Capsized equilibrium to start from (docs/model.md §8.3).")
@click.option("--t-end", type=QuantityType(), default=4.0, show_default=True, help="End time [s].")
@_method
@json_option
@figure_option
@click.option("--trajectory", metavar="CSV", default=None, type=click.Path(dir_okay=False),
              help="Write states, derived signals and marker positions (every 1 ms) to CSV.")
@click.option("--with-trajectory", is_flag=True,
              help="Add the trajectory (t, x, y, qW, qB, T every 1 ms) to the JSON record.")
def righting(sets, effects, start, t_end, method, json_path, plot, trajectory, with_trajectory) -> None:
    """Righting of a capsized wing (docs/model.md §8): outcome, t_V, time to right t_U, latch face.

    Starts from the capsized equilibrium ``--start`` (solved for the parameters), fires the §8.4
    throttle pulse (step cut at t_c) and classifies the last second of the run: righted,
    not_righted, tumble or dive.
    """
    check_output_samples("--t-end", t_end, 1e-3)
    model = righting_model(effects)
    res = model.simulate(parse_set(sets), t_end=t_end, start=start, method=method)
    out = righting_summary(res, with_trajectory)
    if json_path != "-":
        face = f"{res.latch_face} face at {_fmt(out['latch_time_s'])} s" if res.latch_face else "no latch"
        click.echo(f"outcome {res.outcome}: vertical at {_fmt(out['t_vertical_s'])} s, righted (qW = 10 deg) "
                   f"at {_fmt(out['t_righted_s'])} s, settled from {_fmt(out['t_settled_s'])} s; {face} "
                   f"(start {start}: y = {out['initial_state']['y_m']:.7f} m, qW = "
                   f"{out['initial_state']['qW_deg']:.4f} deg, qB = {out['initial_state']['qB_deg']:.4f} deg)")
    write_json(out, json_path)
    _write_outputs(res, trajectory, plot, "figures_righting", "righting_figure")


def impact_summary(res: Any) -> dict[str, Any]:
    """The ``simulate impact --json`` record of an ImpactResult (with the §4 root stress)."""
    from ..models.structure import root_stress

    rs = root_stress(res.peak_decel_mps2, m=res.params["m"], e=res.params["e"])
    return {"velocity_mps": res.v0_mps, "max_depth_m": res.x_max_m, "peak_decel_mps2": res.peak_decel_mps2,
            "peak_decel_g": res.peak_decel_mps2 / res.params["g"], "t_peak_s": res.t_peak_s,
            "x_peak_m": res.x_peak_m, "plateau_mps2": res.plateau_mps2, "a_C_mps2": res.a_C_mps2,
            "t_C_s": res.t_C_s, "root_moment_Nm": rs.moment_Nm, "root_stress_pa": rs.stress_pa,
            "safety_factor": rs.safety_factor, "geometry": res.geometry, "method": res.method,
            "params": res.params, "effects": list(res.effects)}


@command.command("impact")
@click.option("--velocity", type=QuantityType("m/s"), default=10.0, show_default=True, help="Entry speed [m/s].")
@click.option("--geometry", type=click.Choice(["wedge", "cone"]), default="wedge", show_default=True,
              help="Nose geometry.")
@set_option
@effect_option
@click.option("--t-end", type=QuantityType("s"), default=None, help="End time [s] (default: stop at v = 0).")
@_method
@json_option
@figure_option
@click.option("--trajectory", metavar="CSV", default=None, type=click.Path(dir_okay=False),
              help="Write depth, velocity, deceleration and specific force (0.1 ms grid) to CSV.")
def impact(velocity, geometry, sets, effects, t_end, method, json_path, plot, trajectory) -> None:
    """Nose-first water impact (docs/model.md §3): peak, plateau, depth, root stress (§4)."""
    if t_end is not None:
        check_output_samples("--t-end", t_end, 1e-4)  # the model's 0.1 ms grid (docs/model.md §3.2)
    model = make_model("impact", effects, geometry=geometry)
    res = model.simulate(parse_set(sets), v0=velocity, t_end=t_end, method=method)
    out = impact_summary(res)
    if json_path != "-":
        click.echo(f"impact {velocity:g} m/s: peak {res.peak_decel_mps2:.4g} m/s^2 at {res.t_peak_s:.4f} s, "
                   f"plateau {_fmt(res.plateau_mps2)} m/s^2, max depth {res.x_max_m:.4f} m at "
                   f"{res.t_C_s:.4f} s; root stress {out['root_stress_pa'] / 1e3:.1f} kPa "
                   f"(safety factor {out['safety_factor']:.2f})")
    write_json(out, json_path)
    _write_outputs(res, trajectory, plot, "figures_models", "impact_figure", markers=False)


@command.command("thrust")
@set_option
@effect_option
@click.option("--t-end", type=QuantityType("s"), default=1.0, show_default=True, help="End time [s].")
@json_option
@figure_option
@click.option("--trajectory", metavar="CSV", default=None, type=click.Path(dir_okay=False),
              help="Write the thrust every 1 ms to CSV.")
def thrust(sets, effects, t_end, json_path, plot, trajectory) -> None:
    """Thrust step response (docs/model.md §1)."""
    import numpy as np

    n = check_output_samples("--t-end", t_end, 1e-3)  # the 1 ms output grid
    model = make_model("thrust", effects)
    t = np.linspace(0.0, t_end, n)
    res = model.simulate(parse_set(sets), t)
    v = res.params
    T = res.thrust_N
    t63 = float(t[np.argmax(T >= (1 - math.exp(-1)) * v["T_ss"])]) if v["T_ss"] > 0 and T.max() > 0 else None
    out = {"T_ss": v["T_ss"], "tau": v["tau"], "t0": v["t0"], "thrust_final_N": float(T[-1]),
           "t_63_s": t63, "params": v, "effects": list(res.effects)}
    if json_path != "-":
        click.echo(f"thrust: T_ss {v['T_ss']:.4g} N, tau {v['tau']:.4g} s, onset {v['t0']:.4g} s; "
                   f"T({t_end:g} s) = {T[-1]:.4g} N")
    write_json(out, json_path)
    _write_outputs(res, trajectory, plot, "figures_models", "thrust_figure", markers=False)
