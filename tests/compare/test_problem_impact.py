"""ComparisonProblem on drop tests simulated with the impact model."""

from __future__ import annotations

import numpy as np
import pytest
from compare_fakes import make_trial

from suwave_analysis.compare.problem import ComparisonProblem
from suwave_analysis.compare.report import compare
from suwave_analysis.errors import FitError
from suwave_analysis.models.impact import ImpactModel


def _trial(name, table, **cfg):
    return make_trial(name, "impact", {"accel": table}, cfg)


def test_same_model_fits_to_the_noise_and_recovers_nuisance(make_drop_table, rng) -> None:
    trials, truth = [], []
    for i, v in enumerate((3.0, 6.5, 9.5)):
        tab, te = make_drop_table("accel", rng, v0=v, bias=0.1 * (i - 1))
        trials.append(_trial(f"d{i}", tab, impact_velocity_mps=round(v * 1.02, 3)))  # a 2 % speed error
        truth.append((te, v, 0.1 * (i - 1)))
    prob = ComparisonProblem(trials, "impact")
    res = prob.fit()
    assert res.success and res.rmse == pytest.approx(1.0, abs=0.15)  # the noise floor is known to ~5 %
    for m, (te, v, b) in zip(prob.measurements, truth):
        assert res.values[f"{m.name}:t_entry"] == pytest.approx(te, abs=3e-4)
        assert res.values[f"{m.name}:v0"] == pytest.approx(v, rel=0.01)
        assert res.values[f"{m.name}:bias"] == pytest.approx(b, abs=0.05)
        assert m.window[1] - m.window[0] == pytest.approx(ImpactModel().simulate(None, v).t_C_s + 0.03, abs=0.003)
    rep = compare(trials, "impact")
    assert rep.findings() == []
    for t in rep.trials:
        ev = {e["event"]: e for e in t.events}
        assert abs(ev["peak_decel"]["error"]) < 0.03 * ev["peak_decel"]["measured"]
        assert abs(ev["max_depth"]["error"]) < 0.01
        assert t.channels["specific_force"].fit_percent > 95


def test_perturbed_drag_is_found_in_the_velocity_dominated_phases(make_drop_table, rng) -> None:
    from dataclasses import replace

    tab, _ = make_drop_table("accel", rng, v0=9.0, noise=0.2)
    trial = _trial("p", tab, impact_velocity_mps=9.0)
    assert compare([trial], ImpactModel()).findings() == []

    class LowDrag(ImpactModel):
        def base_params(self):
            p = super().base_params()
            return p.replace(replace(p["C_V"], value=35.0))

    rep = compare([trial], LowDrag())
    phases = {f.phase for f in rep.findings() if f.phase != "window"}
    assert phases & {"entry", "peak", "plateau"}
    assert rep.trials[0].channels["specific_force"].ratio > 3
    peak = {e["event"]: e for e in rep.trials[0].events}["peak_decel"]
    assert peak["error"] < -1.0  # less drag: the model under-predicts the peak (v0 compensates partly)


def test_fitting_a_model_parameter_recovers_it(make_drop_table, rng) -> None:
    tabs = [make_drop_table("accel", rng, v0=v)[0] for v in (5.0, 8.0)]
    trials = [_trial(f"f{i}", t, impact_velocity_mps=v) for i, (t, v) in enumerate(zip(tabs, (5.0, 8.0)))]
    res = ComparisonProblem(trials, "impact", fit=["C_V"]).fit()
    assert res.values["C_V"] == pytest.approx(50.0, rel=0.03)


def test_decel_axis_multi_drop_and_speed_sources(make_drop_table, rng) -> None:
    a, _ = make_drop_table("drop1", rng, v0=4.0, axis="-z")
    b, _ = make_drop_table("drop2", rng, v0=7.0, axis="-z")
    multi = make_trial("mat", "impact", {"drop1": a, "drop2": b}, {"decel_axis": "-z", "drop_height_m": 2.0})
    prob = ComparisonProblem([multi], "impact")
    assert [m.name for m in prob.measurements] == ["mat/drop1", "mat/drop2"]
    # the one precedence (kinds.impact): the measured free fall of each drop beats the rig's nominal height
    for m, v in (("mat/drop1", 4.0), ("mat/drop2", 7.0)):
        src = prob.nuisance()[m]["v0"]
        assert src["source"].startswith("free fall") and src["value"] == pytest.approx(v, rel=0.02)
    short, _ = make_drop_table("accel", rng, v0=1.5)  # 0.15 s of free fall: too short, the height decides
    src = ComparisonProblem([_trial("h", short, drop_height_m=2.0)], "impact").nuisance()["h"]["v0"]
    assert src["source"] == "sidecar drop_height_m" and src["value"] == pytest.approx(np.sqrt(2 * 9.81 * 2.0))
    c, _ = make_drop_table("accel", rng, v0=6.0, t_rest=0.2)
    ff = ComparisonProblem([_trial("ff", c)], "impact").nuisance()["ff"]["v0"]
    assert ff["source"].startswith("free fall") and ff["value"] == pytest.approx(6.0, rel=0.05)


def test_missing_entry_speed_is_refused_with_what_is_missing(make_drop_table, rng) -> None:
    tab, _ = make_drop_table("accel", rng, v0=1.5)  # 0.15 s of free fall: too short to estimate the speed
    with pytest.raises(FitError, match="impact_velocity_mps"):
        ComparisonProblem([_trial("short", tab)], "impact")


def test_gaps_in_the_accelerometer_are_missing_data(make_drop_table, rng) -> None:
    tab, _ = make_drop_table("accel", rng, v0=8.0)
    cols = {k: np.array(v) for k, v in tab.columns.items()}
    i = int(np.argmax(cols["a_x"]))
    cols["a_x"][i - 5:i + 5] = np.nan
    from suwave_analysis.data import Table

    g = Table("accel", tab.t_s, cols, dict(tab.units), dict(tab.meta))
    prob = ComparisonProblem([_trial("g", g, impact_velocity_mps=8.0)], "impact")
    res = prob.fit()
    assert np.isfinite(res.residual).all() and res.rmse == pytest.approx(1.0, abs=0.2)
    assert prob.measurements[0].channels["specific_force"].mask.sum() == prob.n_residuals
