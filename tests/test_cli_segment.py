"""``--segment SELECTOR``: one shared option on ingest, fit thrust|impact, compare, diagnose and validate (issue 16).

The grammar is that of ``LOG#SELECTOR``; a bad selector is a usage error (exit 2) before any file is read; a
selector that chooses nothing fails instead of silently falling back to the whole log; a path's own
``#SELECTOR`` wins for that path.
"""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from suwave_analysis.cli import cli, main
from suwave_analysis.synth.flight import make_dive_log, make_thrust_log

COMMANDS = (["ingest"], ["fit", "impact"], ["fit", "thrust"], ["compare", "--model", "impact"],
            ["diagnose", "--model", "impact"], ["validate"])


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("segment_cli")
    make_dive_log(d / "dives.bin", "dataflash", 3, seed=5)
    make_thrust_log(d / "stand.tlog", 2, seed=3)
    return {"dives": str(d / "dives.bin"), "stand": str(d / "stand.tlog")}


def _json(args, tmp_path):
    out = tmp_path / "out.json"
    rc = main([*args, "--json", str(out)])
    return rc, json.loads(out.read_text())


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: " ".join(c[:2]))
def test_every_command_documents_the_one_segment_option(cmd):
    res = CliRunner().invoke(cli, [*cmd[:2 if cmd[0] == "fit" else 1], "--help"])
    assert res.exit_code == 0
    assert "--segment SELECTOR" in res.output and "LOG#SELECTOR" in res.output


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: " ".join(c[:2]))
def test_a_bad_selector_is_a_usage_error_before_any_file(cmd, logs):
    res = CliRunner().invoke(cli, [*cmd, logs["dives"], "--segment", "impact2x"])
    assert res.exit_code == 2
    assert "'impact2x'" in res.output and "KINDn-m" in res.output


def test_fit_impact_fits_only_the_chosen_segments(logs, tmp_path):
    rc, d = _json(["fit", "impact", logs["dives"], "--segment", "impact2,impact3"], tmp_path)
    assert rc == 0
    assert [x["name"] for x in d["drops"]] == ["dives#impact2", "dives#impact3"]


def test_fit_thrust_fits_only_the_chosen_step(logs, tmp_path):
    rc, d = _json(["fit", "thrust", logs["stand"], "--segment", "thrust2"], tmp_path)
    assert rc == 0
    assert [s["trial"] for s in d["logs"]] == ["stand#thrust2"]


def test_compare_and_diagnose_take_the_chosen_segment(logs, tmp_path):
    rc, d = _json(["compare", logs["dives"], "--model", "impact", "--segment", "impact1"], tmp_path)
    assert rc == 0
    assert [t["name"] for t in d["trials"]] == ["dives#impact1"]
    rc, d = _json(["diagnose", logs["dives"], "--model", "impact", "--segment", "impact3"], tmp_path)
    assert rc == 0
    assert "dives#impact3" in json.dumps(d) and "dives#impact1" not in json.dumps(d)


def test_a_paths_own_selector_wins(logs, tmp_path):
    rc, d = _json(["compare", logs["dives"] + "#impact2", "--model", "impact", "--segment", "impact1"], tmp_path)
    assert rc == 0
    assert [t["name"] for t in d["trials"]] == ["dives#impact2"]


def test_a_selector_that_chooses_nothing_fails_with_the_segments_found(logs, capsys):
    assert main(["fit", "impact", logs["dives"], "--segment", "impact9"]) == 2
    err = capsys.readouterr().err
    assert "no segment chosen" in err and "impact1, impact2, impact3" in err


def test_validate_checks_each_chosen_segment_as_a_trial_of_its_kind(logs, tmp_path):
    res = CliRunner().invoke(cli, ["validate", logs["dives"], "--segment", "impact1-2", "--format", "json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output[res.output.index("{"):])
    assert d["files"] == [logs["dives"] + "#impact1", logs["dives"] + "#impact2"]
    assert not [f for f in d["findings"] if f["status"] == "fail"]


def test_ingest_segment_lists_only_the_chosen(logs, tmp_path):
    rc, d = _json(["ingest", logs["dives"], "--segment", "impact2"], tmp_path)
    assert rc == 0
    assert [s["name"] for s in d["files"][0]["segments"]] == ["dives#impact2"]
