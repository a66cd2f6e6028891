"""Takeoff discovery on the sample takeoffs (sample_logs/takeoff): the library terms simulate (their
bounds are scaled to the term; the degeneracy probe steps by the parameter's scale, not a ±1e6 bound
range), and a discovery failure is non-fatal but reported as ``discovery_error``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.catalogue import Candidate
from suwave_analysis.compare.diagnose.core import run_diagnosis
from suwave_analysis.compare.discover.takeoff import _BOUND, TAKEOFF_TERMS, LibraryForce, _step, _term
from suwave_analysis.errors import FitError
from suwave_analysis.models.params import Parameter, Parameters

SAMPLE = Path(__file__).resolve().parents[2] / "sample_logs" / "takeoff"


@pytest.fixture(scope="module")
def trials():
    if not SAMPLE.is_dir():
        pytest.skip("sample_logs/takeoff not present")
    from suwave_analysis.compare.problem import load_trials_for

    return load_trials_for([SAMPLE], "takeoff")


def test_library_bounds_scale_with_the_term():
    for key, (coord, phi, info) in TAKEOFF_TERMS.items():
        p = _term(key, coord, phi, info.unit)().params()[f"lib_{key}.c"]
        expected = _BOUND.get(key, 1e3 * _step(coord, key))  # thrust-line terms: a physical bound
        assert p.upper == pytest.approx(expected) and p.lower == -p.upper
        assert p.unit == info.unit


def test_probe_of_a_wide_bounded_coefficient_does_not_break_the_integration(trials):
    """The colleague's cause: c in ±1e6 was probed with 1e-4 x 2e6 = 200 (integration failure)."""
    from suwave_analysis.compare.problem import ComparisonProblem
    from suwave_analysis.kinds.registry import make_model

    wide = type("WideTerm", (LibraryForce,), {"phi": staticmethod(lambda s: abs(s.qd[3]) * s.qd[3]),
                                              "coord": 3, "name": "lib_wide"})
    prob = ComparisonProblem(trials[:1], make_model("takeoff") + wide(), ["lib_wide.c"])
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


@pytest.mark.parametrize("key", ["qBd_abs", "LI_yd"])
def test_compiled_library_term_matches_the_python_hook(trials, key):
    from suwave_analysis.compare.problem import ComparisonProblem
    from suwave_analysis.kinds.registry import make_model

    coord, phi, info = TAKEOFF_TERMS[key]
    fast = _term(key, coord, phi, info.unit)
    assert fast.jit is not None
    slow = type("Slow", (fast,), {"jit": None, "forces": LibraryForce.forces})
    out = []
    for cls in (fast, slow):
        prob = ComparisonProblem(trials[:1], make_model("takeoff") + cls(), [])
        out.append(prob.residual({f"lib_{key}.c": 20 * _step(coord, key)}))
    assert np.allclose(out[0], out[1], rtol=1e-4, atol=1e-3)
    base = ComparisonProblem(trials[:1], make_model("takeoff"), []).residual({})
    assert np.max(np.abs(out[0] - base)) > 0.1  # the term visibly changes the prediction
