"""`suwave validate`: good data passes; each injected defect is found with its check, file, place and exit 1."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from vdata import write_drop, write_stand

from suwave_analysis.cli import main
from suwave_analysis.validate import load_rules, validate
from suwave_analysis.validate.output import JUNIT_XSD, github_annotations


def _failed(report, check):
    return [f for f in report.findings if f.check == check and f.status == "fail"]


def test_clean_campaign_passes(campaign: Path, capsys) -> None:
    report = validate([campaign])
    assert report.exit_code == 0, report.text()
    assert len(report.files) == 4
    names = {f.check for f in report.findings if f.status == "pass"}
    assert {"ingest", "time_monotonic", "sampling_rate", "gaps", "range", "schema", "duplicate"} <= names
    assert main(["validate", str(campaign)]) == 0
    assert "0 failed" in capsys.readouterr().out


def test_wrong_sampling_rate(tmp_path: Path) -> None:
    f = write_drop(tmp_path / "impact" / "slow.csv", rate=500.0, declared_hz=512.0)  # declares 512, runs at 500
    report = validate([f])
    (bad,) = _failed(report, "sampling_rate")
    assert bad.value == pytest.approx(500.0) and bad.limit == 512.0 and bad.unit == "Hz"
    assert "declared by comment sample_rate_hz" in bad.message
    assert bad.file == str(f) and report.exit_code == 1


def test_rate_the_file_declares_is_the_nominal(tmp_path: Path) -> None:
    """A 4 kHz logger that says so passes; with no declaration, the 512 Hz default only warns, saying so."""
    ok = validate([write_drop(tmp_path / "impact" / "fast.csv", rate=4000.0, n=8000)])
    assert not _failed(ok, "sampling_rate") and ok.exit_code == 0, ok.text()
    (rate,) = [f for f in ok.findings if f.check == "sampling_rate" and f.limit is not None and f.unit == "Hz"]
    assert rate.limit == 4000.0 and rate.status == "pass"
    bare = validate([write_drop(tmp_path / "impact" / "bare.csv", rate=4000.0, n=8000, declared_hz=None)])
    (warn,) = [f for f in bare.findings if f.check == "sampling_rate" and f.status == "warn"]
    assert warn.limit == 512.0 and "declares no rate" in warn.message and "default" in warn.message
    assert bare.exit_code == 0, bare.text()
    side = write_drop(tmp_path / "impact" / "side.csv", rate=4000.0, n=8000, declared_hz=None,
                      sidecar="impact_velocity_mps = 6.0\nsample_rate_hz = 512.0\n")
    (bad,) = _failed(validate([side]), "sampling_rate")  # the sidecar is a declaration: a mismatch fails
    assert bad.limit == 512.0 and "sidecar" in bad.message


def test_jitter(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    t = np.cumsum(np.full(1024, 1 / 512) * (1 + rng.uniform(-0.4, 0.4, 1024)))
    report = validate([write_drop(tmp_path / "impact" / "jittery.csv", times=t)])
    assert any("jitter" in f.message for f in _failed(report, "sampling_rate"))


def test_time_reversal_points_at_its_line(tmp_path: Path) -> None:
    t = np.arange(1024) / 512
    t[600], t[601] = t[601], t[600]
    f = write_drop(tmp_path / "impact" / "swapped.csv", times=t)
    report = validate([f])
    bad = _failed(report, "time_monotonic")
    assert bad and report.exit_code == 1
    assert not _failed(report, "ingest")  # reported once, under the check that names the problem
    # data row 602 (1-based) is on line 2 comment/header lines + 602
    lines = [b.line for b in bad if b.line]
    assert lines and lines[0] in (603, 604), bad


def test_clipping_at_the_accelerometer_range(tmp_path: Path) -> None:
    f = write_drop(tmp_path / "impact" / "clipped.csv", clip_g=4.0,
                   sidecar='impact_velocity_mps = 6.0\naccel_range_g = 4.0\n')
    report = validate([f])
    (bad,) = [b for b in _failed(report, "clipping") if b.channel == "accel/a_x"]
    assert bad.line is not None and 400 < bad.line < 520  # the braking pulse, 0.8-0.95 s at 512 Hz
    assert not [b for b in _failed(report, "clipping") if b.channel != "accel/a_x"]


def test_dropout(tmp_path: Path) -> None:
    keep = np.r_[0:500, 540:1024]
    t = (np.arange(1024) / 512)[keep]
    report = validate([write_drop(tmp_path / "impact" / "dropout.csv", times=t, n=keep.size)])
    (bad,) = _failed(report, "gaps")
    assert "dropout" in bad.message and bad.location.startswith("t = 0.97")


def test_thrust_beyond_the_stand_capacity(tmp_path: Path) -> None:
    f = write_stand(tmp_path / "thrust" / "big.csv", T_ss=60.0)
    report = validate([f])
    (bad,) = _failed(report, "range")
    assert bad.value > 50 and bad.limit == 50.0 and bad.unit == "N"


def test_missing_impact_velocity(tmp_path: Path) -> None:
    t = np.arange(1024) / 512 + 0.75  # the record starts at entry: no free-fall segment to measure from
    f = write_drop(tmp_path / "impact" / "novel.csv", times=t, entry_s=0.75, sidecar=None)
    (bad,) = _failed(validate([f]), "sidecar")
    assert "impact velocity" in bad.message


def test_bad_sidecar_key(tmp_path: Path) -> None:
    f = write_drop(tmp_path / "impact" / "typo.csv", sidecar="impact_velocity_mps = 6.0\nimpact_velocty = 3\n")
    report = validate([f])
    (bad,) = _failed(report, "sidecar")
    assert "impact_velocty" in bad.message and str(f.with_suffix(".toml").name) in bad.message
    assert not _failed(report, "ingest")  # the data itself was read and checked
    assert any(x.check == "sampling_rate" and x.status == "pass" for x in report.findings)


def test_duplicate_trials(campaign: Path) -> None:
    shutil.copy(campaign / "impact" / "drop1.csv", campaign / "impact" / "drop1_copy.csv")
    shutil.copy(campaign / "impact" / "drop1.toml", campaign / "impact" / "drop1_copy.toml")
    (bad,) = _failed(validate([campaign]), "duplicate")
    assert bad.file.endswith("drop1_copy.csv") and "drop1.csv" in bad.message


def test_garbage_file_fails_ingest(tmp_path: Path) -> None:
    f = tmp_path / "impact" / "garbage.csv"
    f.parent.mkdir()
    f.write_bytes(bytes(range(256)) * 8)
    report = validate([f])
    assert _failed(report, "ingest") and report.exit_code == 1


def test_nan_cells_fail_gaps(tmp_path: Path) -> None:
    f = write_drop(tmp_path / "impact" / "holes.csv")
    lines = f.read_text().splitlines()
    for i in range(300, 400):
        cells = lines[i].split(",")
        cells[1] = ""
        lines[i] = ",".join(cells)
    f.write_text("\n".join(lines) + "\n")
    report = validate([f])
    assert _failed(report, "gaps") or _failed(report, "ingest"), report.text(verbose=True)


def test_real_thrust_stand_files_are_read(real_logs: Path, tmp_path: Path) -> None:
    src = real_logs / "thrust_stand" / "rcb1580_StepsTest20230615_2023-06-15_174003.csv"
    dst = tmp_path / "thrust" / src.name
    dst.parent.mkdir()
    shutil.copy(src, dst)
    report = validate([dst])
    assert not _failed(report, "ingest")
    assert {f.check for f in report.findings if f.status == "pass"} >= {"range", "schema"}
    # this real export repeats its first time stamp (t = 0 on lines 2 and 3): found, with the line
    (dup,) = _failed(report, "time_monotonic")
    assert dup.line == 3 and "repeated" in dup.message
    # inject: a load cell reading beyond the stand's capacity in the copy
    text = dst.read_bytes().decode("utf-8-sig").splitlines()
    header = text[0].split(",")
    col = next(i for i, h in enumerate(header) if h.startswith("Thrust"))
    cells = text[500].split(",")
    cells[col] = "90000"  # gf: 883 N
    text[500] = ",".join(cells)
    dst.write_text("\n".join(text) + "\n", encoding="utf-8")
    (bad,) = _failed(validate([dst]), "range")
    assert bad.value > 800 and bad.line == 501


def test_real_picoquake_gyro_clipping(real_logs: Path, tmp_path: Path) -> None:
    src = real_logs / "accel_imu" / "picoquake_car_vibration_2000Hz.csv"
    report = validate([src])
    assert any(b.channel and "g_" in b.channel for b in _failed(report, "clipping")), report.text()


def test_malformed_rules_exit_2(campaign: Path, tmp_path: Path, capsys) -> None:
    rules = tmp_path / "rules.toml"
    for text, needle in [("[sampling_rate]\nnominal_hz = 'fast'\n", "nominal_hz"),
                         ("[samplng_rate]\nnominal_hz = 500\n", "samplng_rate"),
                         ("[impact.gaps]\nmax_gap = 1\n", "max_gap"),
                         ("[gaps\n", "TOML")]:
        rules.write_text(text)
        assert main(["validate", str(campaign), "--rules", str(rules)]) == 2
        err = capsys.readouterr().err
        assert needle in err and str(rules) in err and "Traceback" not in err


def test_rules_override_a_threshold(tmp_path: Path) -> None:
    f = write_drop(tmp_path / "impact" / "slow.csv", rate=500.0, declared_hz=None)
    rules = tmp_path / "rules.toml"
    rules.write_text("[impact.sampling_rate]\nnominal_hz = 500\n")
    assert not [x for x in validate([f], rules=load_rules(rules)).findings
                if x.check == "sampling_rate" and x.status != "pass"]
    rules.write_text("[sampling_rate]\nseverity = 'warn'\n")
    rep = validate([write_drop(tmp_path / "impact" / "slow2.csv", rate=500.0, declared_hz=512.0)], rules=rules)
    assert rep.exit_code == 0 and any(f.status == "warn" for f in rep.findings)


def test_missing_path_is_a_usage_error(tmp_path: Path) -> None:
    assert main(["validate", str(tmp_path / "nope")]) == 2


def test_junit_validates_against_the_schema(campaign: Path, tmp_path: Path) -> None:
    import xmlschema

    write_drop(campaign / "impact" / "slow.csv", rate=500.0, declared_hz=512.0)
    out = tmp_path / "junit.xml"
    assert main(["validate", str(campaign), "--junit", str(out)]) == 1
    xmlschema.XMLSchema(str(JUNIT_XSD)).validate(str(out))
    text = out.read_text()
    assert 'name="sampling_rate@2"' in text and "<failure" in text and 'name="limit" value="512"' in text
    # and the schema is not a rubber stamp
    bad = tmp_path / "bad.xml"
    bad.write_text('<testsuites><testsuite name="x"><testcase name="a"/></testsuite></testsuites>')
    with pytest.raises(xmlschema.XMLSchemaValidationError):
        xmlschema.XMLSchema(str(JUNIT_XSD)).validate(str(bad))


def test_github_annotations_and_summary(tmp_path: Path, capsys, monkeypatch) -> None:
    f = write_drop(tmp_path / "impact" / "slow.csv", rate=500.0, declared_hz=512.0)
    summary = tmp_path / "summary.md"
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    assert main(["validate", str(f), "--format", "github"]) == 1
    out = capsys.readouterr().out
    assert f"::error file={f}" in out.replace("%3A", ":") and "title=sampling_rate@2" in out
    assert "| file |" in summary.read_text()


def test_json_format(campaign: Path, capsys) -> None:
    assert main(["validate", str(campaign), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["passed"] and doc["counts"]["fail"] == 0 and len(doc["files"]) == 4


def test_annotation_escaping() -> None:
    from suwave_analysis.validate import Finding, ValidationReport

    rep = ValidationReport([Finding("a,b:c.csv", "x", 1, "fail", "50% bad\nnext")], ["a,b:c.csv"])
    (line,) = github_annotations(rep)
    assert line.startswith("::error file=a%2Cb%3Ac.csv,") and line.endswith("::50%25 bad%0Anext")


def test_baseline_gate_catches_a_degraded_motor(tmp_path: Path, capsys) -> None:
    good = tmp_path / "good"
    write_stand(good / "thrust" / "motor_a.csv", seed=11, T_ss=8.5)
    baseline = tmp_path / "baseline.json"
    assert main(["fit", "thrust", str(good), "--json", str(baseline)]) == 0
    capsys.readouterr()
    # the same motor again: passes the gate
    again = tmp_path / "again"
    write_stand(again / "thrust" / "motor_a.csv", seed=12, T_ss=8.5)
    rep = validate([again], baseline=baseline)
    assert rep.exit_code == 0, rep.text()
    assert any(f.check == "baseline" and f.status == "pass" and f.channel == "T_ss_N" for f in rep.findings)
    # the motor lost 10 % of its thrust: the gate fails with the numbers
    worn = tmp_path / "worn"
    write_stand(worn / "thrust" / "motor_a.csv", seed=13, T_ss=7.65)
    rep = validate([worn], baseline=baseline)
    (bad,) = [f for f in _failed(rep, "baseline") if f.channel == "T_ss_N"]
    assert bad.value == pytest.approx(7.65, abs=0.02) and bad.limit == pytest.approx(8.5, abs=0.02)
    assert rep.exit_code == 1 and "motor_a.csv" in bad.file
    assert main(["validate", str(worn), "--baseline", str(baseline)]) == 1
    # a baseline without fitted parameters is a tool error
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    assert main(["validate", str(worn), "--baseline", str(empty)]) == 2
    # the gate's message carries the unit of the typed record
    assert bad.unit == "N" and bad.message.endswith(" N")
    # a baseline from before the typed records (values found by shape) is refused, naming the version
    doc = json.loads(baseline.read_text())
    old_doc = {k: v for k, v in doc.items() if k not in ("schema_version", "records")}
    (tmp_path / "old.json").write_text(json.dumps(old_doc))
    assert main(["validate", str(worn), "--baseline", str(tmp_path / "old.json")]) == 2
    assert "schema_version" in capsys.readouterr().err


def test_flight_logs_bad_data_fraction(real_logs: Path, tmp_path: Path) -> None:
    sub = validate([real_logs / "tlog" / "ardusub_small.tlog"])  # 4 BAD_DATA frames in 35,916 messages
    (ok,) = [f for f in sub.findings if f.check == "bad_data"]
    assert ok.status == "pass" and 0 < ok.value < 1e-3
    assert sub.exit_code == 0, sub.text()
    tiny = validate([real_logs / "tlog" / "pymavlink_capture.mav2.battery_status.tlog"])
    (bad,) = _failed(tiny, "bad_data")
    assert bad.location == "byte 64"
    # inject: 100 bursts of 64 garbage bytes into a copy of a DataFlash log (~1.3 % of its records)
    src = real_logs / "dataflash_bin" / "ardusub_small.BIN"
    dst = tmp_path / src.name
    data = bytearray(src.read_bytes())
    rng = np.random.default_rng(3)
    for k in range(100):
        off = 20_000 + 2_700 * k
        data[off:off + 64] = rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
    dst.write_bytes(bytes(data))
    rep = validate([dst])
    (bad,) = _failed(rep, "bad_data")
    assert bad.location.startswith("byte ") and bad.value > 0.001


SAMPLE = Path(__file__).resolve().parents[2] / "sample_logs"


def _copy_takeoff(tmp_path: Path) -> Path:
    src = SAMPLE / "takeoff" / "takeoff_01.csv"
    if not src.is_file():
        pytest.skip("sample_logs/ not generated")
    dst = tmp_path / "takeoff" / src.name
    dst.parent.mkdir(parents=True)
    shutil.copy(src, dst)
    shutil.copy(src.with_suffix(".toml"), dst.with_suffix(".toml"))
    return dst


def test_takeoff_marker_checks(tmp_path: Path) -> None:
    f = _copy_takeoff(tmp_path)
    assert validate([f]).exit_code == 0
    lines = f.read_text().split("\r\n") if "\r\n" in f.read_text() else f.read_text().split("\n")
    # tracking loss: W1 flickers in the still frames before the command (data rows 10..39)
    for i in range(5 + 10, 5 + 40, 2):
        cells = lines[i].split(",")
        cells[2:5] = ["", "", ""]
        lines[i] = ",".join(cells)
    # a marker swap: W2 jumps by 2 m for one frame late in the record
    cells = lines[5 + 250].split(",")
    cells[5] = str(float(cells[5]) + 2000.0)
    lines[5 + 250] = ",".join(cells)
    f.write_text(("\r\n" if "\r\n" in f.read_text() else "\n").join(lines))
    rep = validate([f])
    (flicker,) = _failed(rep, "gaps")
    assert "SUWAVE:W1" in flicker.message and flicker.value == pytest.approx(1 - 15 / 76, abs=0.02)  # t_cmd 0.375 s, 200 Hz
    (swap,) = _failed(rep, "range")
    assert "SUWAVE:W2" in swap.message and swap.line in (5 + 250, 5 + 251, 5 + 252)


def test_an_empty_campaign_is_a_usage_error(tmp_path: Path, capsys) -> None:
    empty = tmp_path / "empty"
    (empty / "impact").mkdir(parents=True)
    (empty / "campaign.toml").write_text('notes = "nothing yet"\n')
    assert main(["validate", str(empty)]) == 2
    assert "no data files found" in capsys.readouterr().err


@pytest.mark.slow
def test_missing_effect_gate(tmp_path: Path) -> None:
    """The model gate runs the diagnosis: clean stand logs pass, a sagging battery fails with its name."""
    from suwave_analysis.synth import make_campaign

    rules = tmp_path / "rules.toml"
    rules.write_text("[missing_effect]\nenabled = true\n")
    make_campaign(tmp_path / "clean", "thrust", 2, seed=5, write_t_command=True)
    ok = validate([tmp_path / "clean"], rules=rules)
    gate = [f for f in ok.findings if f.check == "missing_effect"]
    assert gate and all(f.status == "pass" for f in gate), ok.text()
    make_campaign(tmp_path / "sag", "thrust", 2, hidden_effect=("battery_sag", {"k_sag": 0.03}), seed=5,
                  write_t_command=True)
    bad = validate([tmp_path / "sag"], rules=rules)
    gate = _failed(bad, "missing_effect")
    assert len(gate) == 2 and all(f.value == "battery_sag" for f in gate), bad.text()
    assert bad.exit_code == 1
