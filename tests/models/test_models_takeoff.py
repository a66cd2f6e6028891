"""Takeoff model (docs/model.md §2): unit-test state, reference tables, range, energy, latch map."""

import math

import numpy as np
import pytest

from suwave_analysis.errors import ModelError
from suwave_analysis.models.takeoff import TakeoffModel, classify

D = math.radians


@pytest.fixture(scope="module")
def model():
    return TakeoffModel()


@pytest.fixture(scope="module")
def nominal(model):
    return model.simulate()


def test_unit_test_state_2_6(model):
    ev = model.evaluate(0.2, [0.02, 0.03, 0.15, 1.2], [0.3, 0.8, 2.0, -2.5])
    # values agree with docs/model.md to every printed digit (half a unit of the last one, ~1e-6 relative)
    for key, printed in (("T_N", "6.60339"), ("L_I_m", "0.129254"), ("m_P_kg", "0.0230598"),
                         ("y_S_m", "-0.0208090")):
        half_ulp = 0.5 * 10 ** -len(printed.split(".")[1])
        assert abs(ev[key] - float(printed)) <= half_ulp * 1.0001, key
    M = [[0.6070598, 0, 0.0255082, 0.0180893], [0, 0.6070598, -0.0543654, -0.0017573],
         [0.0255082, -0.0543654, 0.0159031, 0.0023306], [0.0180893, -0.0017573, 0.0023306, 0.0023306]]
    np.testing.assert_allclose(ev["M"][:4, :4], M, rtol=1e-5, atol=5e-8)  # table printed to 7 decimals
    np.testing.assert_allclose(ev["f"][:4], [0.7593694, 20.6430884, -5.6594628, -0.0762621], rtol=1e-6)
    np.testing.assert_allclose(ev["qdd"][:4], [9.854225, -3.666070, -430.957589, 318.986240], rtol=1e-6)


def test_compiled_kernel_equals_python_kernel(model):
    from suwave_analysis.models import _kernels as K

    p = model.vector(model.resolve(None))
    rng = np.random.default_rng(1)
    for _ in range(20):
        z = rng.normal(size=10) * [0.1, 0.1, 1, 1, 0, 1, 1, 5, 5, 0]
        out = []
        for fn in (K.takeoff_mf, K.takeoff_mf.py_func):
            M, f, aux = np.zeros((5, 5)), np.zeros(5), np.zeros(K.N_AUX)
            fn(0.3, z, p, M, f, aux)
            out.append((M, f, aux))
        for a, b in zip(*out):
            np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-15)


TABLE_2_10 = [(-12, 0.337, 21.6, "dive"), (-9, 0.3562, 30.43, "dive"), (-7, 0.373, 38.7, "dive"),
              (-6, 0.382, 43.9, "success"), (-5.12, 0.3916, 49.39, "success"), (-4, 0.406, 57.9, "success"),
              (-3, 0.422, 67.9, "flip"), (-1, 0.480, 106.1, "flip"), (-0.5, 0.5172, 131.30, "flip")]


@pytest.mark.parametrize("qc, t_latch, angle, outcome", TABLE_2_10)
def test_latch_table_2_10(model, qc, t_latch, angle, outcome):
    t, a, out = model.latch({"qC": D(qc)})
    digits = len(str(t_latch).split(".")[1])
    assert t == pytest.approx(t_latch, abs=max(1e-3, 0.5 * 10 ** -digits))  # within 1 ms
    assert a == pytest.approx(angle, abs=0.05 if angle != round(angle, 1) else 0.06)
    assert round(a, len(str(angle).split(".")[1])) == angle
    assert out == outcome


def test_zero_motor_angle_over_rotates(model):
    r = model.simulate({"qC": 0.0})
    assert not r.latched and r.outcome == "flip" and r.stop_reason == "over_rotation"
    assert r.qW_max_deg == pytest.approx(170.0, abs=1e-6)


NOMINAL = [(0.10, 0.0008, -0.0003, 0.34, 88.86, 3.344, 0.000), (0.20, 0.0169, 0.0417, 7.36, 75.55, 6.603, 0.032),
           (0.30, 0.0711, 0.1510, 26.52, 61.79, 7.802, 0.120), (0.35, 0.1145, 0.2122, 38.62, 55.91, 8.077, 0.120),
           (0.40, 0.1714, 0.2701, 51.43, 51.43, 8.243, 0.120), (0.60, 0.5419, 0.4815, 80.99, 80.99, 8.465, 0.120),
           (0.80, 1.1208, 0.7319, 74.05, 74.05, 8.495, 0.120), (1.00, 1.9479, 0.9745, 30.42, 30.42, 8.499, 0.120),
           (1.20, 3.0875, 0.8974, -49.93, -49.93, 8.500, 0.120)]


