"""``suwave fit thrust|impact``: JSON contract, figures, failures and exit codes."""

from __future__ import annotations

import json

import jsonschema
import pytest

from suwave_analysis.cli import main
from suwave_analysis.models.results import parameters_of, schema


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    from suwave_analysis.synth import make_campaign

    root = tmp_path_factory.mktemp("fitcli")
    make_campaign(root / "th", "thrust", 2, seed=1, thrust_format="plain")
    make_campaign(root / "im", "impact", 4, seed=2)
    return root


def test_fit_thrust_json_and_plot(campaigns, capsys) -> None:
    out = campaigns / "thrust.json"
    png = campaigns / "thrust.png"
    rc = main(["fit", "thrust", str(campaigns / "th"), "--json", str(out), "--plot", str(png)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert len(doc["logs"]) == 2 and doc["failures"] == []
    log = doc["logs"][0]
    assert set(log) >= {"file", "T_ss_N", "tau_s", "t0_s", "rms_N"}
    assert set(log["T_ss_N"]) >= {"value", "stderr", "ci95"} and log["T_ss_N"]["unit"] == "N"
    assert abs(log["T_ss_N"]["value"] - 8.5) < 0.005
    assert doc["pooled"]["tau_s"]["ci95"][0] < 0.1 < doc["pooled"]["tau_s"]["ci95"][1] + 1e-3
    jsonschema.validate(doc, schema())  # the typed records: one per value, with its unit
    typed = {(p.scope, p.key): p.param for p in parameters_of(doc)}
    assert typed[("pooled", "tau_s")].unit == "s" and typed[("pooled", "T_ss_N")].unit == "N"
    assert typed[("pooled", "tau_s")].value == doc["pooled"]["tau_s"]["value"]
    assert {sc for sc, _ in typed} == {"stand_01.csv#0", "stand_02.csv#0", "pooled"}
    assert png.stat().st_size > 10_000
    assert "pooled" in capsys.readouterr().out


def test_fit_impact_json_to_stdout(campaigns, capsys) -> None:
    rc = main(["fit", "impact", str(campaigns / "im"), "--json", "-"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"C_B", "C_V", "paper_procedure", "drops", "failures"}
    assert abs(doc["C_B"]["value"] - 0.6) < 0.03 * 0.6 and abs(doc["C_V"]["value"] - 50) < 1.5
    assert set(doc["paper_procedure"]) >= {"C_B", "C_V"}
    assert doc["paper_procedure"]["units"] == {"C_B": "1", "C_V": "kg/m^3"}
    assert len(doc["drops"]) == 4
    assert (doc["C_B"]["unit"], doc["C_V"]["unit"]) == ("1", "kg/m^3")
    assert doc["C_V"]["lower"] == 0.0 and doc["C_V"]["upper"] == 1e4  # the impact model's bounds
    jsonschema.validate(doc, schema())
    typed = {(p.scope, p.key): p.param for p in parameters_of(doc)}
    assert typed[("campaign", "C_V")].value == doc["C_V"]["value"]
    assert typed[("campaign (paper procedure)", "C_V")].value == doc["paper_procedure"]["C_V"]


def test_failures_listed_and_all_failed_is_exit_2(tmp_path, capsys) -> None:
    bad = tmp_path / "thrust" / "flat.csv"
    bad.parent.mkdir()
    bad.write_text("t_s,command,thrust_N\n" + "".join(f"{i / 1000:.3f},0,0.0\n" for i in range(2000)))
    rc = main(["fit", "thrust", str(bad), "--json", str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "no throttle step" in err and "error:" in err
    doc = json.loads((tmp_path / "o.json").read_text())
    assert doc["logs"] == [] and doc["failures"][0]["file"].endswith("flat.csv")


def test_help_lists_options() -> None:
    from click.testing import CliRunner

    from suwave_analysis.cli.fit import command

    r = CliRunner().invoke(command, ["thrust", "--help"])
    assert r.exit_code == 0 and "--filter-order" in r.output and "--cutoff" in r.output and "--plot" in r.output
    r = CliRunner().invoke(command, ["impact", "--help"])
    assert r.exit_code == 0 and "--nose" in r.output and "--mass" in r.output


def test_partial_failure_is_exit_1_and_listed(campaigns, tmp_path, capsys) -> None:
    bad = tmp_path / "thrust" / "flat.csv"
    bad.parent.mkdir()
    bad.write_text("t_s,command,thrust_N\n" + "".join(f"{i / 1000:.3f},0,0.0\n" for i in range(2000)))
    out = tmp_path / "o.json"
    rc = main(["fit", "thrust", str(campaigns / "th"), str(bad), "--json", str(out), "--no-pooled"])
    err = capsys.readouterr().err
    assert rc == 1
    assert sum("not fitted:" in line for line in err.splitlines()) == 1 and "flat.csv" in err
    doc = json.loads(out.read_text())
    assert len(doc["logs"]) == 2 and [f["file"][-8:] for f in doc["failures"]] == ["flat.csv"]


def test_nothing_of_the_kind_says_why(campaigns, capsys) -> None:
    rc = main(["fit", "impact", str(campaigns / "th")])
    err = capsys.readouterr().err
    assert rc == 2 and "none of the 2 trials is an impact trial (found 2 thrust)" in err
    assert "see the messages above" not in err


def test_library_warnings_are_one_line_each(tmp_path, capsys) -> None:
    """A 20 Hz log with the 8 Hz default cutoff (0.4 fs) warns: one 'warning: ...' line, no source lines."""
    import numpy as np

    f = tmp_path / "thrust" / "slow.csv"
    f.parent.mkdir()
    t = np.arange(0, 6, 0.05)
    thrust = np.where(t > 2.05, 8.5 * (1 - np.exp(-(t - 2.05) / 0.3)), 0.0)
    f.write_text("t_s,command,thrust_N\n" + "".join(f"{a:.3f},{int(a >= 2.0)},{b:.4f}\n" for a, b in zip(t, thrust)))
    main(["fit", "thrust", str(f)])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "cutoff" in ln and "fs" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: cutoff 8")
    assert "SuwaveWarning" not in err and ".py:" not in err


@pytest.mark.parametrize("sub", ["thrust", "impact"])
def test_unsupported_plot_suffix_is_a_usage_error(campaigns, tmp_path, capsys, sub) -> None:
    rc = main(["fit", sub, str(campaigns / ("th" if sub == "thrust" else "im")), "--plot", str(tmp_path / "x.txt")])
    err = capsys.readouterr().err
    assert rc == 2 and "--plot" in err and "Traceback" not in err and not (tmp_path / "x.txt").exists()
