"""``suwave simulate righting`` / ``suwave sweep righting``: the issue's done-when commands and outputs."""

import json

import pandas as pd
import pytest

from suwave_analysis.cli import main


def _json(capsys, argv):
    rc = main(argv + ["--json", "-"])
    out = capsys.readouterr().out
    assert rc == 0, out
    return json.loads(out)


def test_simulate_righting_json(capsys):
    d = _json(capsys, ["simulate", "righting"])
    assert list(d)[:7] == ["outcome", "t_vertical_s", "t_righted_s", "t_settled_s", "latch_face", "latch_time_s",
                           "initial_state"]
    assert d["outcome"] == "righted"
    assert d["t_vertical_s"] == pytest.approx(0.4909, abs=1e-3) and d["t_righted_s"] == pytest.approx(0.7839, abs=1e-3)
    assert d["latch_face"] == "lower" and d["latch_time_s"] == pytest.approx(1.1371, abs=5e-5)
    s = d["initial_state"]
    assert (round(s["y_m"], 7), round(s["qW_deg"], 4), round(s["qB_deg"], 4)) == (0.0053524, 180.0118, 288.6762)
    assert "trajectory" not in d and d["method"] == "fast"


def test_simulate_righting_options(capsys, tmp_path):
    d = _json(capsys, ["simulate", "righting", "--set", "t_c=0.26", "--start", "hanging", "--with-trajectory"])
    assert d["outcome"] == "not_righted" and d["t_righted_s"] is None and d["params"]["t_c"] == 0.26
    tr = d["trajectory"]
    assert len(tr["t_s"]) == 4001 and tr["qW_deg"][50] == pytest.approx(180.0118, abs=1e-4)
    d = _json(capsys, ["simulate", "righting", "--start", "latched"])
    assert d["outcome"] == "not_righted" and d["initial_state"]["qB_deg"] == 0.0
    d = _json(capsys, ["simulate", "righting", "--effect", "wing_skin_friction", "--set", "T_ss=9N"])
    assert d["outcome"] == "righted" and d["effects"] == ["wing_skin_friction"]
    csv, png = tmp_path / "r.csv", tmp_path / "r.png"
    assert main(["simulate", "righting", "--trajectory", str(csv), "--plot", str(png), "--t-end", "1.5"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("outcome ") and "vertical at 0.4909" in out
    df = pd.read_csv(csv, index_col=0)
    assert len(df) == 1501 and {"qW_rad", "F_Bw_N", "l_wet_m", "W1.x"} <= set(df.columns)
    assert png.stat().st_size > 10_000


def test_simulate_righting_errors(capsys):
    assert main(["simulate", "righting", "--start", "sideways"]) == 2
    assert main(["simulate", "righting", "--set", "t_c=-1"]) == 2
    assert "t_c" in capsys.readouterr().err


def test_sweep_righting_qC_done_when(capsys):
    d = _json(capsys, ["sweep", "righting", "--param", "qC", "--from", "-20deg", "--to", "10deg"])
    lo, hi = d["acceptable_range"]
    assert d["acceptable_range_unit"] == "deg" and abs(lo + 13.79) <= 0.02 and abs(hi - 5.32) <= 0.02
    assert len(d["points"]) == 31 and d["points"][0]["outcome"] == "not_righted"
    assert d["points"][15]["value"] == pytest.approx(-5.0) and d["points"][15]["outcome"] == "righted"


@pytest.mark.parametrize("argv,edges,unit", [
    (["--param", "t_c", "--from", "0.2", "--to", "0.44", "--points", "13"], (0.2705, 0.3742), "s"),
    (["--param", "T_ss", "--from", "7N", "--to", "10.5N", "--points", "8"], (7.751, 9.829), "N"),
])
def test_sweep_righting_tc_and_Tss_ranges(capsys, argv, edges, unit):
    d = _json(capsys, ["sweep", "righting"] + argv)
    assert d["acceptable_range_unit"] == unit
    decimals = len(str(edges[0]).split(".")[1])
    assert [round(v, decimals) for v in d["acceptable_range"]] == list(edges)


def test_sweep_righting_console_and_errors(capsys, tmp_path):
    png = tmp_path / "s.png"
    assert main(["sweep", "righting", "--param", "qC", "--from", "-15deg", "--to", "-12deg", "--points", "4",
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "acceptable range (righted) of qC: [-13.79" in out and png.stat().st_size > 5_000
    assert main(["sweep", "righting", "--param", "qC", "--from", "10deg", "--to", "-20deg"]) == 2
    assert main(["sweep", "righting", "--param", "nope"]) == 2
