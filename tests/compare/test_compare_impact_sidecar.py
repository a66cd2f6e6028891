"""Impact comparison: the sidecar's nose geometry and vehicle values reach the model; nuisance labels."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from compare_fakes import drop_table, make_trial

from suwave_analysis.compare.report import compare
from suwave_analysis.models.impact import ImpactModel

SIDE = {"m": 0.9, "e": 0.02, "phi": math.radians(50.0), "cone_half_angle": math.radians(45.0)}
CFG = {"mass_kg": 0.9, "e_m": 0.02, "phi_deg": 50.0, "cone_half_angle_deg": 45.0}


class _Truth(ImpactModel):
    """The impact model with the sidecar's values as defaults (to simulate the measurement)."""

    def base_params(self):
        p = super().base_params()
        for k, v in SIDE.items():
            p = p.replace(replace(p[k], value=v))
        return p


@pytest.mark.parametrize("nose", ["cone", "wedge"])
def test_sidecar_nose_and_vehicle_values_reach_the_model(nose) -> None:
    rng = np.random.default_rng(11)
    tab, _ = drop_table("accel", rng, v0=4.4, bias=0.11, noise=0.2, model=_Truth(geometry=nose))
    trial = make_trial("d", "impact", {"accel": tab}, {"nose": nose, "impact_velocity_mps": 4.4, **CFG})
    rep = compare([trial], "impact")
    assert rep.model == f"ImpactModel(geometry={nose!r})"
    t = rep.trials[0]
    assert t.model == rep.model
    for k, v in SIDE.items():
        assert t.model_values[k]["value"] == pytest.approx(v)
    assert t.weighted_rmse == pytest.approx(1.0, abs=0.15)  # the sidecar's model explains the drop
    nu = t.nuisance["bias"]
    assert nu["source"] == "free-fall mean" and nu["start"] == pytest.approx(0.11, abs=0.03)
    assert nu["value"] == pytest.approx(0.11, abs=0.05) and nu["at_bound"] is None
    # the default (wedge, 0.584 kg) model does not: proof that the sidecar values were used above
    bare = make_trial("d", "impact", {"accel": tab}, {"impact_velocity_mps": 4.4})
    assert compare([bare], "impact").trials[0].weighted_rmse > 3


def test_a_fitted_nuisance_on_its_bound_says_so() -> None:
    rng = np.random.default_rng(12)
    tab, _ = drop_table("accel", rng, v0=6.0, bias=0.1, noise=0.2)
    trial = make_trial("d", "impact", {"accel": tab}, {"impact_velocity_mps": 7.5})  # 25 % too fast
    nu = compare([trial], "impact").trials[0].nuisance["v0"]
    assert nu["start"] == pytest.approx(7.5) and nu["bounds"] == pytest.approx([6.75, 8.25])
    assert nu["value"] == pytest.approx(6.75) and nu["at_bound"] == "lower"
    assert nu["label"] == "fitted from 7.5 (sidecar impact_velocity_mps), at its lower bound 6.75 m/s"
    ok = make_trial("e", "impact", {"accel": tab}, {"impact_velocity_mps": 6.1})
    nu = compare([ok], "impact").trials[0].nuisance["v0"]
    assert nu["at_bound"] is None and nu["label"] == "fitted from 6.1 (sidecar impact_velocity_mps)"


def test_a_measured_free_fall_pins_the_bias_against_a_wrong_model() -> None:
    """A wrong model (wedge, default mass, for a heavy cone's drop) may not push the bias half a g away."""
    from suwave_analysis.units import G

    rng = np.random.default_rng(13)
    tab, _ = drop_table("accel", rng, v0=4.4, bias=0.11, noise=0.2, model=_Truth(geometry="cone"))
    nu = compare([make_trial("d", "impact", {"accel": tab}, {"impact_velocity_mps": 4.4})], "impact").trials[0].nuisance
    b = nu["bias"]
    assert b["start"] == pytest.approx(0.11, abs=0.03)
    assert b["bounds"] == pytest.approx([b["start"] - 0.05 * G, b["start"] + 0.05 * G])
    assert abs(b["value"] - 0.11) < 0.05 * G + 0.03
