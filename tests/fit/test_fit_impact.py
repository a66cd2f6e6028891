"""Impact fits (docs/model.md §3.3): the paper procedure round trip, recovery of C_B and C_V from noisy
512 Hz drops (wedge and cone), the entry-speed sources, and clear failures."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from suwave_analysis.data import Recording, Table
from suwave_analysis.errors import FitError
from suwave_analysis.fit.impact import drop_from_arrays, fit_impact
from suwave_analysis.ingest.campaign import Trial
from suwave_analysis.models.impact import ImpactModel
from suwave_analysis.synth.sensors import Noise, accelerometer, drop_timeline

G = 9.81


def timeline(v0: float, *, geometry: str = "wedge", values: dict | None = None, rate: float = 512.0,
             phase: float = 0.37, rest_before_s: float = 0.4):
    model = ImpactModel(geometry=geometry)
    vals = dict(values or {})
    t_C = model.simulate(vals, v0=v0).t_C_s

    def force(t_rel):
        grid = np.unique(np.clip(np.append(np.asarray(t_rel, float), 0.0), 0.0, t_C))
        r = model.simulate(vals, v0=v0, t_end=t_C, t_eval=grid)
        return np.interp(t_rel, r.t_s, r.specific_force_mps2)

    return drop_timeline(v0, force, t_C, rate_hz=rate, t_phase=phase, rest_before_s=rest_before_s)


def make_trial(t, a_xyz, name, config=None) -> Trial:
    cols = {k: a_xyz[:, i] for i, k in enumerate(("a_x", "a_y", "a_z"))}
    tab = Table("accel", t, cols, {k: "m/s^2" for k in cols}, meta={"sensor": "accel"})
    rec = Recording(path=f"{name}.csv", format="accel_csv", tables={"accel": tab}, sha256="0" * 64)
    return Trial(path=rec.path, name=name, kind="impact", recording=rec, config=dict(config or {}))


def test_paper_procedure_round_trip_on_the_clean_model() -> None:
    t, f, ev = timeline(10.0, rate=20000.0)
    d = drop_from_arrays(t, f, name="clean", config={"impact_velocity_mps": 10.0})
    assert d.C_B_paper == pytest.approx(0.6, rel=2e-3)
    assert d.C_V_paper == pytest.approx(50.0, rel=5e-3)
    assert d.t_entry_s == pytest.approx(ev["t_entry_s"], abs=1e-4)
    assert d.peak_decel_mps2 == pytest.approx(116.1, abs=0.2)  # docs/model.md §3.2 table
    assert d.x_max_m == pytest.approx(0.600, abs=2e-3)
    assert d.plateau_mps2 == pytest.approx(100.0, abs=0.5)


@pytest.mark.slow
@pytest.mark.parametrize("geometry, values", [("wedge", {}), ("cone", {"cone_half_angle": math.radians(30.0)})])
def test_recovery_within_3_percent_from_noisy_512_hz_drops(geometry, values) -> None:
    """9 drops at 2-10 m/s through a realistic 512 Hz accelerometer (noise, bias, cross-axis, 16-bit)."""
    rng = np.random.default_rng(77)
    trials, truth_bias = [], []
    for i, v0 in enumerate(np.linspace(2.0, 10.0, 9)):
        t, f, _ = timeline(float(v0), geometry=geometry, values=values, phase=float(rng.random()))
        a, sens = accelerometer(f, decel_axis="-z", noise=Noise(), rng=rng, range_g=16.0)
        cfg = {"impact_velocity_mps": round(float(v0) + rng.normal(0, 0.01), 3), "decel_axis": "-z",
               "nose": geometry}
        if geometry == "cone":
            cfg["cone_half_angle_deg"] = 30.0
        trials.append(make_trial(t, a, f"drop{i}", cfg))
        truth_bias.append(-sens["bias_mps2"][2])
    rep = fit_impact(trials)
    assert not rep.failures and len(rep.drops) == 9
    assert rep.result.values["C_B"] == pytest.approx(0.6, rel=0.03)
    assert rep.result.values["C_V"] == pytest.approx(50.0, rel=0.03)
    lo, hi = rep.result.ci95["C_V"]
    assert lo < rep.result.values["C_V"] < hi
    np.testing.assert_allclose([d.bias_mps2 for d in rep.drops], truth_bias, atol=0.05)
    if geometry == "wedge":
        peaks = [d.peak_decel_mps2 for d in rep.drops]
        assert peaks[0] == pytest.approx(26.6, abs=1.5) and peaks[-1] == pytest.approx(116.1, abs=2.5)
    d = rep.to_dict()
    assert set(d) >= {"C_B", "C_V", "paper_procedure", "drops", "failures"}
    assert set(d["drops"][0]) >= {"file", "impact_velocity_mps", "peak_decel_mps2", "t_peak_s", "max_depth_m"}
    json.dumps(d)
    assert "global fit" in str(rep)


def test_entry_speed_from_free_fall_then_drop_height() -> None:
    t, f, ev = timeline(3.0, rate=2000.0)
    d = drop_from_arrays(t, f, name="ff")  # free fall of 0.31 s
    assert d.v_source == "free_fall" and d.v0_mps == pytest.approx(3.0, abs=0.02)
    t2, f2, _ = timeline(1.5, rate=2000.0)  # 0.15 s of free fall: too short
    d2 = drop_from_arrays(t2, f2, name="h", config={"drop_height_m": 1.5 ** 2 / (2 * G)})
    assert d2.v_source == "drop_height" and d2.v0_mps == pytest.approx(1.5, abs=1e-9)


def test_bad_drops_are_named_failures_and_the_batch_continues() -> None:
    rng = np.random.default_rng(5)
    t, f, _ = timeline(6.0)
    good = make_trial(t, np.column_stack([f, 0 * f, 0 * f]), "good", {"impact_velocity_mps": 6.0})
    # no impact: rest, release, free fall to the end
    tn = np.arange(0, 1.5, 1 / 512)
    fn = np.where(tn < 0.4, G, 0.0) + rng.normal(0, 0.2, tn.size)
    no_entry = make_trial(tn, np.column_stack([fn, 0 * fn, 0 * fn]), "no_entry", {"impact_velocity_mps": 3.0})
    t2, f2, _ = timeline(1.5)
    no_speed = make_trial(t2, np.column_stack([f2, 0 * f2, 0 * f2]), "no_speed")
    rep = fit_impact([good, no_entry, no_speed])
    assert [d.name for d in rep.drops] == ["good"]
    errs = {f: str(e) for f, e in rep.failures}
    assert "no detectable water entry" in errs["no_entry.csv"] and "no_entry" in errs["no_entry.csv"]
    msg = errs["no_speed.csv"]
    assert "impact velocity missing" in msg and "impact_velocity_mps" in msg and "drop_height_m" in msg
    assert all(isinstance(e, FitError) for _, e in rep.failures)
    assert rep.to_dict()["failures"][1] == {"file": "no_speed.csv", "error": msg}


def test_depth_limited_window_and_fixed_cb() -> None:
    t, f, _ = timeline(4.0, geometry="cone", values={"cone_half_angle": math.radians(45.0)}, rate=4000.0)
    tr = make_trial(t, np.column_stack([f, 0 * f, 0 * f]), "nose",
                    {"impact_velocity_mps": 4.0, "nose": "cone", "cone_half_angle_deg": 45.0})
    rep = fit_impact([tr], max_depth_m=0.05, fit_C_B=False)
    d = rep.drops[0]
    assert d.x_max_m == pytest.approx(0.05, abs=2e-3) and math.isnan(d.t_C_s)
    assert rep.result.free == ["C_V"] + [k for k in rep.result.free if k.startswith("dt")]
    assert rep.result.values["C_V"] == pytest.approx(50.0, rel=0.02)


@pytest.mark.slow
def test_synthetic_campaign_files(tmp_path) -> None:
    from suwave_analysis.synth import make_campaign

    make_campaign(tmp_path, "impact", 5, seed=8)
    rep = fit_impact([tmp_path], bootstrap=2, seed=1)
    assert len(rep.drops) == 5 and not rep.failures
    assert rep.result.values["C_B"] == pytest.approx(0.6, rel=0.03)
    assert rep.result.values["C_V"] == pytest.approx(50.0, rel=0.03)
    assert rep.bootstrap is not None and rep.bootstrap.n_boot == 2
