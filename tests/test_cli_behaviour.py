"""One behaviour for the whole CLI (issue 14): one-line errors reported once, units checked for dimension,
no empty table, labelled time bases, only the requested parameters freed, one BIC convention, sweep and
history tables, no ``nan`` where a value exists, a heartbeat, a light start-up, the numba cache outside the
package."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from suwave_analysis import progress
from suwave_analysis.cli import main

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sample_logs"


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------------------------------------- units
@pytest.mark.parametrize("item, name, given, expected", [
    ("qC=0.05m", "qC", "'m'", "'rad'"),
    ("L_WS=20deg", "L_WS", "'deg'", "'m'"),
    ("T_ss=8.5kg", "T_ss", "'kg'", "'N'"),
    ("qC=5parsecs", "qC", "'parsecs'", "'rad'"),
])
def test_set_with_a_wrong_dimension_is_one_line_exit_2(item, name, given, expected, capsys):
    code, out, err = _run(["simulate", "takeoff", "--set", item], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert lines[0].startswith("error: ") and f"'{name}'" in lines[0] and given in lines[0] and expected in lines[0]
    assert len(lines[0]) < 160  # no list of every known unit


def test_set_with_the_right_dimension_converts(capsys):
    from suwave_analysis.cli._common import parse_set
    from suwave_analysis.models.takeoff import TakeoffModel

    p = TakeoffModel().params().copy().update_values(parse_set(("qC=-5.12deg", "L_WS=340mm")))
    assert p["qC"].value == pytest.approx(np.radians(-5.12)) and p["L_WS"].value == pytest.approx(0.34)


def test_units_reading_and_errors():
    from suwave_analysis.units import UnitError, read_quantity

    assert read_quantity("584g").to("kg", "m") == pytest.approx(0.584)  # a gram where a mass is expected
    assert read_quantity("1g").to("m/s^2", "g") == pytest.approx(9.80665)  # the table's g elsewhere
    assert read_quantity("60rpm").to("rad/s", "w") == pytest.approx(2 * np.pi)
    assert read_quantity("10Hz").to("1/s", "f") == 10.0 and read_quantity("5%").to("1", "C") == pytest.approx(0.05)
    assert read_quantity("8.5").to("N", "T_ss") == 8.5  # a bare number is SI
    with pytest.raises(UnitError, match=r"'C'.*'deg' \(an angle\).*'1' \(dimensionless\)"):
        read_quantity("1deg").to("1", "C")
    with pytest.raises(UnitError, match="unknown unit 'zz'"):
        read_quantity("3 zz")
    import pickle

    q = pickle.loads(pickle.dumps(read_quantity("20deg")))
    assert q.unit == "deg" and float(q) == pytest.approx(np.radians(20))


def test_a_sidecar_value_with_a_wrong_dimension_fails_that_trial(tmp_path, capsys):
    d = tmp_path / "thrust"
    d.mkdir()
    (d / "stand_01.csv").write_bytes((SAMPLE / "thrust" / "stand_01.csv").read_bytes())
    side = (SAMPLE / "thrust" / "stand_01.toml").read_text() + '\n[vehicle]\nT_ss = "8.5 kg"\n'
    (d / "stand_01.toml").write_text(side)
    code, out, err = _run(["compare", str(tmp_path), "--model", "thrust"], capsys)
    assert code == 2 and "parameter 'T_ss': found the unit 'kg' (a mass); expected 'N' (a force)" in err
    assert err.count("'kg'") == 1


@pytest.mark.parametrize("command", ["compare", "diagnose"])
def test_set_vehicle_with_a_wrong_dimension_is_one_error_not_one_per_file(command, capsys):
    code, out, err = _run([command, str(SAMPLE / "thrust"), "--model", "thrust", "--set", "vehicle.T_ss=8.5kg"],
                          capsys)
    assert code == 2 and err.strip().splitlines() == [
        "error: parameter 'T_ss': found the unit 'kg' (a mass); expected 'N' (a force)"]


def test_option_quantities_are_checked_for_dimension(capsys):
    code, out, err = _run(["simulate", "impact", "--velocity", "3kg"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "'--velocity'" in err and "'m/s'" in err


# ------------------------------------------------------------------------------------ one-line errors
@pytest.mark.parametrize("argv", [["ingest"], ["fit", "thrust"], ["fit", "impact"], ["compare", "--model", "thrust"],
                                  ["diagnose", "--model", "thrust"], ["validate"]])
def test_a_missing_path_is_one_line_without_a_usage_block(argv, capsys):
    code, out, err = _run([*argv, "/no/such/path"], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and "/no/such/path" in lines[0], err
    assert "Usage:" not in err + out and "Try " not in err


def test_a_usage_error_is_one_line(capsys):
    code, out, err = _run(["fit", "thrust"], capsys)
    assert code == 2 and err.strip().splitlines() == ["error: Missing argument 'PATHS...'. (see 'suwave fit thrust "
                                                      "--help')"]


@pytest.fixture
def folder_with_a_bad_file(tmp_path: Path) -> Path:
    d = tmp_path / "impact"
    d.mkdir()
    (d / "bad.csv").write_text("hello,world\n1,2\n")
    for ext in (".csv", ".toml"):
        (d / f"drop_01{ext}").write_bytes((SAMPLE / "impact" / f"drop_01{ext}").read_bytes())
    return tmp_path


def test_fit_reports_a_bad_file_once_without_doubling_its_path(folder_with_a_bad_file, capsys):
    code, out, err = _run(["fit", "impact", str(folder_with_a_bad_file)], capsys)
    bad = str(folder_with_a_bad_file / "impact" / "bad.csv")
    assert code == 1 and (out + err).count(bad) == 1, out + err
    assert "drop_01" in out


def test_diagnose_lists_a_bad_file_once_and_diagnoses_the_others(folder_with_a_bad_file, capsys):
    code, out, err = _run(["diagnose", str(folder_with_a_bad_file), "--model", "impact"], capsys)
    bad = str(folder_with_a_bad_file / "impact" / "bad.csv")
    assert code == 1 and (out + err).count(bad) == 1 and "not diagnosed: " in err and "verdict:" in out


def test_fit_impact_on_an_empty_folder_prints_no_table(tmp_path, capsys):
    code, out, err = _run(["fit", "impact", str(tmp_path)], capsys)
    assert code == 2 and out == "" and err.strip().splitlines() == [
        "error: no drop could be fitted: no data files found in the given paths"]


# -------------------------------------------------------------------------------- printed results
def test_compare_labels_the_time_base_of_windows_findings_and_events(capsys):
    from suwave_analysis.cli.compare import _print

    trial = {"name": "takeoff_01", "window": {"t_start_s": 0.375, "t_end_s": 0.968}, "weighted_rmse": 4.5,
             "nuisance": {}, "channels": {}, "model_values": {}, "model": "TakeoffModel()",
             "events": [{"event": "latch_time", "measured": 0.393, "predicted": 0.392, "error": -3e-4, "unit": "s"},
                        {"event": "latch_angle", "measured": 49.8, "predicted": 50.1, "error": 0.3, "unit": "deg"}],
             "findings": [{"significant": True, "ratio": 21.8, "phase": "post-latch", "t_start_s": 0.818,
                           "t_end_s": 0.968, "channel": "W3.x", "rmse": 0.011, "unit": "m"}]}
    d = {"model": "TakeoffModel()", "fit": [], "fit_summary": {"weighted_rmse": 4.0}, "parameters": {},
         "trials": [trial], "before": None}
    _print(type("R", (), {"to_dict": lambda self: d})())
    out = capsys.readouterr().out
    assert "window 0.3750..0.9680 s (file clock)" in out and "0.8180..0.9680 s (file clock)" in out
    assert "latch_time (s, after the command t_cmd)" in out and "latch_angle:" in out


def test_diagnose_prints_one_bic_convention(capsys):
    from suwave_analysis.cli.diagnose import _print

    d = {"model": "takeoff", "trials": ["a"], "noise_rms": 5e-4, "unit": "m",
         "baseline": {"rmse": 2e-3, "rms_over_noise": 4.0, "bic": 7077.66, "n": 7638, "n_eff": 2534.0},
         "candidates": [{"effect": "wing_aero", "significant": True, "refitted": True, "rmse": 5e-4,
                         "delta_bic": -19020.0, "delta_aicc": -19041.0, "n_eff": 6912.0,
                         "params": {"wing_aero.A_W": {"value": 0.12, "stderr": 2e-4}}}],
         "discovered": [],
         "ladder": [{"model": "base", "rmse": 2e-3, "bic": 19152.7, "delta_bic": 0.0, "n_eff": 6912.0},
                    {"model": "base + wing_aero", "rmse": 5e-4, "bic": 132.6, "delta_bic": -19020.0, "n_eff": 6912.0}],
         "verdict": {"missing_effect": "wing_aero", "confidence": 1.0, "explanation": "..."}}
    _print(d)
    out = capsys.readouterr().out
    assert "7077" not in out and "19152" not in out  # no absolute BIC with one n_eff next to one with another
    assert "dBIC against the baseline, with the candidate's n_eff" in out and "n_eff  6912" in out
    assert "every rung with n_eff 6912" in out and "richer model's residual" in out


def test_sweep_takeoff_prints_the_outcome_per_point(capsys):
    code, out, err = _run(["sweep", "takeoff", "--from", "-12deg", "--to", "0deg", "--points", "3"], capsys)
    rows = [line.split() for line in out.splitlines() if line.strip() and line.split()[0].lstrip("-").isdigit()]
    assert code == 0 and [r[0] for r in rows] == ["-12", "-6", "0"]
    assert [r[1] for r in rows] == ["dive", "success", "flip"]
    assert "acceptable range" in out


def test_history_has_no_duplicate_rows(tmp_path, capsys):
    from suwave_analysis.report import catalogue

    base = dict(kind="takeoff", step="diagnose", scope="pooled", campaign="c", trial="", file="", param="wing_aero.A_W",
                quantity="parameter", value=0.1202, stderr=2.2e-4, ci95_lo=None, ci95_hi=None)
    rows = pd.DataFrame([dict(base, path="candidates.[wing_aero].params.wing_aero.A_W"),
                         dict(base, path="ladder.[base + wing_aero].params.wing_aero.A_W")])
    cat = tmp_path / "catalogue.parquet"
    catalogue.append(cat, rows, run_id="r1", pipeline="p", date=datetime(2026, 6, 1, tzinfo=timezone.utc),
                     pipeline_sha256="ab" * 32, package_version="0.1.0")
    code, out, err = _run(["history", "wing_aero.A_W", "--catalogue", str(cat), "--json", "-"], capsys)
    assert code == 0 and len(json.loads(out)["values"]) == 1


def test_fit_impact_prints_no_nan_for_a_drop_without_point_c_values(capsys):
    code, out, err = _run(["fit", "impact", str(SAMPLE / "impact" / "drop_01.csv")], capsys)
    assert code == 0 and "nan" not in out.lower()
    row = next(line for line in out.splitlines() if line.startswith("drop_01"))
    assert row.split()[-1] == "-" and "not defined for that drop" in out


def test_compare_frees_only_the_requested_effect_parameters(capsys):
    from suwave_analysis.compare import compare
    from suwave_analysis.models.effects import Effect
    from suwave_analysis.models.params import Parameter

    class Offset(Effect):
        """Test-only: a constant thrust offset and a slope."""

        name = "offset_test"
        kinds = ("thrust",)
        PARAMS = (Parameter("a", 0.0, "N", -1.0, 1.0, doc="offset"),
                  Parameter("b", 0.0, "N/s", -1.0, 1.0, doc="slope"))

        def forces(self, state, p):
            return p["a"] + p["b"] * state.t

    rep = compare([SAMPLE / "thrust" / "stand_01.csv"], model="thrust", effects=[Offset], fit=["offset_test.a"])
    d = rep.to_dict()
    assert d["fit"] == ["offset_test.a"] and set(d["parameters"]) == {"offset_test.a"}


# ----------------------------------------------------------------------- heartbeat, start-up, cache
def test_the_heartbeat_names_the_running_step(monkeypatch):
    monkeypatch.setenv("SUWAVE_PROGRESS", "1")  # tests/conftest.py turns it off for the other tests
    buf = io.StringIO()
    with progress.Heartbeat("suwave compare", first=0.02, every=0.02, stream=buf):
        with progress.step("fitting the base model"):
            deadline = time.monotonic() + 5.0
            while "fitting the base model" not in buf.getvalue() and time.monotonic() < deadline:
                time.sleep(0.01)
    assert buf.getvalue().splitlines()[0].startswith("suwave compare: ")
    assert "s, fitting the base model" in buf.getvalue()
    assert progress.current() is None


def test_a_short_command_prints_no_heartbeat(monkeypatch):
    monkeypatch.setenv("SUWAVE_PROGRESS", "1")
    buf = io.StringIO()
    with progress.Heartbeat("suwave ingest", first=60.0, stream=buf):
        pass
    assert buf.getvalue() == ""


def _python(code: str, **env: str) -> str:
    full = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "SUWAVE_CACHE_DIR")}
    full.update(env, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=full, capture_output=True, text=True,
                          check=True, timeout=120).stdout.strip()


def test_a_plain_ingest_imports_no_heavy_library():
    code = ("import sys; from suwave_analysis.cli import main; "
            f"main(['ingest', {str(SAMPLE / 'impact' / 'drop_01.csv')!r}]); "
            "print(sorted(m for m in ('pandas', 'scipy', 'numba', 'pyarrow', 'matplotlib', 'pint', 'rich', "
            "'importlib.metadata') if m in sys.modules))")
    assert _python(code).splitlines()[-1] == "['importlib.metadata']"  # entry points of third-party ingesters


def test_numba_cache_goes_to_the_user_cache_dir_never_the_package(tmp_path):
    code = "import numba, suwave_analysis.models._kernels; print(numba.config.CACHE_DIR)"
    assert _python(code, SUWAVE_CACHE_DIR=str(tmp_path)) == str(tmp_path / "numba")
    assert _python(code, NUMBA_CACHE_DIR=str(tmp_path / "mine")) == str(tmp_path / "mine")
    default = Path(_python(code, XDG_CACHE_HOME=str(tmp_path / "xdg")))
    assert default == tmp_path / "xdg" / "suwave-analysis" / "numba"
    assert ROOT not in default.parents


def test_validate_names_a_bad_file_once(folder_with_a_bad_file, capsys):
    code, out, err = _run(["validate", str(folder_with_a_bad_file / "impact" / "bad.csv")], capsys)
    bad = str(folder_with_a_bad_file / "impact" / "bad.csv")
    assert code == 1 and (out + err).count(bad) == 1 and "byte 0" in out, out + err
