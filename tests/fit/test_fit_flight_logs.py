"""The commands take flight logs: fit, diagnose and compare on segments of synthetic logs in the real formats.

Acceptance (issue 16): a DataFlash log and an MCAP with 8 dives at 2-10 m/s give C_B and C_V within 3 % with
intervals that cover; diagnose names a hidden effect placed in the dives and nothing on a clean log; a tlog of
thrust steps gives T_ss, tau and t0 like the stand logs; a 30-minute log with 10 dives gives 10 impact trials.
"""

from __future__ import annotations

import json

import pytest

from suwave_analysis.cli import main
from suwave_analysis.ingest.campaign import load_trials
from suwave_analysis.synth.flight import make_dive_log, make_thrust_log

CAVITY = ("cavity", {"kappa": 0.3})


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("flight_fit")
    return {
        "dataflash": make_dive_log(d / "dives.bin", "dataflash", 8, seed=21),
        "mcap": make_dive_log(d / "dives.mcap", "mcap", 8, seed=22),
        "dataflash_cavity": make_dive_log(d / "cav.bin", "dataflash", 8, seed=23, hidden_effect=CAVITY),
        "mcap_cavity": make_dive_log(d / "cav.mcap", "mcap", 8, seed=24, hidden_effect=CAVITY),
    }


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["dataflash", "mcap"])
def test_fit_impact_on_a_log_recovers_C_B_and_C_V(logs, fmt, tmp_path):
    truth = logs[fmt]
    out = tmp_path / "fit.json"
    assert main(["fit", "impact", truth["path"], "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert len(d["drops"]) == 8 and not d["failures"]
    for name in ("C_B", "C_V"):
        true = truth["values"][name]
        assert d[name]["value"] == pytest.approx(true, rel=0.03), (name, d[name])
        lo, hi = d[name]["ci95"]
        assert lo <= true <= hi, (name, d[name])


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["dataflash", "mcap"])
def test_diagnose_on_a_log_names_the_hidden_effect_and_nothing_on_a_clean_log(logs, fmt, tmp_path):
    out = tmp_path / "d.json"
    assert main(["diagnose", logs[f"{fmt}_cavity"]["path"], "--model", "impact", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["verdict"]["missing_effect"] == "cavity"
    assert main(["diagnose", logs[fmt]["path"], "--model", "impact", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["verdict"]["missing_effect"] is None


@pytest.mark.slow
def test_thrust_steps_from_a_tlog_fit_like_stand_logs(tmp_path):
    truth = make_thrust_log(tmp_path / "stand.tlog", 4, seed=31)
    out = tmp_path / "t.json"
    assert main(["fit", "thrust", str(tmp_path / "stand.tlog"), "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert [s["trial"] for s in d["logs"]] == [f"stand#thrust{i}" for i in range(1, 5)]
    vals = {k: d["pooled"][f"{k}_{u}"]["value"] for k, u in (("T_ss", "N"), ("tau", "s"), ("t0", "s"))}
    assert vals["T_ss"] == pytest.approx(truth["values"]["T_ss"], rel=0.01)
    assert vals["tau"] == pytest.approx(truth["values"]["tau"], rel=0.03)
    assert vals["t0"] == pytest.approx(truth["values"]["t0"], abs=0.004)


@pytest.mark.slow
def test_a_30_minute_log_with_10_dives_gives_10_impact_trials(tmp_path):
    truth = make_dive_log(tmp_path / "long.bin", "dataflash", 10, seed=41, rest_s=(170.0, 176.0))
    trials = load_trials(tmp_path / "long.bin")
    assert 29 * 60 < truth["dives"][-1]["t_entry_s"] < 31 * 60
    assert [t.name for t in trials] == [f"long#impact{i}" for i in range(1, 11)]
    assert all(t.kind == "impact" for t in trials)


def test_compare_takes_a_log_segment(logs, tmp_path):
    out = tmp_path / "c.json"
    rc = main(["compare", logs["dataflash"]["path"] + "#impact3", "--model", "impact", "--json", str(out)])
    assert rc == 0
    assert "impact3" in out.read_text()
