"""Righting model checks (docs/model.md §8.2, §8.6, §8.9): energy, integrators, slab, strips, outcomes, effects."""

import math

import numpy as np
import pytest

from suwave_analysis.models import _righting_kernels as R
from suwave_analysis.models.effects import catalogue
from suwave_analysis.models.righting import RightingModel, classify_righting
from suwave_analysis.models.righting_energy import energy_audit
from suwave_analysis.models.righting import capsized_state

D = math.radians


@pytest.fixture(scope="module")
def model():
    return RightingModel()


# ----------------------------------------------------------------------------------------------- §8.9 energy
@pytest.mark.slow
@pytest.mark.parametrize("damped,with_P,span,W_nc,W_P", [
    (False, False, "1.141", "0", "0"),
    (False, True, "1.131", "0", "0.0478"),
    (True, False, "0.395", "-0.6761", "0"),
    (True, True, "0.396", "-0.6760", "0.0059"),
])
def test_energy_audit_thrust_off(model, damped, with_P, span, W_nc, W_P):
    a = energy_audit(model, damped=damped, with_P=with_P)
    assert a["latched"] and round(a["span_s"], 3) == float(span)
    assert round(a["E0_J"], 4) == 0.7408
    assert abs(a["W_nc_J"] - float(W_nc)) <= 5e-5 and abs(a["W_P_J"] - float(W_P)) <= 5e-5
    assert a["max_error_J"] < 1e-7
    if damped:
        assert a["W_nc_J"] < -0.5  # the dissipative terms do remove energy


def test_energy_audit_airborne_spinning(model):
    z = np.zeros(10)
    z[1], z[2], z[3] = 0.6, math.pi, D(290.0)
    z[5:9] = (0.3, 0.5, 2.0, -3.0)
    a = energy_audit(model, damped=False, with_P=False, z0=z, t_span=0.3)
    assert round(a["E0_J"], 4) == 3.4678 and a["span_s"] == pytest.approx(0.3)
    assert a["max_error_J"] < 1e-12


# ----------------------------------------------------------------------------------------------- integrators
def test_compiled_and_reference_integrators_agree(model):
    fast = model.simulate(method="fast")
    ref = model.simulate(method="reference")
    assert (fast.method, ref.method) == ("fast", "reference")
    assert fast.outcome == ref.outcome == "righted" and fast.latch_face == ref.latch_face == "lower"
    for name in ("t_vertical_s", "t_righted_s", "latch_time_s"):
        assert abs(getattr(fast, name) - getattr(ref, name)) < 1e-6, name
    assert fast.t_settled_s == ref.t_settled_s
    np.testing.assert_allclose(fast.states[:, :4], ref.states[:, :4], atol=2e-5)


@pytest.mark.parametrize("case", [{"params": {"t_c": 100.0}}, {"start": "latched"}, {"params": {"qC": D(-13.0)}}],
                         ids=["dive", "latched_start", "upper_face"])
def test_integrators_agree_on_other_outcomes(model, case):
    fast, ref = (model.simulate(case.get("params"), start=case.get("start", "hanging"), method=m)
                 for m in ("fast", "reference"))
    assert fast.outcome == ref.outcome and fast.latch_face == ref.latch_face and fast.stop_reason == ref.stop_reason
    assert fast.t_s.size == ref.t_s.size
    for name in ("t_vertical_s", "t_righted_s", "latch_time_s"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert (math.isnan(a) and math.isnan(b)) or abs(a - b) < 1e-5, name   # 10 µs: far below 0.1 ms digits
    np.testing.assert_allclose(fast.states[:, :4], ref.states[:, :4], atol=1e-4)


def test_compiled_and_python_kernels_agree(model, rng):
    values = model.resolve()
    p = model.vector(values, 0.15)
    for _ in range(200):
        z = np.zeros(10)
        z[0], z[1] = rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.35)
        z[2], z[3] = rng.uniform(-4.0, 4.0), rng.uniform(0.0, 2 * math.pi)
        z[5:9] = rng.normal(0.0, 3.0, 4)
        t = rng.uniform(0.0, 1.0)
        out = []
        for fn in (R.righting_mf, R.righting_mf.py_func):
            M, f, aux = np.zeros((5, 5)), np.zeros(5), np.zeros(R.N_RT_AUX)
            fn(t, z, p, M, f, aux)
            out.append((M, f, aux))
        for a, b in zip(*out):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_tighter_tolerances_change_no_printed_digit(model):
    a = model.simulate()
    b = model.simulate(rtol=1e-9, atol=1e-11, max_step=4e-4)
    assert b.outcome == a.outcome and b.latch_face == a.latch_face
    for name, digits in (("t_vertical_s", 4), ("t_righted_s", 4), ("latch_time_s", 4), ("t_settled_s", 3)):
        assert round(getattr(a, name), digits) == round(getattr(b, name), digits), name
    assert round(a.latch_angle_deg, 2) == round(b.latch_angle_deg, 2)


