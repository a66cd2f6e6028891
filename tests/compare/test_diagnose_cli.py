"""``suwave diagnose`` end to end on a small synthetic stand campaign: text, JSON contract, figures."""

from __future__ import annotations

import json

import jsonschema
import pytest

from suwave_analysis.cli import main
from suwave_analysis.models.results import parameters_of, schema


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    from suwave_analysis.synth import make_campaign

    d = tmp_path_factory.mktemp("diag_cli")
    make_campaign(d, "thrust", 3, hidden_effect=("battery_sag", {"k_sag": 0.03}), seed=11, write_t_command=True)
    return d


def test_cli_json_contract_and_figures(campaign, tmp_path, capsys):
    out = tmp_path / "d.json"
    rc = main(["diagnose", str(campaign), "--model", "thrust", "--fit", "T_ss,tau", "--json", str(out),
               "--plot", str(tmp_path / "fig")])
    assert rc == 0
    text = capsys.readouterr().out
    assert "verdict: battery_sag" in text and "ladder (dBIC against the rung above" in text
    d = json.loads(out.read_text())
    assert set(d) >= {"model", "trials", "noise_rms", "baseline", "candidates", "discovered", "verdict", "ladder",
                      "findings"}
    assert set(d["baseline"]) >= {"rmse", "bic", "params"}
    c0 = d["candidates"][0]
    assert set(c0) >= {"effect", "description", "rmse", "delta_bic", "params", "significant"}
    assert c0["effect"] == "battery_sag" and c0["significant"]
    assert set(c0["params"]["battery_sag.k_sag"]) >= {"value", "stderr"}
    assert c0["params"]["battery_sag.k_sag"]["value"] == pytest.approx(0.03, rel=0.1)
    assert d["baseline"]["params"]["T_ss"]["unit"] == "N" and d["baseline"]["params"]["tau"]["unit"] == "s"
    jsonschema.validate(d, schema())
    typed = {(p.scope, p.key): p.param for p in parameters_of(d)}
    assert typed[("battery_sag", "battery_sag.k_sag")].value == c0["params"]["battery_sag.k_sag"]["value"]
    assert typed[("baseline", "tau")].unit == "s"
    dbics = [c["delta_bic"] for c in d["candidates"] if c["significant"]]
    assert dbics == sorted(dbics)
    assert d["verdict"]["missing_effect"] == "battery_sag" and d["verdict"]["explanation"]
    assert [s["model"] for s in d["ladder"]][:2] == ["base", "base + battery_sag"]
    assert all(set(s) >= {"model", "rmse", "bic"} for s in d["ladder"])
    for f in d["findings"]:
        assert set(f) >= {"phase", "t_start_s", "t_end_s", "channel", "rmse", "noise_rms"}
    assert (tmp_path / "fig" / "diagnose_ladder.png").stat().st_size > 1000
    assert (tmp_path / "fig" / "diagnose_candidates.png").stat().st_size > 1000


def test_cli_json_to_stdout_and_bad_candidate(campaign, capsys):
    assert main(["diagnose", str(campaign), "--model", "thrust", "--candidate", "battery_sag,prop_wash",
                 "--json", "-"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {c["effect"] for c in d["candidates"]} == {"battery_sag", "prop_wash"}
    assert main(["diagnose", str(campaign), "--model", "thrust", "--candidate", "no_such_effect"]) == 2
    assert "no_such_effect" in capsys.readouterr().err


def test_the_story_redraws_each_rung_at_its_fitted_values(campaign):
    """DiagnosisReport.predict: the base and the battery_sag rung; the rung's residual sits at the noise floor."""
    import numpy as np

    from suwave_analysis.compare import diagnose
    from suwave_analysis.ingest.campaign import load_trials
    from suwave_analysis.report.specs_compare import story_specs

    rep = diagnose(load_trials([campaign]), model="thrust", fit=["T_ss", "tau"])
    assert [s.model for s in rep.ladder.steps][:2] == ["base", "base + battery_sag"]
    base, best = rep.predict(0), rep.predict(len(rep.ladder.steps) - 1)
    sigma = rep.channel_noise_floors()
    trial = next(iter(base))
    chan = next(iter(base[trial]))
    t, p0, y = base[trial][chan]
    r0 = np.sqrt(np.nanmean((np.asarray(p0) - y) ** 2))
    r1 = np.sqrt(np.nanmean((np.asarray(best[trial][chan][1]) - y) ** 2))
    assert r1 < r0 and r1 < 1.5 * sigma[trial][chan]
    specs = story_specs(rep, "thrust")
    assert len(specs) == len(base)
    names = [s["name"] for s in specs[0]["panels"][0]["series"]]
    assert names[:3] == ["measured", "base", "base + battery_sag"]
    assert specs[0]["panels"][1]["bands"][0]["y1"] == sigma[specs[0]["title"].split(":")[0]][
        specs[0]["panels"][0]["y_label"]]
