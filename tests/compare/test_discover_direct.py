"""The effects that carry impact/thrust discovered terms back into the model (compare.discover.direct)."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare.discover.terms import signal_library
from suwave_analysis.compare.discover.direct import direct_term, residual_peaks, sensor_mode, wet_force_term
from suwave_analysis.models.impact import ImpactModel
from suwave_analysis.models.thrust import ThrustModel


def test_wet_force_term_is_the_same_force_on_both_integrators():
    eff = wet_force_term("x*v", 5.0, "1/(m s)")
    model = ImpactModel() + eff
    vals = {"lib_force.c": 5.0}
    fast = model.simulate(vals, 6.0, method="fast")
    ref = model.simulate(vals, 6.0, method="reference")
    base = ImpactModel().simulate(None, 6.0)
    assert fast.t_C_s < base.t_C_s  # a drag: the dive stops sooner
    assert fast.t_C_s == pytest.approx(ref.t_C_s, rel=1e-4)
    assert fast.peak_decel_mps2 == pytest.approx(ref.peak_decel_mps2, rel=1e-4)


def test_wet_force_term_raises_the_deceleration_by_c_phi():
    """At the same state, the extra deceleration is c x v (the column the discovery regressed on)."""
    eff = wet_force_term("x*v", 5.0, "1/(m s)")
    r = (ImpactModel() + eff).simulate({"lib_force.c": 5.0}, 6.0, t_end=0.02, t_eval=np.linspace(0, 0.02, 41))
    r0 = ImpactModel().simulate(None, 6.0, t_end=0.02, t_eval=np.linspace(0, 0.02, 41))
    # just after entry the states still agree, so the deceleration differs by 5 x v (later the slower,
    # shallower dive changes the model's own forces too)
    extra = np.asarray(r.a_dec_mps2) - np.asarray(r0.a_dec_mps2)
    expect = 5.0 * np.asarray(r0.x_m) * np.asarray(r0.v_mps)
    assert np.allclose(extra[2:17], expect[2:17], rtol=0.02, atol=1e-3)


def test_direct_term_adds_its_column_to_the_thrust():
    eff = direct_term("thrust", "t*T", -0.02, "1/s")()
    t = np.linspace(0.0, 1.0, 201)
    base = ThrustModel().simulate(None, t)
    r = (ThrustModel() + eff).simulate({eff.name + ".c": -0.02}, t)
    cols, _ = signal_library("thrust", t, {"T": np.asarray(base.thrust_N)})
    assert np.allclose(np.asarray(r.thrust_N) - np.asarray(base.thrust_N), -0.02 * cols["t*T"])
    assert eff.params()[eff.name + ".c"].upper == pytest.approx(20.0)  # 1e3 x the regression's value


def test_sensor_mode_rings_at_its_frequency():
    eff = sensor_mode("thrust", 30.0, zeta=0.02)()
    t = np.arange(0.0, 1.0, 1e-3)
    r = (ThrustModel() + eff).simulate({eff.name + ".g": 0.5}, t)
    base = ThrustModel().simulate(None, t)
    ring = np.asarray(r.thrust_N) - np.asarray(base.thrust_N)
    spec = np.abs(np.fft.rfft(ring * np.hanning(t.size)))
    f = np.fft.rfftfreq(t.size, 1e-3)
    assert f[np.argmax(spec)] == pytest.approx(30.0, abs=1.5)
    p = eff.params()
    assert p[eff.name + ".f_n"].lower == pytest.approx(24.0) and p[eff.name + ".f_n"].upper == pytest.approx(36.0)


def test_residual_peaks_prefer_the_peak_the_excited_trials_share():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 0.4, 1 / 512)
    series = []
    # the longest trial is quiet (noise only, plus a lone 137 Hz line); three excited ones ring at 23 Hz
    quiet_t = np.arange(0.0, 0.6, 1 / 512)
    series.append((quiet_t, rng.normal(0, 1, quiet_t.size) + 0.8 * np.sin(2 * np.pi * 137 * quiet_t), None, 1.0))
    for a in (3.0, 6.0, 9.0):
        y = rng.normal(0, 1, t.size) + a * np.exp(-t / 0.15) * np.sin(2 * np.pi * 23.0 * t)
        series.append((t, y, None, 1.0))
    peaks = residual_peaks(series)
    assert peaks and peaks[0] == pytest.approx(23.0, abs=1.5)
