"""Fits on the real public logs (skipped when ../shared/real_logs is absent)."""

from __future__ import annotations

import math
import warnings

import pytest

from suwave_analysis.fit.impact import fit_impact
from suwave_analysis.fit.thrust import fit_thrust
from realdata import real_log

pytestmark = pytest.mark.real_logs

# TwoBodyConeImpactData (Boom et al. 2025), rigid 45° cone: m1 = 522.8 g body + 66.9 g head (bearing 34.28 g,
# 45° head 30.1 g, rigid spacer 2.5 g) as the dataset's own ConeImpact.py computes it; cone base radius
# R = 26 mm, so the conical nose is only 26 mm long (a cylinder follows).
CONE = {"mass_kg": 0.5897, "nose": "cone", "cone_half_angle_deg": 45.0, "drop_height_m": 1.0}


def test_real_cone_drops_fit_over_the_nose() -> None:
    path = real_log("accel_imu", "cone_water_impact_SR45100.mat")
    rep = fit_impact([path], overrides=CONE, max_depth_m=0.026, fit_C_B=False)
    assert len(rep.drops) == 5 and not rep.failures
    for d in rep.drops:
        assert d.v_source == "free_fall"  # 0.45 s of free fall: sqrt(2 g 1 m) = 4.43 m/s
        assert d.v0_mps == pytest.approx(math.sqrt(2 * 9.81 * 1.0), rel=0.01)
        assert 3.0 * 9.81 < d.peak_decel_mps2 + 9.81 < 6.0 * 9.81  # ~4.6 g specific-force peak over the nose
        assert abs(d.bias_mps2) < 0.5
    C_V = rep.result.values["C_V"]
    # drag C_V A_f v² = ½ ρ C_d A v²: C_d = 2 C_V / ρ of order 1 for a 45° cone slamming
    assert 0.5 < 2 * C_V / 1000.0 < 3.0
    assert rep.result.ci95["C_V"][0] < C_V < rep.result.ci95["C_V"][1]


def test_real_cone_drops_without_a_depth_limit_fail_or_are_flagged() -> None:
    """Over the whole dive the cone-nosed cylinder is not a cone: most drops never reach v = 0 in the
    model's sense and are refused with a message naming point C."""
    from suwave_analysis.fit.impact import prepare_drops
    from suwave_analysis.kinds.trials import as_trials

    path = real_log("accel_imu", "cone_water_impact_SR45100.mat")
    (trial,), _ = as_trials([path], "impact", CONE)
    drops, failures = prepare_drops(trial)
    # the body passes through the surface at ~1.8 g; the 30-50 m/s² pulses at 0.11 s and 0.26-0.31 s (a
    # secondary impact, the arrest) must never be taken as the peak or as point C: all five are refused
    assert not drops and len(failures) == 5
    assert all("no point C inside the first water-entry event" in str(e) and "second impact" in str(e)
               for _, e in failures)


def test_real_rcbenchmark_step_and_refusals() -> None:
    path = real_log("thrust_stand", "rcb_xNova-SR-steps.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = fit_thrust([path], cutoff_hz=3.0, filter_order=2, pooled=False)
    assert len(rep.logs) == 1
    st = rep.logs[0]
    assert st.command_source == "esc" and st.sign == -1.0  # this stand reads thrust negative
    assert 0.1 < st.fit.values["T_ss"] < 1.0  # 1000 -> 1100 µs: a small idle-spin step
    # the ramps between the holds are not steps, and the 8 Hz default filter cannot run at 8 Hz
    default = fit_thrust([path], pooled=False)
    assert not default.logs and "fs/2" in str(default.failures[0][1])
    ramp = fit_thrust([real_log("thrust_stand", "rcb1580_StepsTest20230615_2023-06-15_174003.csv")])
    assert not ramp.logs and "no throttle step" in str(ramp.failures[0][1])
