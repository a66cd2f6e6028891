"""A takeoff trial from a flight log, end to end (issue 16): a ROS 2 recording of motion-capture poses, the body
IMU and the autopilot's throttle command is cut at the throttle step into ``<log>#takeoff1``, whose command
time is the step; ``compare`` and ``diagnose`` then treat it as a Vicon trial: at the noise floor on a clean log
with the command time recovered, the hidden ``wing_aero`` named, nothing on the clean logs.
"""

from __future__ import annotations

import json

import pytest

from suwave_analysis.cli import main
from suwave_analysis.ingest.campaign import load_trials
from suwave_analysis.synth import make_campaign

LOG = {"takeoff_format": "mcap", "write_t_command": False, "throttle_topic": True}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    clean, aero = tmp_path_factory.mktemp("takeoff_log_clean"), tmp_path_factory.mktemp("takeoff_log_aero")
    man = make_campaign(clean, "takeoff", 2, seed=3, **LOG)
    make_campaign(aero, "takeoff", 2, seed=12, hidden_effect="wing_aero", **LOG)
    return {"clean": clean / "takeoff", "aero": aero / "takeoff", "truth": man}


def test_the_throttle_step_makes_the_takeoff_segment_and_its_command_time(logs):
    trials = load_trials(logs["clean"])
    assert [t.name for t in trials] == ["takeoff_01#takeoff1", "takeoff_02#takeoff1"]
    for t, truth in zip(trials, logs["truth"].trials):
        assert t.kind == "takeoff" and t.sources["t_command_s"] == "segment:throttle step"
        assert t.get("t_command_s") - 1.7e9 == pytest.approx(truth.truth["t_command_s"], abs=1e-6)
        assert {"/vicon/SUWAVE_wing/pose", "/vicon/SUWAVE_body/pose"} <= set(t.recording.tables)


@pytest.mark.slow
def test_compare_a_takeoff_log_like_a_vicon_trial(logs, tmp_path):
    out = tmp_path / "c.json"
    assert main(["compare", str(logs["clean"]), "--model", "takeoff", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["fit_summary"]["weighted_rmse"] == pytest.approx(1.0, abs=0.15)
    for t in d["trials"]:
        assert t["name"].endswith("#takeoff1")
        assert t["nuisance"]["t_cmd"]["source"] == "log throttle step"
        assert not [f for f in t["findings"] if f["significant"]]
        ev = {e["event"]: e for e in t["events"]}
        assert abs(ev["latch_time"]["error"]) < 0.004 and abs(ev["latch_angle"]["error"]) < 1.0


@pytest.mark.slow
def test_diagnose_a_takeoff_log_names_the_hidden_effect_and_nothing_on_a_clean_log(logs, tmp_path):
    out = tmp_path / "d.json"
    assert main(["diagnose", str(logs["aero"]), "--model", "takeoff", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["verdict"]["missing_effect"] == "wing_aero"
    assert main(["diagnose", str(logs["clean"]), "--model", "takeoff", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["verdict"]["missing_effect"] is None
