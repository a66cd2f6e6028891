"""``fit impact`` and ``compare``/``diagnose`` see the same drop: one entry speed, threshold and window.

The drop's preprocessing is decided once, in ``kinds.impact``; these tests run both paths on the same
files (CLI and library) and compare what each took from the data.
"""

from __future__ import annotations

import json

import pytest

from suwave_analysis.cli import main
from suwave_analysis.compare.diagnose.adapters import comparison_builder
from suwave_analysis.compare.problem import ComparisonProblem
from suwave_analysis.fit import impact as fit_impact_mod
from suwave_analysis.fit.impact import fit_impact
from suwave_analysis.ingest.campaign import load_trials
from suwave_analysis.kinds import impact as kind
from suwave_analysis.synth import make_campaign


@pytest.fixture(scope="module")
def drops(tmp_path_factory):
    """Three drops without a measured speed: the free fall (and the sidecar's drop height) must decide."""
    d = tmp_path_factory.mktemp("agree_impact")
    make_campaign(d, "impact", 3, seed=21, noise="low", velocities=[2.5, 4.0, 6.0], write_velocity=False)
    return d


def test_one_threshold_for_both_paths() -> None:
    assert fit_impact_mod.FREE_FALL_THRESHOLD is kind.FREE_FALL_THRESHOLD
    assert fit_impact_mod.MIN_FREE_FALL_FOR_SPEED_S is kind.MIN_FREE_FALL_FOR_SPEED_S


def test_fit_and_compare_and_diagnose_take_the_same_speed_bias_and_entry(drops) -> None:
    trials, failures = load_trials([drops], on_error="collect")
    assert not failures and len(trials) == 3
    fitted = {d.name: d for d in fit_impact(trials).drops}
    compared = {m.name: m for m in ComparisonProblem(trials, "impact").measurements}
    diagnosed = {m.name: m for m in comparison_builder(trials, "impact")[0](()).problem.measurements}
    assert set(fitted) == set(compared) == set(diagnosed) == {t.name for t in trials}
    for name, d in fitted.items():
        for m in (compared[name], diagnosed[name]):
            assert d.v_source == m.speed.source == "free_fall"  # sidecar drop_height_m is only the fallback
            assert m.speed.v0_mps == d.v0_mps
            assert m.nuisance["v0"].value == d.v0_mps
            assert (m.free_fall.t_start_s, m.free_fall.t_end_s) == d.free_fall_s
            assert m.free_fall.bias_mps2 == d.bias_mps2 == m.nuisance["bias"].value
            assert m.t_entry_detected_s == d.t_entry_s
            # the comparison window starts at the entry (refined against the model within one sample)
            assert abs(m.window[0] - d.t_entry_s) <= 1.5 / d.rate_hz


def test_the_commands_report_the_same_entry_speed(drops, tmp_path) -> None:
    fj, cj = tmp_path / "fit.json", tmp_path / "cmp.json"
    assert main(["fit", "impact", str(drops), "--json", str(fj)]) == 0
    assert main(["compare", str(drops), "--model", "impact", "--json", str(cj)]) == 0
    fit = {d["name"]: d for d in json.loads(fj.read_text())["drops"]}
    cmp_ = {t["name"]: t for t in json.loads(cj.read_text())["trials"]}
    assert set(fit) == set(cmp_)
    for name, d in fit.items():
        v0 = cmp_[name]["nuisance"]["v0"]
        assert v0["start"] == pytest.approx(d["impact_velocity_mps"], rel=1e-12)
        assert v0["source"].startswith("free fall") and d["velocity_source"] == "free_fall"
        assert cmp_[name]["nuisance"]["bias"]["start"] == pytest.approx(d["bias_mps2"], rel=1e-12)
