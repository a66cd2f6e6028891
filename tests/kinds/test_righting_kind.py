"""The righting trial kind (issue 17 item 3, docs/model.md §8): synth campaign -> compare, diagnose, events."""

from __future__ import annotations

import pytest

from suwave_analysis.ingest.campaign import load_trials
from suwave_analysis.kinds.registry import get_kind, kind_names, make_model
from suwave_analysis.models.righting import RightingModel
from suwave_analysis.synth.righting import make_righting_campaign

CANDIDATES = ["wing_skin_friction", "wing_aero", "hinge_viscous", "water_inertia"]


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    d = tmp_path_factory.mktemp("righting_clean")
    man = make_righting_campaign(d, 1, seed=4)
    return man, load_trials([d])


def test_registered_with_its_model_and_sidecar_keys(clean):
    assert "righting" in kind_names()
    spec = get_kind("righting")
    assert spec.model is RightingModel and isinstance(make_model("righting", ["wing_skin_friction"]), RightingModel)
    assert {p for p, _ in spec.config_params.values()} <= set(RightingModel().params())
    _, trials = clean
    assert [t.kind for t in trials] == ["righting"]


def test_clean_campaign_compares_at_noise_level_and_events_agree(clean):
    from suwave_analysis.compare.report import compare
    from suwave_analysis.kinds.base import build_measurements

    man, trials = clean
    rep = compare(trials, model="righting")
    s = rep.summary()
    assert s["n_significant_findings"] == 0 and s["weighted_rmse"] < 1.2   # in noise units
    (m,) = build_measurements(trials, make_model("righting"))
    nv = m.nuisance.valuesdict()
    ev = {e["event"]: e for e in m.events(m.base_values, nv)}
    truth = man.trials[0].truth
    t_cmd = truth["t_command_s"]
    assert nv["t_cmd"] == t_cmd   # from the sidecar
    # measured from the markers (5 ms frames, 0.5 mm noise) vs the truth: within a frame
    assert abs(ev["t_vertical"]["measured"] - (truth["t_vertical_s"] - t_cmd)) < 0.005
    assert abs(ev["t_righted"]["measured"] - (truth["t_righted_s"] - t_cmd)) < 0.005
    assert abs(ev["t_righted"]["error"]) < 0.005


def test_clean_campaign_gives_no_verdict(clean):
    from suwave_analysis.compare.diagnose import diagnose

    rep = diagnose(clean[1], model="righting", candidates=CANDIDATES)
    assert rep.missing_effect is None


@pytest.mark.slow
def test_hidden_skin_friction_is_found(tmp_path):
    from suwave_analysis.compare.diagnose import diagnose

    make_righting_campaign(tmp_path, 1, hidden_effect=("wing_skin_friction", {"C_f": 0.01}), seed=4)
    # two candidates that both slow the floating vehicle down: the hidden one must win
    rep = diagnose(load_trials([tmp_path]), model="righting", candidates=["wing_skin_friction", "wing_aero"],
                   ladder_depth=1)
    assert rep.missing_effect == "wing_skin_friction"
