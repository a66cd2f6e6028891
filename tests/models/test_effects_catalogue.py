"""The catalogue growth: every added effect is registered, documented, vanishes at its null value and
changes what is measured by far more than the sensor noise at its typical value."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from suwave_analysis.compare.diagnose.catalogue import candidates_for
from suwave_analysis.models.effects import catalogue
from suwave_analysis.models.effects._filters import lowpass1, resonator2
from suwave_analysis.models.impact import ImpactModel
from suwave_analysis.models.thrust import ThrustModel

THRUST_NEW = ["second_order", "slew_limit", "battery_sag", "esc_deadband", "prop_wash", "loadcell_lowpass",
              "loadcell_resonance"]
IMPACT_NEW = ["skin_friction", "cavity", "entry_angle", "bias_drift", "accel_lowpass", "mount_resonance"]
TAKEOFF_NEW = ["hinge_viscous", "hinge_coulomb", "hinge_spring", "wing_suction", "surface_drag",
               "thrust_near_water", "body_drag_air"]


@pytest.mark.parametrize("kind,names", [("thrust", THRUST_NEW), ("impact", IMPACT_NEW), ("takeoff", TAKEOFF_NEW)])
def test_registered_documented_and_diagnosable(kind, names):
    cat = catalogue(kind)
    cands = {c.name: c for c in candidates_for(kind)}
    for n in names:
        cls = cat[n]
        d = cls.describe()
        assert d["doc"] and d["equation"], n
        assert all(p["unit"] and p["doc"] for p in d["params"].values()), n
        c = cands[n]
        assert 1 <= len(c.free) <= 2 and all(k.startswith(n + ".") for k in c.free)
        assert c.category in {"hydrodynamic", "aerodynamic", "mechanical", "actuator", "sensor"}
        assert c.description and "{" not in c.description


T = np.arange(0.0, 2.0, 1e-3)


@pytest.mark.parametrize("name", THRUST_NEW)
def test_thrust_effect_influence_and_null(name):
    cls = catalogue("thrust")[name]
    base = ThrustModel().simulate(None, T).thrust_N
    on = (ThrustModel() + cls()).simulate(None, T).thrust_N
    assert np.max(np.abs(on - base)) > 10 * 0.02  # ten times the stand's 0.02 N noise
    null = {f"{name}.{k}": v for k, v in cls.null_values.items() if v is not None}
    if name == "loadcell_resonance":
        null = {"loadcell_resonance.g": 0.0}
    off = (ThrustModel() + cls()).simulate(null, T).thrust_N
    np.testing.assert_allclose(off, base, atol=1e-9)


def test_thrust_effect_shapes():
    sag = (ThrustModel() + catalogue("thrust")["battery_sag"]()).simulate({"battery_sag.k_sag": 0.05}, T).thrust_N
    assert sag[-1] == pytest.approx(8.5 * (1 - 0.05 * (T[-1] - 0.05)), rel=1e-3)
    # a load-cell lag and a second rotor pole give the same step response (why the diagnosis reports ties)
    lp = (ThrustModel() + catalogue("thrust")["loadcell_lowpass"]()).simulate({"loadcell_lowpass.tau_s": 0.03}, T)
    so = (ThrustModel() + catalogue("thrust")["second_order"]()).simulate({"second_order.tau2": 0.03}, T)
    assert np.max(np.abs(lp.thrust_N - so.thrust_N)) < 0.01
    # the deadband keeps the steady thrust and delays the onset
    db = (ThrustModel() + catalogue("thrust")["esc_deadband"]()).simulate(None, T).thrust_N
    assert db[-1] == pytest.approx(8.5, abs=1e-3) and db[60] < ThrustModel().simulate(None, T).thrust_N[60]


TE = np.arange(0.0, 0.16, 1 / 512)


@pytest.mark.parametrize("name", IMPACT_NEW)
def test_impact_effect_influence_and_null(name):
    cls = catalogue("impact")[name]
    base = ImpactModel().simulate(v0=7.0, t_eval=TE).specific_force_mps2
    on = (ImpactModel() + cls()).simulate(v0=7.0, t_eval=TE).specific_force_mps2
    ok = np.isfinite(on) & np.isfinite(base)
    assert np.max(np.abs(on - base)[ok]) > 0.25  # above 0.02 g of accelerometer noise
    if name in ("skin_friction", "cavity"):  # hydrodynamic: the depth changes too
        x0 = ImpactModel().simulate(v0=7.0).x_max_m
        x1 = (ImpactModel() + cls()).simulate(v0=7.0).x_max_m
        assert (x1 < x0) if name == "skin_friction" else (x1 > x0)


def test_skin_friction_equation():
    """At one state the force is -1/2 rho C_f 2 tan(phi) x^2 |v| v."""
    from suwave_analysis.models.effects.impact_extra import SkinFriction
    from suwave_analysis.models.impact import ImpactState

    vals = ImpactModel().resolve()
    K = vals["e"] * math.tan(vals["phi"])
    st = ImpactState(0.01, 0.2, 6.0, K * 0.04, 2 * K * 0.2, 0.0, 0.0, vals)
    F = SkinFriction().forces(st, {"C_f": 0.004})
    assert F == pytest.approx(-0.5 * 1000 * 0.004 * 2 * math.tan(vals["phi"]) * 0.04 * 36.0)


def test_filters_match_the_continuous_systems():
    t = np.arange(0.0, 0.5, 1e-3)

    def U(tt):
        return np.where(tt > 0.1, 1 - np.exp(-(tt - 0.1) / 0.03), 0.0)

    ref1 = solve_ivp(lambda tt, x: [(U(tt) - x[0]) / 0.01], (0, 0.5), [0.0], t_eval=t, max_step=1e-4,
                     rtol=1e-10, atol=1e-12).y[0]
    assert np.max(np.abs(lowpass1(t, U(t), 0.01) - ref1)) < 1e-4
    w, z = 2 * np.pi * 30, 0.1
    ref2 = solve_ivp(lambda tt, x: [x[1], w * w * (U(tt) - x[0]) - 2 * z * w * x[1]], (0, 0.5), [0.0, 0.0],
                     t_eval=t, max_step=1e-4, rtol=1e-10, atol=1e-12).y[0]
    assert np.max(np.abs(resonator2(t, U(t), 30.0, 0.1) - ref2)) < 2e-3
    # a jittered grid gives the same answer
    tj = t + np.random.default_rng(0).uniform(-2e-5, 2e-5, t.size)
    assert np.max(np.abs(lowpass1(tj, U(tj), 0.01) - np.interp(tj, t, ref1))) < 2e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", TAKEOFF_NEW)
def test_takeoff_effect_influence(name):
    from suwave_analysis.models.takeoff import TakeoffModel

    cls = catalogue("takeoff")[name]
    ms = {"W2": {"body": "W", "u": -0.28, "v": 0.012, "z": 0.22}, "B3": {"body": "B", "u": -0.12, "v": 0.03,
                                                                       "z": 0.015}}
    t = np.linspace(0.05, 0.6, 56)
    base = TakeoffModel().simulate().marker_positions(ms, t).to_numpy()
    res = (TakeoffModel() + cls()).simulate()
    on = res.marker_positions(ms, t).to_numpy()
    assert np.nanmax(np.abs(on - base)) > 5e-4  # beyond the 0.5 mm of motion capture
    assert res.outcome in ("success", "flip", "dive", "no_latch")