# ----------------------------------------------------------------------------------------------- §8.2 wing
def _wing(model, z, L0=0.0, **over):
    values = model.resolve(over or None)
    M, f, aux = model.mf(values["t0"] - 1.0, np.asarray(z, float), model.vector(values, L0), values, False)
    return values, f, aux


def test_slab_area_and_centroid_flat(model):
    """Flat wing (qW = 0) with its chord line 5 mm under water: a clipped rectangle."""
    h = 0.5 * 0.01605
    values, _, aux = _wing(model, [0.0, -0.005, 0.0, 0.5, 0, 0, 0, 0, 0, 0])
    depth = 0.005 + h
    assert aux[R.A_AW] == pytest.approx(0.34 * depth, rel=1e-12)
    assert aux[R.A_XW] == pytest.approx(-0.17, rel=1e-12)
    assert aux[R.A_YW] == pytest.approx(-depth / 2, rel=1e-12)
    assert aux[R.A_FBW] == pytest.approx(1000 * 9.81 * 0.35 * 0.34 * depth, rel=1e-12)
    # fully immersed and dry
    assert _wing(model, [0, -1.0, 0.3, 1.0, 0, 0, 0, 0, 0, 0])[2][R.A_AW] == pytest.approx(0.34 * 0.01605, rel=1e-12)
    assert _wing(model, [0, 1.0, 0.3, 1.0, 0, 0, 0, 0, 0, 0])[2][R.A_AW] == 0.0


def test_slab_force_is_minus_the_gradient_of_its_potential(model, rng):
    """F_Bw = −∂U_Bw/∂y and its moment = −∂U_Bw/∂qW, U_Bw = −ρ g w_W A_w y_w (exact clipping)."""
    values = model.resolve()
    p = model.vector(values)

    def U(y, qW):
        A, _, yw = R.slab_buoyancy(0.0, y, math.cos(qW), math.sin(qW), p)
        return -values["rho"] * values["g"] * values["w_W"] * A * yw

    for _ in range(50):
        y, qW = rng.uniform(-0.05, 0.1), rng.uniform(-math.pi, math.pi)
        A, xw, _ = R.slab_buoyancy(0.0, y, math.cos(qW), math.sin(qW), p)
        F = values["rho"] * values["g"] * values["w_W"] * A
        e = 1e-7
        assert F == pytest.approx(-(U(y + e, qW) - U(y - e, qW)) / (2 * e), abs=1e-5)
        assert xw * F == pytest.approx(-(U(y, qW + e) - U(y, qW - e)) / (2 * e), abs=1e-5)


