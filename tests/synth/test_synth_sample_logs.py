"""sample_logs/: committed, small, loadable, and reproduced by tools/make_sample_logs.py.

Reproduced means: the same files, the same text, every number within the script's stated tolerance
(``RTOL``, ``ATOL``). Never byte for byte: the last digit of a float differs between numpy/scipy builds."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import tomllib
from pathlib import Path

import pytest

from suwave_analysis.ingest.campaign import load_trials

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs"
SCRIPT = ROOT / "tools" / "make_sample_logs.py"

pytestmark = pytest.mark.skipif(not (SAMPLE / "sha256.json").is_file(), reason="sample_logs/ not generated")


def _script():
    spec = importlib.util.spec_from_file_location("make_sample_logs", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_files_match_their_checksums():
    sums = json.loads((SAMPLE / "sha256.json").read_text())
    on_disk = sorted(p.relative_to(SAMPLE).as_posix() for p in SAMPLE.rglob("*") if p.is_file())
    assert sorted([*sums, "sha256.json"]) == on_disk
    for name, digest in sums.items():
        assert hashlib.sha256((SAMPLE / name).read_bytes()).hexdigest() == digest, name
    assert sum((SAMPLE / n).stat().st_size for n in sums) < 5e6


def test_campaign_content():
    trials = load_trials([SAMPLE])
    kinds = [t.kind for t in trials]
    assert kinds.count("takeoff") == 3 and 6 <= kinds.count("impact") <= 9 and kinds.count("thrust") == 3
    assert kinds.count("righting") == 2
    man = json.loads((SAMPLE / "manifest.json").read_text())
    # one hidden effect, the wing's aerodynamics: on the takeoffs and on the righting trials (the same vehicle)
    assert set(man["hidden_effect"]) == {"takeoff", "righting"}
    assert {h["name"] for h in man["hidden_effect"].values()} == {"wing_aero"}
    assert man["hidden_effect"]["righting"]["params"] == man["hidden_effect"]["takeoff"]["params"]
    for t in trials:
        side = tomllib.loads(t.path.with_suffix(".toml").read_text())
        assert ("hidden_effect" in side) == (t.kind in ("takeoff", "righting"))
    v = sorted(t.get("impact_velocity_mps") for t in trials if t.kind == "impact")
    assert v[0] < 2.5 and v[-1] > 9.0
    assert "wing_aero" in (SAMPLE / "README.md").read_text()
    # the righting trials carry the same wing_aero parameters and all right themselves
    rig = [t for t in man["trials"] if t["kind"] == "righting"]
    take = [t for t in man["trials"] if t["kind"] == "takeoff"][0]["params"]
    assert len(rig) == 2
    for t in rig:
        aero = {k: v for k, v in t["params"].items() if k.startswith("wing_aero.")}
        assert aero and aero == {k: v for k, v in take.items() if k.startswith("wing_aero.")}
    assert [t["truth"]["outcome"] for t in rig] == ["righted", "righted"]
    assert "plus the same `wing_aero`" in (SAMPLE / "README.md").read_text()


def test_script_reproduces_sample_logs(tmp_path):
    mod = _script()
    mod.build(tmp_path / "sample_logs")
    ours = json.loads((tmp_path / "sample_logs" / "sha256.json").read_text())
    assert sorted(ours) == sorted(json.loads((SAMPLE / "sha256.json").read_text()))
    for name in ours:
        assert mod.differences(SAMPLE / name, tmp_path / "sample_logs" / name, *mod.tolerance(name)) == [], name
    assert mod.main(["--check", "--out", str(SAMPLE)]) == 0


def test_the_comparison_tolerates_the_last_digit_and_nothing_more(tmp_path):
    """What a different numpy/scipy build changes (the 17th digit) passes; a real change or text does not."""
    mod = _script()
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("t_s,thrust_N\n0.1,8.499999999999998\n0.2,-1.5e-17\n")
    b.write_text("t_s,thrust_N\n0.1,8.500000000000002\n0.2,3.1e-18\n")
    assert mod.differences(a, b) == []
    b.write_text("t_s,thrust_N\n0.1,8.5000001\n0.2,0.0\n")
    assert "line 2" in mod.differences(a, b)[0]
    b.write_text("t_s,thrust_kgf\n0.1,8.499999999999998\n0.2,-1.5e-17\n")
    assert "text differs" in mod.differences(a, b)[0]
    b.write_text("t_s,thrust_N\n0.1,8.499999999999998\n")
    assert "lines" in mod.differences(a, b)[0]


def test_a_rounded_number_may_flip_its_last_digit_and_a_count_may_not(tmp_path):
    """A value written to 4 decimals that a build moves across a rounding boundary flips its last digit."""
    mod = _script()
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("frame,x_mm\n902,-35.0426\n")
    b.write_text("frame,x_mm\n902,-35.0425\n")
    assert mod.differences(a, b) == []
    b.write_text("frame,x_mm\n902,-35.0424\n")
    assert "line 2" in mod.differences(a, b)[0]
    b.write_text("frame,x_mm\n903,-35.0426\n")
    assert "line 2" in mod.differences(a, b)[0]
    # the righting tracks, integrated through events, have 0.01 mm: a build's 3e-4 mm passes, 0.1 mm does not
    b.write_text("frame,x_mm\n902,-35.0429\n")
    assert mod.differences(a, b, *mod.tolerance("righting/righting_01.csv")) == []
    b.write_text("frame,x_mm\n902,-35.1426\n")
    assert "line 2" in mod.differences(a, b, *mod.tolerance("righting/righting_01.csv"))[0]
