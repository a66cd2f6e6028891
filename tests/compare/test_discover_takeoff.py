"""Takeoff discovery on the sample takeoffs (sample_logs/takeoff): the library terms simulate (their
bounds are scaled to the term; the degeneracy probe steps by the parameter's scale, not a ±1e6 bound
range), and a discovery failure is non-fatal but reported as ``discovery_error``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.catalogue import Candidate
from suwave_analysis.compare.diagnose.core import run_diagnosis
from suwave_analysis.compare.discover.takeoff import TAKEOFF_TERMS, library_term
from suwave_analysis.errors import FitError
from suwave_analysis.models.params import Parameter, Parameters

SAMPLE = Path(__file__).resolve().parents[2] / "sample_logs" / "takeoff"


@pytest.fixture(scope="module")
def trials():
    if not SAMPLE.is_dir():
        pytest.skip("sample_logs/takeoff not present")
    from suwave_analysis.compare.problem import load_trials_for

    return load_trials_for([SAMPLE], "takeoff")


def test_library_is_the_declared_basis_and_bounds_scale_with_the_probe():
    # the basis: every coordinate's monomials of degree <= 2 (with magnitudes and sign of the rate),
    # the thrust-line terms and the thrust lags; no term is written by hand
    assert "qB:qB_dot|qB_dot|" in TAKEOFF_TERMS and "line:T*L_I" in TAKEOFF_TERMS
    assert "qB:sign(qB_dot)" in TAKEOFF_TERMS and "line:lag16ms" in TAKEOFF_TERMS
    for key, spec in TAKEOFF_TERMS.items():
        cls = library_term(key, spec, 2e-4)
        p = cls().params()[f"{cls.name}.c"]
        assert p.upper == pytest.approx(0.2) and p.lower == -p.upper
        assert p.unit == (spec.info.unit or "1")


def test_probe_of_a_wide_bounded_coefficient_does_not_break_the_integration(trials):
    """The colleague's cause: c in ±1e6 was probed with 1e-4 x 2e6 = 200 (integration failure)."""
    from suwave_analysis.compare.problem import ComparisonProblem
    from suwave_analysis.kinds.registry import make_model

    key = "qB:qB_dot|qB_dot|"
    wide = library_term(key, TAKEOFF_TERMS[key], 1e3)
    prob = ComparisonProblem(trials[:1], make_model("takeoff") + wide(), [f"{wide.name}.c"])
    assert np.isfinite(prob.residual(prob.initial_values())).all()


@pytest.mark.slow
def test_sample_takeoff_discovery_runs_and_names_a_term(trials):
    from suwave_analysis.compare.diagnose import diagnose

    d = diagnose(trials, model="takeoff", candidates=["hinge_spring"]).to_dict()
    assert d["verdict"]["missing_effect"] is None
    assert d["discovery_error"] is None, d["discovery_error"]
    assert d["discovered"] and "discovery failed" not in d["verdict"]["explanation"]


class _Toy:
    def __init__(self, effects):
        self.params = Parameters([Parameter("off", 0.0, "1", -1, 1)]
                                 + ([Parameter("e.a", 0.0, "1", -1, 1)] if effects else []))
        self.noise_rms = 1.0
        self.y = np.random.default_rng(4).normal(0, 1, 400) + np.sin(np.linspace(0, 20, 400)) * 3

    def residual(self, v):
        return self.y - v["off"]


def test_a_failing_discovery_is_non_fatal_and_reported():
    def broken(fit, problem):
        raise FitError("takeoff integration failed: step size")

    cands = [Candidate("e", "an effect", lambda: ("e",), ("e.a",), {"e.a": 0.0})]
    d = run_diagnosis(_Toy, cands, model="toy", discover=broken, screen=False).to_dict()
    assert d["verdict"]["missing_effect"] is None
    assert "takeoff integration failed" in d["discovery_error"]
    assert "discovery failed" in d["verdict"]["explanation"] and d["discovered"] == []


@pytest.mark.parametrize("key", ["qB:qB_dot|qB_dot|", "y:y_dot*L_I", "line:lag32ms"])
def test_compiled_library_term_matches_the_reference_path(key):
    from suwave_analysis.kinds.registry import make_model

    cls = library_term(key, TAKEOFF_TERMS[key], 1.0)
    model = make_model("takeoff") + cls()
    c = {"qB:qB_dot|qB_dot|": -2e-4, "y:y_dot*L_I": -2.0, "line:lag32ms": 1.0}[key]
    t = np.linspace(0.0, 0.6, 61)
    fast = model.simulate({f"{cls.name}.c": c}, t_end=0.6, t_eval=t, method="fast")
    ref = model.simulate({f"{cls.name}.c": c}, t_end=0.6, t_eval=t, method="reference")
    base = make_model("takeoff").simulate(None, t_end=0.6, t_eval=t)
    assert np.allclose(fast.states[:, :4], ref.states[:, :4], rtol=1e-3, atol=2e-4)
    assert np.max(np.abs(fast.states[:, :4] - base.states[:, :4])) > 1e-3  # the term visibly acts