def test_nominal_trajectory_table(nominal):
    r = nominal
    assert r.outcome == "success"
    assert round(r.latch_time_s, 6) == pytest.approx(0.391574, abs=1e-6)
    for t, x, y, qw, thb, T, mp in NOMINAL:
        i = int(round(t * 1000))
        assert r.t_s[i] == pytest.approx(t)
        assert round(r.x[i], 4) == x and round(r.y[i], 4) == y
        assert round(math.degrees(r.qW[i]), 2) == qw and round(math.degrees(r.thetaB[i]), 2) == thb
        assert round(r.T[i], 3) == T and round(r.m_P[i], 3) == mp
    # peak of 82.8° at 0.662 s after the latch (docs/model.md §2.10)
    i = int(np.argmax(r.qW))
    assert math.degrees(r.qW[i]) == pytest.approx(82.8, abs=0.05) and r.t_s[i] == pytest.approx(0.662, abs=1e-3)


def test_latch_map_example_2_8(nominal):
    np.testing.assert_allclose(nominal.z_latch_pre[5:9], [1.3117, 1.0677, 4.3987, -7.8134], atol=6e-5)
    np.testing.assert_allclose(nominal.z_latch_post[5:9], [1.0719, 1.2408, 4.2856, 0.0], atol=6e-5)


def test_latch_map_conserves_generalised_momenta(model, nominal):
    zl, zp = nominal.z_latch_pre, nominal.z_latch_post
    ev = model.evaluate(nominal.latch_time_s, np.r_[zl[:3], 0.0], zl[5:9])
    M = ev["M"][:4, :4]
    np.testing.assert_allclose((M @ zl[5:9])[:3], (M @ zp[5:9])[:3], rtol=1e-12)


def test_fast_equals_reference(model, nominal):
    ref = model.simulate(method="reference")
    assert ref.latch_angle_deg == pytest.approx(nominal.latch_angle_deg, abs=1e-6)
    assert ref.latch_time_s == pytest.approx(nominal.latch_time_s, abs=1e-8)
    np.testing.assert_allclose(ref.states[:, :4], nominal.states[:, :4], atol=1e-6)


def test_holds_until_onset_and_time_is_from_the_command(nominal):
    pre = nominal.t_s < 0.05
    assert np.all(nominal.states[pre, 3] == math.pi / 2) and np.all(nominal.T[pre] == 0.0)
    assert nominal.L_I[0] == pytest.approx(0.16)


def _energy(model, values, r):
    """Kinetic (from point velocities) + potential energy at each output row, airborne, no thrust."""

    E = []
    for t, z in zip(r.t_s, r.states):
        ev = model.evaluate(t, z[:5], z[5:], values)
        M = ev["M"].copy()
        M[4, :] *= ev["m_P_kg"]  # the slosh row is written per unit mass
        ke = 0.5 * z[5:] @ M @ z[5:]
        y, qW, th = z[1], z[2], z[2] + z[3]
        yW = y - 0.202 * math.sin(qW) + 0.002 * math.cos(qW)
        yB = y - 0.049 * math.sin(th) - 0.007 * math.cos(th)
        LPs = 0.1 + z[4]
        yP = y - LPs * math.sin(th)
        pe = 9.81 * (0.263 * yW + 0.321 * yB + ev["m_P_kg"] * yP)
        if "slosh.f_s" in values:
            w = 2 * math.pi * values["slosh.f_s"]
            pe += 0.5 * ev["m_P_kg"] * w * w * z[4] ** 2
        E.append(ke + pe)
    return np.array(E)


