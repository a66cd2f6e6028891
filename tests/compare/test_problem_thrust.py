"""ComparisonProblem on thrust trials simulated from a known truth."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare.problem import ComparisonProblem
from suwave_analysis.errors import FitError, ParameterError, UnknownKindError


def test_same_model_fits_to_the_noise_floor(make_thrust_trial, rng) -> None:
    trials = [make_thrust_trial(f"t{i}", rng, t_cmd=0.4 + 0.1 * i, tare=0.1 * i) for i in range(3)]
    prob = ComparisonProblem(trials, "thrust", fit=["T_ss", "tau"])
    res = prob.fit()
    assert res.success
    # weighted residual: unit variance at the truth
    assert res.rmse == pytest.approx(1.0, abs=0.06)
    assert res.values["T_ss"] == pytest.approx(8.5, abs=0.01)
    assert res.values["tau"] == pytest.approx(0.1, abs=0.002)
    for i, m in enumerate(prob.measurements):
        assert res.values[f"{m.name}:tare"] == pytest.approx(0.1 * i, abs=0.005)
    # predict returns (t, predicted, measured) in the file clock
    t, pred, meas = prob.predict()["t1"]["thrust"]
    assert t[0] == pytest.approx(0.2, abs=1e-9) and t[-1] == pytest.approx(2.5, abs=1e-3)  # tare lead-in
    # the command column steps at 0.5 s: the command time is the midpoint of the samples around it (kinds.thrust)
    assert prob.measurements[1].window == (pytest.approx(0.5 - 0.0005), pytest.approx(2.5 - 0.0005))
    assert np.sqrt(np.mean((pred - meas) ** 2)) == pytest.approx(0.02, rel=0.1)


def test_command_time_is_estimated_when_unknown_and_reported(make_thrust_trial, rng) -> None:
    trial = make_thrust_trial("x", rng, t_cmd=0.737, command=False)
    prob = ComparisonProblem([trial], "thrust")
    nu = prob.nuisance()["x"]["t_cmd"]
    assert nu["source"] == "estimated" and nu["free"]
    assert nu["value"] == pytest.approx(0.737, abs=0.003)  # the coarse grid
    prob.fit()
    assert prob.nuisance()["x"]["t_cmd"]["value"] == pytest.approx(0.737, abs=0.0005)  # refined


def test_command_column_and_sidecar_fix_the_command_time(make_thrust_trial, rng) -> None:
    a = make_thrust_trial("a", rng, t_cmd=0.6)
    b = make_thrust_trial("b", rng, t_cmd=0.6, command=False, sidecar_t=True)
    prob = ComparisonProblem([a, b], "thrust")
    nu = prob.nuisance()
    assert nu["a"]["t_cmd"]["source"] == "esc column" and nu["a"]["t_cmd"]["free"]  # within one sample
    assert prob.params["a:t_cmd"].lower == pytest.approx(0.6 - 0.0015) and not prob.params["b:t_cmd"].vary
    assert nu["b"]["t_cmd"]["source"] == "sidecar" and nu["b"]["t_cmd"]["value"] == 0.6


def test_fitting_t0_holds_an_unknown_command_time(make_thrust_trial, rng) -> None:
    prob = ComparisonProblem([make_thrust_trial("x", rng, command=False)], "thrust", fit=["t0"])
    assert not prob.params["x:t_cmd"].vary


def test_gaps_are_missing_data_not_zeros(make_thrust_trial, rng) -> None:
    trial = make_thrust_trial("g", rng)
    y = np.array(trial.recording.tables["thrust"].columns["thrust"])
    y[800:1200] = np.nan
    from compare_fakes import make_trial
    from suwave_analysis.data import Table

    tab = trial.recording.tables["thrust"]
    g = make_trial("g", "thrust", {"thrust": Table("thrust", tab.t_s, {"thrust": y, "esc": tab.columns["esc"]},
                                                   {"thrust": "N", "esc": "s"})})
    full = ComparisonProblem([trial], "thrust")
    gap = ComparisonProblem([g], "thrust")
    assert gap.n_residuals == full.n_residuals - 400
    r = gap.fit()
    assert np.all(np.isfinite(r.residual)) and r.rmse == pytest.approx(1.0, abs=0.1)


def test_perturbed_model_leaves_a_large_residual(make_thrust_trial, rng) -> None:
    trial = make_thrust_trial("p", rng, tau=0.15)
    prob = ComparisonProblem([trial], "thrust")  # tau held at 0.10
    assert prob.fit().rmse > 5.0


def test_errors_name_what_is_wrong(make_thrust_trial, rng) -> None:
    trial = make_thrust_trial("e", rng)
    with pytest.raises(ParameterError, match="not a parameter"):
        ComparisonProblem([trial], "thrust", fit=["nope"])
    with pytest.raises(UnknownKindError, match="unknown kind 'bogus'; expected one of 'impact', 'takeoff', 'thrust'"):
        ComparisonProblem([trial], "bogus")
    with pytest.raises(FitError, match="thrust trial"):
        ComparisonProblem([trial], "impact") if False else ComparisonProblem(
            [trial.__class__(trial.path, "e", "impact", trial.recording)], "thrust")


def test_signals_frame_has_states_at_measurement_times(make_thrust_trial, rng) -> None:
    prob = ComparisonProblem([make_thrust_trial("s", rng)], "thrust")
    df = prob.signals()["s"]
    assert list(df.columns[:3]) == ["t_from_command_s", "T", "dT_dt"]
    assert df.index.name == "t_s" and len(df) == prob.n_residuals


def test_a_missing_dead_time_fails_most_in_onset_and_rise(make_thrust_trial, rng) -> None:
    from suwave_analysis.compare.report import compare

    trial = make_thrust_trial("late", rng, t0=0.08, sidecar_t=True, command=False)  # 30 ms later than the model
    rep = compare([trial], "thrust")
    ratio = {f.phase: f.ratio for f in rep.trials[0].findings if f.phase != "window"}
    assert max(ratio, key=ratio.get) in ("onset", "rise")
    assert ratio["rise"] > 3 * ratio["steady state"]
    assert compare([trial], "thrust", effects=["dead_time"]).findings() == []


def test_vibration_is_noise_above_the_band_unless_asked_otherwise(make_thrust_trial, rng) -> None:
    vib = lambda t: 0.05 * np.sin(2 * np.pi * 160.0 * t)  # noqa: E731  (a propeller's vibration)
    trial = make_thrust_trial("v", rng, extra=vib)
    band = ComparisonProblem([trial], "thrust")
    white = ComparisonProblem([trial], "thrust", options={"noise_band_hz": None})
    s_band = band.measurements[0].channels["thrust"].sigma
    s_white = white.measurements[0].channels["thrust"].sigma
    # a line above the band is counted in full and then scaled like white noise: up to ~12 % high
    assert s_band == pytest.approx(np.sqrt(0.02 ** 2 + 0.05 ** 2 / 2), rel=0.15)
    assert s_white == pytest.approx(0.02, rel=0.15)
    assert band.fit().rmse == pytest.approx(1.0, abs=0.15) and white.fit().rmse > 1.5
