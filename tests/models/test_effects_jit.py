"""The catalogue's dynamic effects run compiled: each ``jit`` hook equals its ``forces`` form, and the
fast path with the hook reproduces the reference path with the plain-Python hook (the old behaviour).

The "Python twin" of an effect is the same class with ``jit = None``: the model then calls its
``forces`` method under scipy's ``solve_ivp``, which is how these effects ran before they had hooks.
Trajectories are compared at tight integrator tolerances (rtol 1e-11), so that what remains is the
physics of the two forms, not the step sequences of two integrators.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from suwave_analysis.models import _kernels as K
from suwave_analysis.models.effects import catalogue
from suwave_analysis.models.impact import ImpactModel, ImpactState
from suwave_analysis.models.takeoff import TakeoffModel, TakeoffState

#: non-trivial values: each moves the markers by centimetres (far above the 1e-7 tolerance below)
TAKEOFF = {"hinge_viscous": {"c_h": 0.002}, "hinge_coulomb": {"tau_c": 0.005, "w_eps": 0.8},
           "hinge_spring": {"k_h": 0.02, "qB_0": 1.3}, "wing_suction": {"c_s": 20.0},
           "surface_drag": {"c_w": 2.0}, "thrust_near_water": {"eps": -0.3, "h_0": 0.08},
           "body_drag_air": {"CdA": 0.05}}
IMPACT = {"skin_friction": {"C_f": 0.01}, "cavity": {"kappa": 0.5, "v_c": 2.5}}
TIGHT = {"rtol": 1e-11, "atol": 1e-13}


def _twin(cls):
    """The effect with its jit hook removed: the model runs its Python ``forces`` on the reference path."""
    return type(cls.__name__ + "Python", (cls,), {"jit": None})


def _values(kind, name):
    table = TAKEOFF if kind == "takeoff" else IMPACT
    return {f"{name}.{k}": v for k, v in table[name].items()}


def _takeoff_states(rng, n=400):
    """Random states spanning wet/dry body and tip, free and latched."""
    Z = np.zeros((n, 10))
    Z[:, 0] = rng.uniform(-0.1, 0.5, n)
    Z[:, 1] = rng.uniform(-0.2, 0.2, n)
    Z[:, 2] = rng.uniform(-0.5, 1.5, n)
    Z[:, 3] = rng.uniform(-0.2, 1.8, n)
    Z[:, 5:7] = rng.normal(0.0, 2.0, (n, 2))
    Z[:, 7:9] = rng.normal(0.0, 6.0, (n, 2))
    return Z, rng.uniform(0.0, 1.0, n), rng.integers(0, 2, n)


@pytest.mark.parametrize("name", sorted(TAKEOFF))
def test_takeoff_hook_equals_forces_hook(name):
    cls = catalogue("takeoff")[name]
    model = TakeoffModel() + cls
    values = model.resolve(_values("takeoff", name))
    p, P = model.vector(values), model.effects[0].vector(values)
    eff, loc = model.effects[0], model.effects[0].local(values)
    hooks = (cls.compiled(), cls.jit_python())
    Z, T, L = _takeoff_states(np.random.default_rng(7))
    active = 0
    for z, t, latched in zip(Z, T, L):
        M0, f0, aux = np.zeros((5, 5)), np.zeros(5), np.zeros(K.N_AUX)
        K.takeoff_mf(t, z, p, M0, f0, aux)
        want = eff.forces(TakeoffState(t, z, aux, values, bool(latched)), loc)
        want = np.zeros(5) if want is None else np.asarray(want, float)
        for hook in hooks:
            Q, M = np.zeros(5), np.zeros((5, 5))
            hook(t, z, aux, p, P, int(latched), Q, M)
            np.testing.assert_allclose(Q, want, rtol=1e-12, atol=1e-15)
            assert not M.any()
        active += bool(np.any(want != 0.0))
    assert 40 <= active  # the hook's conditions (wet tip, dry body, free hinge, ...) were met often
    assert cls.describe()["compiled"]


@pytest.mark.parametrize("name", sorted(TAKEOFF))
def test_takeoff_fast_path_matches_python_reference(name):
    cls = catalogue("takeoff")[name]
    fast_model, py_model = TakeoffModel() + cls, TakeoffModel() + _twin(cls)
    assert fast_model.fast_path_possible() and not py_model.fast_path_possible()
    vals = _values("takeoff", name)
    fast = fast_model.simulate(vals, t_end=0.8, **TIGHT)
    ref = py_model.simulate(vals, t_end=0.8, **TIGHT)
    ref_jit = fast_model.simulate(vals, t_end=0.8, method="reference", **TIGHT)  # the hook uncompiled
    base = TakeoffModel().simulate(t_end=0.8, **TIGHT)
    assert (fast.method, ref.method, ref_jit.method) == ("fast", "reference", "reference")
    assert fast.stop_reason == ref.stop_reason and fast.outcome == ref.outcome and fast.latched
    assert fast.latch_angle_deg == pytest.approx(ref.latch_angle_deg, abs=1e-6)
    assert fast.latch_time_s == pytest.approx(ref.latch_time_s, abs=1e-9)
    for other in (ref, ref_jit):
        assert other.t_s.size == fast.t_s.size
        np.testing.assert_allclose(fast.states[:, :4], other.states[:, :4], rtol=0, atol=1e-7)
        np.testing.assert_allclose(fast.states[:, 5:9], other.states[:, 5:9], rtol=0, atol=1e-5)
    assert np.max(np.abs(fast.states[:, :4] - base.states[:, :4])) > 1e-2  # the effect is really on


def test_takeoff_default_tolerances_and_composition():
    """Three hooks together (a diagnosis ladder), at docs/model.md's integrator settings."""
    cat = catalogue("takeoff")
    names = ("hinge_coulomb", "wing_suction", "surface_drag")
    vals = {k: v for n in names for k, v in _values("takeoff", n).items()}
    fast_model = TakeoffModel() + [cat[n] for n in names] + cat["wing_aero"]
    py_model = TakeoffModel() + [_twin(cat[n]) for n in names] + cat["wing_aero"]
    fast, ref = fast_model.simulate(vals), py_model.simulate(vals)
    assert fast.method == "fast" and ref.method == "reference"
    # the two integrators' step sequences differ around the kinks (tip leaving the water): 1e-5 deg
    assert fast.latch_angle_deg == pytest.approx(ref.latch_angle_deg, abs=1e-4)
    pre = fast.t_s < fast.latch_time_s
    np.testing.assert_allclose(fast.states[pre, :4], ref.states[pre, :4], rtol=0, atol=2e-5)