def test_strip_force_opposes_normal_motion_and_converges(model, rng):
    values = model.resolve()
    p = model.vector(values)
    x32, w32 = np.polynomial.legendre.leggauss(32)
    for _ in range(50):
        z = np.zeros(10)
        z[1], z[2] = rng.uniform(-0.05, 0.2), rng.uniform(-math.pi, math.pi)
        z[5:8] = rng.normal(0.0, 2.0, 3)
        c, s = math.cos(z[2]), math.sin(z[2])
        sa, sb = R.wetted_interval(z[1], c, s, p)
        Fn, Mn = R.strip_force(z, c, s, p, sa, sb)
        # power ∫ f v_n ds <= 0 (pure normal drag), and 32 points agree to round-off level
        st = 0.5 * (sa + sb) + 0.5 * (sb - sa) * x32
        vn = -z[5] * s + z[6] * c - st * z[7]
        vt = z[5] * c + z[6] * s
        f = -values["rho"] * values["w_W"] * np.sqrt(vt ** 2 + vn ** 2) * vn
        F32, M32 = 0.5 * (sb - sa) * np.sum(w32 * f), -0.5 * (sb - sa) * np.sum(w32 * st * f)
        P = 0.5 * (sb - sa) * np.sum(w32 * f * vn)
        assert P <= 1e-12
        assert Fn == pytest.approx(F32, rel=1e-6, abs=1e-12)
        assert Mn == pytest.approx(M32, rel=1e-6, abs=1e-12)


@pytest.mark.slow
def test_32_point_quadrature_changes_no_printed_digit(model, monkeypatch):
    """§8.2: the nominal events with 32 Gauss–Legendre points (reference path, Python kernels) are the same."""
    base = model.simulate(method="reference")
    x32, w32 = np.polynomial.legendre.leggauss(32)
    # the plain-Python kernel calls the plain-Python strip force, which reads the module's nodes at call time
    monkeypatch.setattr(R, "strip_force", R.strip_force.py_func)
    monkeypatch.setattr(R, "GL_X", x32)
    monkeypatch.setattr(R, "GL_W", w32)
    z = np.zeros(10)
    z[1], z[2], z[5:8] = -0.01, 0.3, (1.0, 0.5, 2.0)
    values = model.resolve()
    p = model.vector(values)
    aux = np.zeros(R.N_RT_AUX)
    R.righting_mf.py_func(0.3, z, p, np.zeros((5, 5)), np.zeros(5), aux)
    sa, sb = aux[R.A_SA], aux[R.A_SB]
    st = 0.5 * (sa + sb) + 0.5 * (sb - sa) * x32
    c, s = math.cos(z[2]), math.sin(z[2])
    vn, vt = -z[5] * s + z[6] * c - st * z[7], z[5] * c + z[6] * s
    F32 = -values["rho"] * values["w_W"] * 0.5 * (sb - sa) * np.sum(w32 * np.sqrt(vt ** 2 + vn ** 2) * vn)
    assert aux[R.A_FS] == pytest.approx(F32, rel=1e-13)   # the patch reaches the kernel
    r = model.simulate(method="reference")
    assert r.outcome == base.outcome and r.latch_face == base.latch_face
    for name in ("t_vertical_s", "t_righted_s", "latch_time_s"):
        assert round(getattr(r, name), 4) == round(getattr(base, name), 4), name
        assert abs(getattr(r, name) - getattr(base, name)) < 1e-5, name


def test_pulse_thrust():
    p = RightingModel().vector(RightingModel().resolve())
    assert R.pulse_thrust(0.04, p) == 0.0
    assert R.pulse_thrust(0.30, p) == pytest.approx(7.802, abs=5e-4)
    assert R.pulse_thrust(0.40, p) == pytest.approx(R.pulse_thrust(0.30, p) * math.exp(-1.0), rel=1e-12)


# ----------------------------------------------------------------------------------------------- §8.6 outcomes
def test_classify_each_outcome():
    t = np.arange(0.0, 4.0005, 1e-3)
    flat = np.where(t < 1.0, D(180.0) * (1 - t), D(1.0))
    assert classify_righting(t, flat, 0.05, 4.0, False)["outcome"] == "righted"
    back = D(180.0) + 0.3 * np.sin(3 * t)
    assert classify_righting(t, back, 0.05, 4.0, False)["outcome"] == "not_righted"
    over = D(180.0) - D(360.0) * np.clip(t, 0, 1)   # over twice: ends at −180°
    assert classify_righting(t, over, 0.05, 4.0, False)["outcome"] == "tumble"
    assert classify_righting(t, flat, 0.05, 4.0, True)["outcome"] == "dive"
    # the wing wraps: 359° is upright; t_settled is the last time off the final angle by > 2°
    out = classify_righting(t, flat + D(360.0), 0.05, 4.0, False)
    # 180(1 - t) = 1 + 2 deg at t = 0.983 s
    assert out["outcome"] == "righted" and out["t_settled_s"] == pytest.approx(0.983, abs=1e-3)


