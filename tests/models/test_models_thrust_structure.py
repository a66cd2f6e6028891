"""Thrust step (docs/model.md §1) and root stress (§4)."""

import numpy as np
import pytest

from suwave_analysis.errors import ModelError
from suwave_analysis.models.effects.dead_time import DeadTime
from suwave_analysis.models.structure import root_stress
from suwave_analysis.models.thrust import ThrustModel, thrust_step


def test_thrust_step_values():
    t = np.array([-1.0, 0.0, 0.05, 0.15, 0.2, 10.0])
    T = thrust_step(t, 8.5, 0.1, 0.05)
    assert T[:3].tolist() == [0.0, 0.0, 0.0]
    assert T[3] == pytest.approx(8.5 * (1 - np.exp(-1)), rel=1e-12)
    assert T[4] == pytest.approx(6.60339, abs=5e-6)  # docs/model.md §2.6 unit-test state
    assert T[5] == pytest.approx(8.5, rel=1e-12)
    assert np.ndim(thrust_step(0.2, 8.5, 0.1, 0.05)) == 0
    with pytest.raises(ModelError):
        thrust_step(t, 8.5, 0.0, 0.05)


def test_thrust_model_and_dead_time():
    t = np.linspace(0, 1, 1001)
    base = ThrustModel().simulate({"T_ss": 8.0}, t)
    delayed = (ThrustModel() + DeadTime).simulate({"T_ss": 8.0, "dead_time.dt": 0.03}, t)
    np.testing.assert_allclose(delayed.thrust_N[100:], base.thrust_N[70:-30], atol=1e-12)
    assert base.to_pandas().index.name == "t_s"
    assert delayed.params["t0"] == pytest.approx(0.08)


def test_root_stress_model_md_section_4():
    r = root_stress(116.1)
    assert r.moment_Nm == pytest.approx(6.78, abs=0.005)
    assert r.stress_pa == pytest.approx(63.4e3, rel=2e-3)
    assert r.safety_factor == pytest.approx(4.7, abs=0.05)
    assert r.stress_normal_pa == pytest.approx(790e3, rel=2e-3)
    assert r.safety_factor_normal < 1.0
    with pytest.raises(ModelError):
        root_stress(100.0, e=0.0)