@pytest.mark.parametrize("with_slosh", [False, True])
def test_energy_and_momentum_conserved_airborne(with_slosh):
    from suwave_analysis.models.effects.slosh import Slosh

    model = TakeoffModel() + Slosh if with_slosh else TakeoffModel()
    values = {"T_ss": 0.0, "g": 9.81}
    if with_slosh:
        values.update({"slosh.zeta_s": 0.0})
    z0 = np.zeros(10)
    z0[1], z0[3] = 5.0, 1.2          # high above the water, hinge open
    z0[5:10] = [0.4, 0.3, 2.0, -1.0, 0.05 if with_slosh else 0.0]
    r = model.simulate(values, t_end=0.4, t_eval=np.linspace(0, 0.4, 41), z0=z0, rtol=1e-11, atol=1e-13,
                       max_step=1e-3)
    assert not r.latched and np.all(r.L_I == 0)
    E = _energy(model, model.resolve(values), r)
    assert np.ptp(E) / abs(E).max() < 1e-9
    # horizontal momentum: no horizontal force in the air
    px = [model.evaluate(t, z[:5], z[5:], values)["M"][0] @ z[5:] for t, z in zip(r.t_s, r.states)]
    assert np.ptp(px) < 1e-9


def test_acceptable_range(model):
    from suwave_analysis.models.sweep import acceptable_range

    out = acceptable_range(model, "qC", D(-12), D(0), points=25)
    lo, hi = out["acceptable_range_deg"]
    assert lo == pytest.approx(-6.73, abs=0.02) and hi == pytest.approx(-3.77, abs=0.02)


def test_marker_positions(nominal):
    df = nominal.marker_positions()
    assert set(df.columns) >= {"W1.x", "B3.z", "Wo.x", "Wo.y"}
    np.testing.assert_allclose(df["Wo.x"].values, nominal.x)
    # a wing marker keeps its distance to Wo; B1 at t = 0 sits 15 mm above the pivot and 30 mm behind it
    d = np.hypot(df["W2.x"] - df["Wo.x"], df["W2.y"] - df["Wo.y"])
    np.testing.assert_allclose(d, math.hypot(0.280, 0.012), rtol=1e-12)
    assert df["B1.x"].iloc[0] == pytest.approx(-0.030) and df["B1.y"].iloc[0] == pytest.approx(0.015)
    # interpolation between grid points (and across the latch) is accurate to far below 0.1 mm
    t = np.array([0.2005, nominal.latch_time_s + 1e-4, 0.7003])
    exact = TakeoffModel().simulate(t_eval=np.sort(np.r_[t, 1.2])).marker_positions().iloc[:3]
    interp = nominal.marker_positions(t=t)
    np.testing.assert_allclose(interp.values, exact.values, atol=1e-5)
    vic = nominal.marker_positions(frame="vicon", water_level_m=0.1)
    np.testing.assert_allclose(vic["W2.y"], -0.220)
    np.testing.assert_allclose(vic["W1.z"], df["W1.y"] + 0.1)
    custom = nominal.marker_positions({"P": {"body": "B", "u_mm": -160, "v_mm": 0, "z_mm": 0}})
    assert custom["P.y"].iloc[0] == pytest.approx(-0.16)


def test_to_pandas_and_summary(nominal):
    df = nominal.to_pandas()
    assert df.index.name == "t_s" and len(df) == 1201
    assert {"x_m", "qW_rad", "thetaB_rad", "L_I_m", "T_N", "m_P_kg", "F_buoy_N"} <= set(df.columns)
    s = nominal.summary()
    assert s["outcome"] == "success" and s["params"]["qC"] == pytest.approx(D(-5.12))


def test_classify():
    assert classify(True, 50, 0) == "success" and classify(True, 61, 0) == "flip"
    assert classify(True, 39, 0) == "dive" and classify(False, math.nan, 95) == "flip"
    assert classify(False, math.nan, 30) == "no_latch"


def test_bad_inputs(model):
    with pytest.raises(ModelError):
        model.simulate(t_end=0.0)
    with pytest.raises(ModelError):
        model.simulate(z0=np.zeros(3))
    with pytest.raises(ModelError):
        model.simulate(method="euler")


def test_pure_rhs_interface(model, nominal):
    z = np.r_[0.02, 0.03, 0.15, 1.2, 0.0, 0.3, 0.8, 2.0, -2.5, 0.0]
    dz = model.rhs(0.2, z)
    np.testing.assert_allclose(dz[5:9], [9.854225, -3.666070, -430.957589, 318.986240], rtol=1e-6)
    np.testing.assert_allclose(dz[:5], z[5:])
    # a thrust input equal to the step's value gives the same derivative
    np.testing.assert_allclose(model.rhs(0.2, z, {"T": 6.603393638738347}), dz, rtol=1e-12)
    lat = model.rhs(0.5, np.r_[nominal.z_latch_post[:5], nominal.z_latch_post[5:]], {"latched": 1})
    assert lat[3] == 0.0 and lat[8] == 0.0
