"""Thrust-step fits (docs/model.md §1.3): accuracy on the synthetic base log, multi-step logs, pooled fits,
calibrated intervals and clear failures."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from suwave_analysis.data import Recording, Table
from suwave_analysis.errors import FitError
from suwave_analysis.fit.thrust import fit_thrust, fit_thrust_step
from suwave_analysis.ingest.campaign import Trial
from suwave_analysis.models.thrust import thrust_step
from suwave_analysis.synth.sensors import Noise, thrust_stand

TRUTH = {"T_ss": 8.5, "tau": 0.1, "t0": 0.05}


def base_log(seed: int, noise: Noise | None = None, duration_s: float = 3.0):
    """docs/model.md §1.3's synthetic base log: 1 kHz, 0.02 N noise, propeller vibration, step at 0.5 s."""
    rng = np.random.default_rng(seed)
    return thrust_stand(lambda t: thrust_step(t, 8.5, 0.1, 0.05), noise=noise or Noise(), rng=rng,
                        duration_s=duration_s)


def make_trial(t, thrust, command=None, name="stand", config=None) -> Trial:
    cols = {"thrust": np.asarray(thrust, float)}
    units = {"thrust": "N"}
    if command is not None:
        cols["command"] = np.asarray(command, float)
        units["command"] = "1"
    rec = Recording(path=f"{name}.csv", format="thrust_plain", tables={"thrust": Table("thrust", t, cols, units)},
                    sha256="0" * 64)
    return Trial(path=rec.path, name=name, kind="thrust", recording=rec, config=dict(config or {}))


def test_base_log_meets_the_model_md_tolerances() -> None:
    t, cmd, T, _ = base_log(0)
    st = fit_thrust_step(t, T, 0.5)
    v = st.fit.values
    assert abs(v["T_ss"] - 8.5) < 0.005 and abs(v["tau"] - 0.1) < 0.001 and abs(v["t0"] - 0.05) < 0.0005
    # the paper procedure (filtered) shows the filter's smear: tau ~ +0.9 ms, t0 ~ -0.5 ms (docs/model.md: 0.1008, 0.0495)
    p = st.paper.values
    assert abs(p["T_ss"] - 8.5) < 0.005
    assert 0.1004 < p["tau"] < 0.1012 and 0.0490 < p["t0"] < 0.0499
    assert 0.03 < st.rms_N < 0.06  # docs/model.md §1.2: ~0.04 N rms residual from the smear and vibration
    d = st.to_dict()
    assert set(d["T_ss_N"]) == {"value", "unit", "stderr", "ci95", "lower", "upper", "at_bound", "vary", "source"}
    assert d["tau_s"]["ci95"][0] < 0.1 < d["tau_s"]["ci95"][1]
    assert (d["T_ss_N"]["unit"], d["tau_s"]["unit"], d["t0_s"]["unit"]) == ("N", "s", "s")
    assert d["tau_s"]["at_bound"] is False and "least-squares fit" in d["tau_s"]["source"]


def test_fixed_t0_and_detected_command(rng) -> None:
    t, cmd, T, _ = base_log(1)
    rep = fit_thrust([make_trial(t, T, cmd)], t0_free=False, t0_s=0.05, pooled=False)
    st = rep.logs[0]
    # the step lies between the samples at 0.499 and 0.500 s: the midpoint, known to ±0.5 ms
    assert st.command_source == "command" and st.t_command_s == pytest.approx(0.4995)
    assert st.fit.values["t0"] == 0.05 and "t0" not in st.fit.free
    assert abs(st.fit.values["tau"] - 0.1) < 0.001
    assert st.t_command_resolution_s == pytest.approx(0.001)


def test_several_steps_in_one_file_and_a_reversed_stand(rng) -> None:
    t = np.arange(0, 6, 0.001)
    cmd = np.where(t >= 1.0, 0.5, 0.0) + np.where(t >= 3.5, 0.5, 0.0)
    T = thrust_step(t - 1.0, 4.0, 0.08, 0.04) + thrust_step(t - 3.5, 4.5, 0.12, 0.03)
    meas = -(T + rng.normal(0, 0.02, t.size)) + 1.3  # mounted the other way round, with an offset
    rep = fit_thrust([make_trial(t, meas, cmd)], pooled=False)
    assert [s.step for s in rep.logs] == [0, 1] and not rep.failures
    a, b = rep.logs
    assert a.sign == -1.0 and any("negative" in n for n in a.notes)
    assert a.fit.values["T_ss"] == pytest.approx(4.0, abs=0.01) and a.fit.values["tau"] == pytest.approx(0.08, abs=1e-3)
    assert b.fit.values["T_ss"] == pytest.approx(4.5, abs=0.01) and b.fit.values["t0"] == pytest.approx(0.03, abs=1e-3)
    assert b.t_command_s == pytest.approx(3.5 - 0.0005)  # midpoint of the sample interval of the step