# ----------------------------------------------------------------------------------------------- effects
def test_takeoff_effects_compose_and_catalogue():
    cat = catalogue("righting")
    assert {"wing_skin_friction", "wing_aero", "water_inertia", "hinge_viscous"} <= set(cat)
    assert "wing_skin_friction" not in catalogue("takeoff")
    m = RightingModel() + cat["wing_aero"] + cat["hinge_viscous"]
    r = m.simulate()
    assert r.method == "fast" and r.effects == ("wing_aero", "hinge_viscous") and r.outcome == "righted"
    with pytest.raises(Exception, match="already in the model"):
        m + cat["wing_aero"]


def test_every_catalogue_effect_runs_compiled_on_the_righting_model():
    base = RightingModel().simulate()
    for name, cls in sorted(catalogue("righting").items()):
        r = (RightingModel() + cls).simulate()
        assert r.method == "fast" and r.outcome in ("righted", "not_righted", "tumble", "dive"), name
        assert np.max(np.abs(r.states[:, :4] - base.states[:, :4])) > 1e-4, name   # each one changes the motion


def test_slosh_start_rests_in_s():
    """With the slosh effect the start equilibrium also solves the s-row: s = g sin θB / ω_s² at rest."""
    m = RightingModel() + catalogue("righting")["slosh"]
    s = capsized_state("hanging", m)
    v = m.resolve()
    w = 2 * math.pi * v["slosh.f_s"]
    assert s.residual_N < 1e-12
    assert s.z0[4] == pytest.approx(9.81 * math.sin(math.radians(s.thetaB_deg)) / w ** 2, rel=1e-9)
    assert m.simulate().outcome == "righted"


def test_wing_skin_friction_hook_equals_forces_and_slows_the_float():
    cls = catalogue("righting")["wing_skin_friction"]
    twin = type("WingSkinFrictionPython", (cls,), {"jit": None})
    fast = (RightingModel() + cls).simulate()
    ref = (RightingModel() + twin).simulate(method="reference")
    assert ref.method == "reference"
    np.testing.assert_allclose(fast.states[:, :4], ref.states[:, :4], atol=2e-5)
    base = RightingModel().simulate()
    v_base = np.mean(base.xd[base.t_s > 3.0])
    v_fric = np.mean(fast.xd[fast.t_s > 3.0])
    assert v_base > 0.7 and v_fric < 0.5 * v_base
    assert fast.outcome == "righted"
    off = (RightingModel() + cls).simulate({"wing_skin_friction.C_f": 0.0})
    np.testing.assert_array_equal(off.states, base.states)


def test_rhs_is_pure_and_matches_the_simulation(model):
    eq = capsized_state("hanging")
    d = model.rhs(0.0, eq.z0)
    assert np.allclose(d[5:], 0.0, atol=1e-12)   # an equilibrium before the thrust
    d2 = model.rhs(0.2, eq.z0)
    assert d2[7] != 0.0 and np.array_equal(model.rhs(0.2, eq.z0), d2)


@pytest.mark.parametrize("module", ["righting", "righting_equilibria", "righting_sweep", "righting_energy"])
def test_docstring_examples_run(module):
    import doctest
    import importlib

    mod = importlib.import_module(f"suwave_analysis.models.{module}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_wing_skin_friction_is_documented_and_diagnosable():
    from suwave_analysis.compare.diagnose.catalogue import candidates_for

    d = catalogue("righting")["wing_skin_friction"].describe()
    assert d["doc"] and d["equation"] and d["kinds"] == ["righting"] and d["compiled"]
    assert all(p["unit"] and p["doc"] for p in d["params"].values())
    c = candidates_for("righting", only=["wing_skin_friction"])[0]
    assert c.free == ("wing_skin_friction.C_f",) and c.null == {"wing_skin_friction.C_f": 0.0}
    assert c.category == "hydrodynamic"
