"""``suwave compare``: the JSON contract, the human output, figures, errors."""

from __future__ import annotations

import json

import jsonschema
import pytest

from suwave_analysis.cli import main
from suwave_analysis.models.results import errors_of, parameters_of, schema
from suwave_analysis.synth import make_campaign


@pytest.fixture(scope="module")
def thrust_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("cmp_thrust")
    make_campaign(d, "thrust", 2, seed=4, noise="low", hidden_effect="dead_time")
    return d


def test_json_contract(thrust_dir, tmp_path, capsys) -> None:
    out = tmp_path / "c.json"
    assert main(["compare", str(thrust_dir), "--model", "thrust", "--fit", "T_ss,tau", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert {"model", "kind", "effects", "fit", "parameters", "fit_summary", "summary", "trials", "before"} <= set(d)
    assert d["fit"] == ["T_ss", "tau"] and d["before"] is None
    t = d["trials"][0]
    assert {"name", "path", "window", "weighted_rmse", "channels", "events", "nuisance", "phases", "findings",
            "residual_tests"} <= set(t)
    ch = t["channels"]["thrust"]
    assert {"rmse", "fit_percent", "noise_floor", "ratio", "n", "unit"} <= set(ch)
    assert t["window"]["t_end_s"] - t["window"]["t_start_s"] == pytest.approx(2.0)
    assert {e["event"] for e in t["events"]} == {"T_ss", "rise_time"}
    assert {"tare", "t_cmd"} <= set(t["nuisance"])
    assert {p["phase"] for p in t["phases"]} == {"onset", "rise", "steady state"}
    rt = t["residual_tests"]["thrust"]
    assert rt["ljung_box"]["df"] == rt["ljung_box"]["lags"] - 4  # tare, t_cmd, T_ss, tau fitted
    assert "human" not in capsys.readouterr().out  # the human summary goes to stdout when --json is a file
    jsonschema.validate(d, schema())
    typed = {(p.scope, p.key): p.param for p in parameters_of(d)}
    assert typed[("shared", "T_ss")].unit == "N" and typed[("shared", "T_ss")].value == d["parameters"]["T_ss"]["value"]
    assert typed[(t["name"], "t_cmd")].unit == "s"
    assert {(e["name"], e["unit"]) for e in errors_of(d) if e["channel"] == "thrust"} == {("rmse", "N"),
                                                                                         ("fit_percent", "%")}


def test_effect_before_and_after(thrust_dir, tmp_path, capsys) -> None:
    out = tmp_path / "e.json"
    code = main(["compare", str(thrust_dir), "--model", "thrust", "--fit", "T_ss,tau", "--effect", "dead_time",
                 "--json", str(out), "--plot", str(tmp_path / "figs")])
    assert code == 0
    d = json.loads(out.read_text())
    text = capsys.readouterr().out
    assert "before: rmse" in text and "figure:" in text
    assert d["effects"] == ["dead_time"] and d["before"] is not None
    after = d["trials"][0]["channels"]["thrust"]["rmse"]
    before = d["before"]["trials"][0]["channels"]["thrust"]["rmse"]
    assert after < before
    assert sorted(p.name for p in (tmp_path / "figs").iterdir())[:2] == ["stand_01_overlay.png", "stand_01_residuals.png"]


def test_json_to_stdout_and_errors(thrust_dir, capsys) -> None:
    assert main(["compare", str(thrust_dir), "--model", "thrust", "--json", "-"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == "thrust"
    assert main(["compare", str(thrust_dir), "--model", "thrust", "--fit", "nope"]) == 2
    assert "not a parameter" in capsys.readouterr().err
    assert main(["compare", str(thrust_dir), "--model", "impact"]) == 2
    assert "no impact trials" in capsys.readouterr().err


def test_effect_from_a_users_file(thrust_dir, tmp_path) -> None:
    """``--effect my_effect.py:Class``: a user's effect, not installed, is added and fitted."""
    eff = tmp_path / "my_effect.py"
    eff.write_text(
        "from suwave_analysis.models.effects.base import Effect\n"
        "from suwave_analysis.models.params import Parameter\n\n"
        "class Latency(Effect):\n"
        "    '''A user's onset latency.'''\n"
        "    name = 'latency'\n"
        "    kinds = ('thrust',)\n"
        "    equation = 't0 -> t0 + d'\n"
        "    PARAMS = (Parameter('d', 0.0, 's', -0.2, 0.5, doc='extra latency'),)\n\n"
        "    def adjust(self, values):\n"
        "        values['t0'] = values['t0'] + values['latency.d']\n"
        "        return values\n", encoding="utf-8")
    out = tmp_path / "u.json"
    assert main(["compare", str(thrust_dir), "--model", "thrust", "--effect", f"{eff}:Latency", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["effects"] == ["latency"]
    assert d["parameters"]["latency.d"]["value"] == pytest.approx(0.03, abs=0.002)  # the hidden dead time
    assert d["fit_summary"]["weighted_rmse"] < d["before"]["fit_summary"]["weighted_rmse"]