def test_pooled_fit_and_trial_bootstrap() -> None:
    trials = []
    for s in range(4):
        t, cmd, T, _ = base_log(10 + s)
        trials.append(make_trial(t, T, cmd, name=f"stand{s}"))
    rep = fit_thrust(trials, bootstrap=6, seed=2)
    assert rep.pooled is not None and len(rep.logs) == 4
    for name, truth in TRUTH.items():
        assert rep.pooled.values[name] == pytest.approx(truth, abs={"T_ss": 0.005, "tau": 0.001, "t0": 0.0005}[name])
    d = rep.to_dict()
    assert set(d) >= {"logs", "pooled", "failures"}
    assert set(d["pooled"]) >= {"T_ss_N", "tau_s", "t0_s", "rms_N", "bootstrap"}
    assert d["pooled"]["bootstrap"]["n_boot"] == 6
    json.dumps(d)  # JSON-ready
    assert "pooled" in str(rep)


def test_failures_are_named_and_the_batch_continues() -> None:
    t, cmd, T, _ = base_log(3)
    good = make_trial(t, T, cmd, name="good")
    flat = make_trial(t, np.random.default_rng(0).normal(0, 0.02, t.size), np.zeros_like(t), name="no_step")
    nocmd = make_trial(t, T, None, name="no_command")
    short_t = np.arange(0, 0.36, 0.001)
    short = make_trial(short_t, thrust_step(short_t - 0.31, 8.5, 0.1, 0.05), None, name="short",
                       config={"t_command_s": 0.31})
    rep = fit_thrust([good, flat, nocmd, short])
    assert [s.trial for s in rep.logs] == ["good"]
    errs = {f: str(e) for f, e in rep.failures}
    assert len(errs) == 3
    assert "no throttle step" in errs["no_step.csv"] and "'command'" in errs["no_step.csv"]
    assert "no t_command_s" in errs["no_command.csv"]
    assert "too short for the order-6, 8 Hz filter" in errs["short.csv"]
    assert all(isinstance(e, FitError) for _, e in rep.failures)
    assert rep.to_dict()["failures"][0].keys() == {"file", "error"}


def test_cutoff_above_nyquist_is_a_clear_failure() -> None:
    t = np.arange(0, 10, 0.1)  # 10 Hz stand
    T = thrust_step(t - 4.0, 2.0, 0.3, 0.0)
    rep = fit_thrust([make_trial(t, T, None, config={"t_command_s": 4.0})])
    assert not rep.logs and "fs/2" in str(rep.failures[0][1]) and "--cutoff" in str(rep.failures[0][1])
    ok = fit_thrust([make_trial(t, T, None, config={"t_command_s": 4.0})], cutoff_hz=2.0, filter_order=2)
    assert ok.logs and ok.logs[0].fit.values["T_ss"] == pytest.approx(2.0, abs=0.01)


def test_interval_coverage_on_60_logs_loose_band() -> None:
    """The reported 95 % intervals cover the truth on 60 seeded base logs (the 200-log run with its
    tight band is benchmarks/bench_fit_coverage.py)."""
    hits = {k: 0 for k in TRUTH}
    n = 60
    for seed in range(1000, 1000 + n):
        t, _, T, _ = base_log(seed, duration_s=2.0)
        st = fit_thrust_step(t, T, 0.5)
        for k, truth in TRUTH.items():
            lo, hi = st.fit.ci95[k]
            hits[k] += lo <= truth <= hi
    for k, h in hits.items():
        assert 0.83 <= h / n <= 1.0, (k, h / n)


def test_synthetic_campaign_through_load_trials(tmp_path) -> None:
    from suwave_analysis.synth import make_campaign

    make_campaign(tmp_path, "thrust", 3, seed=4, thrust_format="plain")
    rep = fit_thrust([tmp_path])
    assert len(rep.logs) == 3 and not rep.failures
    for s in rep.logs:
        assert abs(s.fit.values["T_ss"] - 8.5) < 0.005 and abs(s.fit.values["tau"] - 0.1) < 0.001
        assert math.isfinite(s.fit.stderr["t0"])
