"""Pipeline files: validation with SchemaErrors that name file, key, found and expected."""

from __future__ import annotations

from pathlib import Path

import pytest

from suwave_analysis.errors import SchemaError
from suwave_analysis.pipeline import load_pipeline, registered_steps

ROOT = Path(__file__).resolve().parents[2]


def _write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    (tmp_path / "camp").mkdir(exist_ok=True)
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_a_valid_pipeline_resolves_paths_steps_and_a_stable_hash(tmp_path: Path) -> None:
    (tmp_path / "camp2").mkdir()
    text = ('[pipeline]\nname = "season"\n[inputs]\npaths = ["camp", "camp*"]\nexclude = ["*bad*"]\n'
            '[inputs.overrides]\nmass_kg = 0.6\n'
            '[thrust.fit]\nfilter_order = 4\ncutoff_hz = 10\n[takeoff.compare]\neffects = ["wing_aero"]\n'
            '[takeoff.diagnose]\nenabled = false\n[impact]\nfit = true\n')
    spec = load_pipeline(_write(tmp_path, text), registered_steps())
    assert spec.name == "season"
    assert spec.inputs == ((tmp_path / "camp").resolve(), (tmp_path / "camp2").resolve())
    # in the kinds' report order (kinds.registry.report_order), whatever the file's order
    assert [(s.kind, s.name) for s in spec.steps] == [("thrust", "fit"), ("impact", "fit"), ("takeoff", "compare")]
    assert dict(spec.steps_for("thrust")[0].settings) == {"filter_order": 4, "cutoff_hz": 10}
    assert spec.overrides == {"mass_kg": 0.6} and spec.exclude == ("*bad*",)
    again = load_pipeline(_write(tmp_path, text, "q.toml"), registered_steps())
    assert again.sha256 != spec.sha256 or again.path == spec.path  # the file path is part of the identity
    same = load_pipeline(tmp_path / "p.toml", registered_steps())
    assert same.sha256 == spec.sha256 and len(spec.sha256) == 64


@pytest.mark.parametrize("text, where, found", [
    ('[inputs]\npaths = ["camp"]\n[thrust.fit]\nfilter_ordr = 6\n', "thrust.fit.filter_ordr", "unknown key"),
    ('[inputs]\npaths = ["camp"]\n[thrust.fit]\nfilter_order = "6"\n', "thrust.fit.filter_order", "a string '6'"),
    ('[inputs]\npaths = ["camp"]\n[thrust.fit]\nfilter_order = true\n', "thrust.fit.filter_order", "a boolean"),
    ('[inputs]\npaths = ["camp"]\n[thrust.fit]\ncutoff_hz = -1\n', "thrust.fit.cutoff_hz", "-1"),
    ('[inputs]\npaths = ["camp"]\n[takeoff.fit]\n', "takeoff.fit", "unknown step 'fit'"),
    ('[inputs]\npaths = ["camp"]\n[impact.fit]\ncutoff_hz = 8\n', "impact.fit.cutoff_hz", "unknown key"),
    ('[inputs]\npaths = ["camp"]\n[takeoff.compare]\neffects = "wing_aero"\n', "takeoff.compare.effects",
     "a string"),
    ('[inputs]\npaths = ["camp"]\n[landing.fit]\n', "landing", "unknown table"),
    ('[pipeline]\nname = "a b"\n[inputs]\npaths = ["camp"]\n', "pipeline.name", "'a b'"),
    ('[pipeline]\nname = "x"\n', "inputs", "no [inputs] table"),
    ('[inputs]\npaths = []\n', "inputs.paths", "no paths"),
    ('[inputs]\npaths = ["nowhere"]\n', "inputs.paths[0]", "'nowhere'"),
    ('[inputs]\npaths = ["camp", "zz*"]\n', "inputs.paths[1]", "matching nothing"),
    ('[inputs]\npaths = ["camp"]\n[validate]\nrules = "missing.toml"\n', "validate.rules", "does not exist"),
    ('[inputs]\npaths = ["camp"]\n[thrust]\nfit = 3\n', "thrust.fit", "an integer 3"),
])
def test_schema_errors_name_file_key_found_and_expected(tmp_path: Path, text: str, where: str, found: str) -> None:
    p = _write(tmp_path, text)
    with pytest.raises(SchemaError) as info:
        load_pipeline(p, registered_steps())
    msg = str(info.value)
    assert str(p.resolve()) in msg and where in msg and found in msg and "expected" in msg
    assert info.value.location == where


def test_a_toml_syntax_error_gives_line_and_column(tmp_path: Path) -> None:
    p = _write(tmp_path, '[inputs]\npaths = [camp]\n')
    with pytest.raises(SchemaError, match=r"line \d+, column \d+: found invalid TOML"):
        load_pipeline(p)
    p = _write(tmp_path, '[inputs]\npaths = ["camp"\n')
    with pytest.raises(SchemaError, match=r"end of document: found invalid TOML \(Unclosed array\)"):
        load_pipeline(p)


def test_the_shipped_pipelines_are_valid() -> None:
    files = sorted((ROOT / "pipelines").glob("*.toml"))
    if not any((ROOT / "sample_logs").glob("*")):
        pytest.skip("sample_logs/ not generated yet")
    assert files, "pipelines/ has no pipeline"
    for f in files:
        spec = load_pipeline(f, registered_steps())
        assert spec.steps and spec.inputs
