"""Per-trial nuisances as in grey-box identification (issue 13 item 1): campaigns whose trials differ as
real ones do (±0.5° body angle at rest, ±1 % thrust per trial, ±1 % drop speed; the generalization
benchmark's writer, benchmarks/_families.py) are at the noise floor, the nuisances recover each trial's
truth, and a clean campaign gets no verdict."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from _families import write_campaign  # noqa: E402

from suwave_analysis.compare import compare  # noqa: E402
from suwave_analysis.compare.problem import load_trials_for  # noqa: E402


def test_takeoff_trials_get_their_rest_angle_and_thrust_level(tmp_path):
    truth = write_campaign(tmp_path, "takeoff", None, 2001)["trials"]
    rep = compare(load_trials_for([tmp_path], "takeoff"), "takeoff")
    assert rep.fit_summary["weighted_rmse"] == pytest.approx(1.0, abs=0.08)
    for tr, true in zip(rep.trials, truth):
        assert tr.nuisance["dqB0"]["value"] == pytest.approx(true["_dqB"], abs=0.002)  # ~0.1 deg
        assert tr.nuisance["k_T"]["value"] == pytest.approx(true["T_ss"] / 8.5, abs=0.004)
        # the body hangs in the water at rest (its markers and pose unseen): the start is then zero
        assert tr.nuisance["dqB0"]["free"] and tr.nuisance["k_T"]["free"]


def test_thrust_logs_get_their_gain(tmp_path):
    write_campaign(tmp_path, "thrust", None, 2000)
    rep = compare(load_trials_for([tmp_path], "thrust"), "thrust", fit=["T_ss", "tau", "t0"])
    assert rep.fit_summary["weighted_rmse"] == pytest.approx(1.0, abs=0.1)
    gains = [tr.nuisance["gain"] for tr in rep.trials]
    assert sum(not g["free"] for g in gains) == 1  # degenerate with T_ss: held in one log
    assert all(abs(g["value"] - 1.0) < 0.03 for g in gains)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2000, 2001, 2002])
def test_clean_campaign_with_trial_variation_gets_no_verdict(tmp_path, seed):
    from suwave_analysis.compare.diagnose import diagnose

    kind = ("takeoff", "impact", "thrust")[seed % 3]
    write_campaign(tmp_path, kind, None, seed)
    d = diagnose(load_trials_for([tmp_path], kind), model=kind).to_dict()
    assert d["status"] == "clean" and d["verdict"]["missing_effect"] is None
    assert d["baseline"]["rms_over_noise"] == pytest.approx(1.0, abs=0.1)
