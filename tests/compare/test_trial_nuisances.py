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


def test_drops_entering_tilted_get_their_entry_attitude(tmp_path):
    """Tilts of up to 25°: without the nuisance the baseline is 1.5-2.3x the noise (a gain of cos(tilt) per
    drop); with it the campaign is at the noise floor and each free tilt is the drop's truth within 3°."""
    import math

    truth = write_campaign(tmp_path, "impact", None, 2004, tilt_deg=25.0)["trials"]
    rep = compare(load_trials_for([tmp_path], "impact"), "impact", fit=["C_B", "C_V"])
    assert rep.fit_summary["weighted_rmse"] == pytest.approx(1.0, abs=0.06)
    tilts = [tr.nuisance["tilt"] for tr in rep.trials]
    assert sum(not t["free"] for t in tilts) == 1  # free in every drop it would trade with a shared gain
    for t, true in zip(tilts, truth):
        if t["free"]:
            assert math.degrees(t["value"]) == pytest.approx(true["_tilt_deg"], abs=3.0)


@pytest.mark.slow
def test_clean_drops_with_a_few_degrees_of_tilt_get_no_verdict(tmp_path):
    from suwave_analysis.compare.diagnose import diagnose

    write_campaign(tmp_path, "impact", None, 2004, tilt_deg=5.0)
    d = diagnose(load_trials_for([tmp_path], "impact"), model="impact").to_dict()
    assert d["status"] == "clean" and d["verdict"]["missing_effect"] is None
    assert d["baseline"]["rms_over_noise"] == pytest.approx(1.0, abs=0.1)


@pytest.mark.slow
def test_a_hidden_gain_is_still_found_on_tilted_drops(tmp_path):
    """A mounting tilt shared by every drop (``entry_angle``, 0.5 rad) on drops that enter tilted by up to
    15° (every drop's tilt above 7°, so free): the tilt held in one drop keeps the shared gain identifiable."""
    from _families import Drawn

    from suwave_analysis.compare.diagnose import diagnose
    from suwave_analysis.models.effects import catalogue

    cls = catalogue("impact", plugins=False)["entry_angle"]
    write_campaign(tmp_path, "impact", Drawn("catalogue", "impact", cls, {"beta": 0.5}, ("entry_angle",)), 2004,
                   tilt_deg=15.0)
    d = diagnose(load_trials_for([tmp_path], "impact"), model="impact").to_dict()
    assert d["verdict"]["missing_effect"] == "entry_angle" and d["status"] == "explained"
