"""The kind registry: one factory, one error, declared kinds, and a fourth kind added as one module."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import suwave_analysis.kinds as kinds_pkg
from suwave_analysis.errors import UnknownKindError
from suwave_analysis.kinds import registry
from suwave_analysis.kinds.base import build_measurements, model_kind
from suwave_analysis.kinds.registry import get_kind, kind_names, make_model

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "compare"))
from compare_fakes import make_trial  # noqa: E402

from suwave_analysis.data import Table  # noqa: E402


def test_the_three_kinds_declare_their_model() -> None:
    assert kind_names() == ("impact", "takeoff", "thrust")
    for name in kind_names():
        spec = get_kind(name)
        assert spec.name == name and spec.model.kind == name
        model = make_model(name)
        assert model_kind(model) == name and type(model) is spec.model
        assert set(spec.fitted) <= set(model.params())
        assert {p for p, _ in spec.config_params.values()} <= set(model.params())


@pytest.mark.parametrize("call", [lambda: get_kind("bogus"), lambda: make_model("bogus"),
                                  lambda: make_model(object()), lambda: build_measurements([], "bogus")])
def test_one_error_for_an_unknown_kind(call) -> None:
    with pytest.raises(UnknownKindError, match="expected one of 'impact', 'takeoff', 'thrust'") as err:
        call()
    assert isinstance(err.value, ValueError)


def test_the_kind_is_declared_never_guessed_from_a_class_name() -> None:
    class ThrustLookalike:  # a name that says "thrust", no declared kind
        def params(self):
            return {}

        def simulate(self):
            return None

    with pytest.raises(UnknownKindError, match="unknown kind None"):
        model_kind(ThrustLookalike())


RIGHTING = '''
"""A righting trial (test kind): the roll angle decays to 0 with time constant T."""
from typing import Any, ClassVar, Mapping
import math
import numpy as np
from suwave_analysis.models.base import Model
from suwave_analysis.models.params import Parameter, Parameters
from suwave_analysis.kinds.base import Measurement
from suwave_analysis.kinds.registry import TrialKind


class RightingModel(Model):
    kind: ClassVar[str] = "righting"

    def base_params(self) -> Parameters:
        return Parameters([Parameter("T", 0.5, "s", 0.01, 10.0, doc="righting time constant"),
                           Parameter("theta0", 1.0, "rad", 0.0, 3.2, vary=False, doc="initial roll")])

    def simulate(self, params: Any = None, t: Any = None):
        v = self.params().valuesdict() if params is None else dict(params)
        return np.asarray(v["theta0"]) * np.exp(-np.asarray(t, float) / v["T"])


class RightingMeasurement(Measurement):
    kind = "righting"
    config_params = {"roll0_deg": ("theta0", math.radians)}

    def __init__(self, trial, model, name, options=None):
        super().__init__(trial, model, name, "imu", options)
        tab = trial.recording.tables["imu"]
        self.t_s = np.asarray(tab.t_s, float)
        self.window = (float(self.t_s[0]), float(self.t_s[-1]))
        self._add_channel("roll", np.asarray(tab.columns["roll"], float), "rad")

    def _simulate(self, mvals, *extra):
        return self.model.simulate(mvals, self.t_s)

    def predict(self, mvals, nvals):
        return {"roll": self.simulate(mvals)}

    def signals(self, mvals, nvals):
        return {"roll": self.simulate(mvals)}


def _build(trial, model, options):
    return [RightingMeasurement(trial, model, trial.name, options)]


KIND = TrialKind("righting", RightingModel, _build, RightingMeasurement.config_params, fitted=("T",),
                 results=("T_s",), doc="a capsized vehicle righting itself")
'''


def test_a_fourth_kind_is_one_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A module dropped into the kinds package (here: a directory added to its path) is a kind everywhere."""
    (tmp_path / "righting.py").write_text(textwrap.dedent(RIGHTING), encoding="utf-8")
    monkeypatch.setattr(kinds_pkg, "__path__", [*kinds_pkg.__path__, str(tmp_path)])
    registry.kind_names.cache_clear()
    monkeypatch.delitem(sys.modules, "suwave_analysis.kinds.righting", raising=False)
    try:
        assert kind_names() == ("impact", "righting", "takeoff", "thrust")
        from suwave_analysis.compare.problem import ComparisonProblem

        rng = np.random.default_rng(12)
        t = np.linspace(0.0, 3.0, 301)
        roll = np.radians(40.0) * np.exp(-t / 0.8) + 0.002 * rng.standard_normal(t.size)
        trial = make_trial("capsize_01", "righting", {"imu": Table("imu", t, {"roll": roll}, {"roll": "rad"})},
                           {"roll0_deg": 40.0})
        problem = ComparisonProblem([trial], "righting", fit=list(get_kind("righting").fitted))
        res = problem.fit()
        assert res.values["T"] == pytest.approx(0.8, rel=0.01)
        assert problem.measurements[0].base_values["theta0"] == pytest.approx(np.radians(40.0))
    finally:
        sys.modules.pop("suwave_analysis.kinds.righting", None)
        registry.kind_names.cache_clear()


def test_the_sidecar_schema_accepts_exactly_the_registered_kinds() -> None:
    """ingest (below kinds/) keeps its own list of the ``kind`` values a sidecar may give; it must not drift."""
    from suwave_analysis.ingest.sidecar import KINDS

    assert sorted(KINDS) == list(kind_names())
