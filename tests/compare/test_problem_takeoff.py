"""ComparisonProblem and compare() on motion-capture takeoffs written by the synthetic generator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from compare_fakes import FakeTrial

from suwave_analysis.compare.problem import ComparisonProblem
from suwave_analysis.compare.report import compare
from suwave_analysis.data import Recording, Table
from suwave_analysis.ingest.campaign import load_trials
from suwave_analysis.synth import make_campaign


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    d = tmp_path_factory.mktemp("takeoff_clean")
    man = make_campaign(d, "takeoff", 2, seed=11, write_t_command=False)
    return load_trials([d]), man


@pytest.fixture(scope="module")
def aero(tmp_path_factory):
    d = tmp_path_factory.mktemp("takeoff_aero")
    make_campaign(d, "takeoff", 2, seed=12, hidden_effect="wing_aero")
    return load_trials([d])


def test_same_model_is_at_the_noise_floor_and_recovers_the_command_time(clean) -> None:
    trials, man = clean
    rep = compare(trials, "takeoff")
    assert rep.fit_summary["success"]
    assert rep.fit_summary["weighted_rmse"] == pytest.approx(1.0, abs=0.1)
    assert rep.findings() == []
    truth = {tr.path.stem: tr.truth for tr in man.trials}
    for t in rep.trials:
        nu = t.nuisance["t_cmd"]
        assert nu["source"] == "estimated" and nu["free"]
        assert nu["value"] == pytest.approx(truth[t.name]["t_command_s"], abs=1e-3)
        ev = {e["event"]: e for e in t.events}
        assert abs(ev["latch_time"]["error"]) < 0.004 and abs(ev["latch_angle"]["error"]) < 1.0
        # the prediction carries the trial's fitted nuisances (thrust level, angle at rest): near the truth
        assert ev["latch_angle"]["predicted"] == pytest.approx(truth[t.name]["latch_angle_deg"], abs=0.05)
        assert abs(t.nuisance["k_T"]["value"] - 1.0) < 0.01 and abs(t.nuisance["dqB0"]["value"]) < 0.005
        assert [p.name for p in t.phases] == ["emergence", "pre-latch", "latch", "post-latch"]
        x = t.channels["W1.x"]
        assert x.fit_percent > 99 and 0.8 < x.ratio < 1.25
        assert t.window[1] - t.window[0] == pytest.approx(truth[t.name]["latch_time_s"] + 0.2, abs=2e-3)


def test_markers_under_water_are_gaps_not_zeros(clean) -> None:
    trials, _ = clean
    prob = ComparisonProblem(trials[:1], "takeoff")
    m = prob.measurements[0]
    b3 = m.channels["B3.z"]
    assert not b3.mask.all() and b3.mask.any()  # the body's aft marker starts under water
    assert prob.n_residuals == sum(int(c.mask.sum()) for c in m.channels.values())
    r = prob.residual(prob.initial_values())
    assert np.isfinite(r).all()


def _moved(trial, dX=0.015, dY=-0.008, dZ=0.005, yaw_deg=2.0):
    """The same trial seen by a capture frame shifted and yawed about the vertical."""
    tab = trial.recording.tables["trajectories"]
    cols = {k: np.array(v, dtype=float) for k, v in tab.columns.items()}
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    for name in tab.meta.get("markers", []) or {k.rsplit(".", 1)[0] for k in cols}:
        X, Y = cols[f"{name}.x"].copy(), cols[f"{name}.y"].copy()
        cols[f"{name}.x"] = c * X - s * Y + dX
        cols[f"{name}.y"] = s * X + c * Y + dY
        cols[f"{name}.z"] = cols[f"{name}.z"] + dZ
    new = Table("trajectories", tab.t_s, cols, dict(tab.units), dict(tab.meta))
    rec = Recording(trial.path, trial.recording.format, {"trajectories": new}, trial.recording.sha256)
    return FakeTrial(trial.path, trial.name, "takeoff", rec, dict(trial.config), dict(trial.vehicle))


def test_capture_frame_offsets_and_yaw_are_recovered(clean) -> None:
    trials, _ = clean
    prob = ComparisonProblem([_moved(trials[0])], "takeoff")
    res = prob.fit()
    n = prob.measurements[0].name
    assert res.rmse == pytest.approx(1.0, abs=0.12)
    assert res.values[f"{n}:X0"] == pytest.approx(0.015, abs=1e-3)
    assert res.values[f"{n}:Y0"] == pytest.approx(-0.008, abs=1e-3)
    assert res.values[f"{n}:dZ"] == pytest.approx(0.005, abs=5e-4)
    assert math.degrees(res.values[f"{n}:yaw"]) == pytest.approx(2.0, abs=0.1)


def test_a_missing_effect_is_found_after_the_latch_and_the_effect_removes_it(aero) -> None:
    rep = compare(aero, "takeoff", effects=["wing_aero"])
    before = rep.before
    assert before is not None and before.fit_summary["weighted_rmse"] > 3
    phases = {f.phase for f in before.findings() if f.phase != "window"}
    assert "post-latch" in phases
    assert rep.fit_summary["weighted_rmse"] == pytest.approx(1.0, abs=0.1)
    assert rep.findings() == []
    df = rep.to_pandas()
    assert (df["rmse_before"] >= df["rmse"] * 0.98).all()
    d = rep.to_dict()
    assert d["before"]["summary"]["n_significant_findings"] > 0
    assert set(d["parameters"]) >= {"wing_aero.A_W"}


def test_marker_override_adds_a_channel(clean) -> None:
    trials, _ = clean
    t = trials[0]
    cfg = dict(t.config)
    markers = {k: dict(v) for k, v in cfg["markers"].items()}
    markers["W1"] = dict(markers["W1"], u_mm=-31.0)  # a replaced position (1 mm off the truth)
    cfg["markers"] = markers
    moved = FakeTrial(t.path, t.name, "takeoff", t.recording, cfg, dict(t.vehicle))
    prob = ComparisonProblem([moved], "takeoff")
    prob.fit()
    rep = compare([moved], "takeoff")
    assert rep.trials[0].channels["W1.x"].ratio > rep.trials[0].channels["W3.x"].ratio


def test_marker_tracks_match_the_models_marker_positions() -> None:
    from suwave_analysis.kinds.takeoff import marker_set, marker_tracks
    from suwave_analysis.models.takeoff import TakeoffModel

    res = TakeoffModel().simulate(t_end=0.6)
    ms = marker_set(None)
    ours = marker_tracks(res.x, res.y, res.qW, res.qB, ms)
    ref = res.marker_positions({m: {"body": b, "u": u, "v": v, "z": z} for m, (b, u, v, z) in ms.items()}, frame="N")
    for m, p in ours.items():
        np.testing.assert_allclose(p, ref[[f"{m}.x", f"{m}.y", f"{m}.z"]].to_numpy(), atol=1e-12)


@pytest.mark.parametrize("phase", [0.0, 0.3, 0.7])
def test_latch_time_from_a_sampled_hinge_angle(phase: float) -> None:
    from suwave_analysis.kinds.takeoff import latch_time

    dt = 0.005
    t = (np.arange(0, 120) + phase) * dt
    t_l = 0.3912
    qB = np.where(t < t_l, 0.7 * (t_l - t) + 3.0 * (t_l - t) ** 2, 0.0)  # closes at a changing rate, then held
    qB = qB + np.random.default_rng(1).normal(0, np.radians(0.05), t.size)
    assert latch_time(t, qB) == pytest.approx(t_l, abs=0.4 * dt)
    assert np.isnan(latch_time(t, np.full(t.size, 1.0)))


def test_mcap_pose_topics_are_compared(tmp_path) -> None:
    man = make_campaign(tmp_path, "takeoff", 1, seed=3, takeoff_format="mcap", write_t_command=False)
    rep = compare([tmp_path], "takeoff")
    t = rep.trials[0]
    assert set(t.channels) == {"wing.x", "wing.y", "wing.z", "body.x", "body.y", "body.z", "wing.pitch", "body.pitch"}
    assert rep.fit_summary["weighted_rmse"] == pytest.approx(1.0, abs=0.15) and rep.findings() == []
    assert t.t_ref_s > 1e9  # the MCAP clock (log time, s since the epoch) is rebased on a whole second
    t0 = rep.problem.measurements[0]._t_all[0] + t.t_ref_s  # the first frame, in the log's clock
    assert t.nuisance["t_cmd"]["value"] + t.t_ref_s - t0 == pytest.approx(man.trials[0].truth["t_command_s"], abs=1e-3)
    ev = {e["event"]: e for e in t.events}
    assert abs(ev["latch_angle"]["error"]) < 1.0