@pytest.mark.parametrize("name", sorted(IMPACT))
@pytest.mark.parametrize("geometry", ["wedge", "cone"])
def test_impact_hook_equals_forces_hook_and_runs_fast(name, geometry):
    cls = catalogue("impact")[name]
    fast_model, py_model = ImpactModel(geometry=geometry) + cls, ImpactModel(geometry=geometry) + _twin(cls)
    vals = _values("impact", name)
    values = fast_model.resolve(vals)
    p, P = fast_model.vector(values), fast_model.effects[0].vector(values)
    eff, loc = fast_model.effects[0], fast_model.effects[0].local(values)
    rng = np.random.default_rng(3)
    work = np.zeros(6)
    for x, v in zip(rng.uniform(-0.05, 0.6, 200), rng.normal(0.0, 6.0, 200)):
        z = np.array([x, v])
        K.impact_forces(x, v, p, work)
        want = float(eff.forces(ImpactState(0.01, x, v, work[0], work[1], work[2], work[3], values), loc))
        for hook in (cls.compiled(), cls.jit_python()):
            Q, M = np.zeros(5), np.zeros((5, 5))
            hook(0.01, z, work, p, P, 0, Q, M)
            assert Q[0] == pytest.approx(want, rel=1e-12, abs=1e-15) and not M.any() and not Q[1:].any()
            assert (Q[0] != 0.0) == (x > 0.0 and v != 0.0)
    fast, ref = fast_model.simulate(vals, v0=7.0), py_model.simulate(vals, v0=7.0)
    base = ImpactModel(geometry=geometry).simulate(v0=7.0)
    assert fast.method == "fast" and ref.method == "reference"
    assert fast.x_max_m == pytest.approx(ref.x_max_m, rel=1e-7)
    assert fast.t_C_s == pytest.approx(ref.t_C_s, rel=1e-7)
    assert fast.peak_decel_mps2 == pytest.approx(ref.peak_decel_mps2, rel=1e-6)
    assert abs(fast.x_max_m - base.x_max_m) > 1e-3
    t = np.arange(0.0, 0.9 * fast.t_C_s, 1e-4)
    a_fast = fast_model.simulate(vals, v0=7.0, t_eval=t).a_dec_mps2
    a_ref = py_model.simulate(vals, v0=7.0, t_eval=t).a_dec_mps2
    np.testing.assert_allclose(a_fast, a_ref, rtol=1e-6, atol=1e-6 * math.fabs(fast.peak_decel_mps2))
