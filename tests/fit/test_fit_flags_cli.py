"""Flags (issue 14): a fitted parameter on its bound, or an impact window without deceleration, is FLAGGED on
the console, in the JSON and in the report, and the batch commands exit 1.

The fixture reproduces the soft-spring cone drops: behind a soft mount the specific force creeps to 0.6 g
after entry, so `compare` fits C_B to its bound 0 (a pure free-fall prediction) and `fit impact --fix-cb` on a
50 ms window reports a negative peak deceleration.
"""

from __future__ import annotations

import json
from pathlib import Path

from test_fit_impact_window import soft_spring_drop

from suwave_analysis.cli import main
from suwave_analysis.report.html import render_report
from suwave_analysis.report.summary import summarize


def _soft_campaign(root: Path) -> Path:
    d = root / "impact"
    d.mkdir(parents=True)
    for i in range(2):
        t, a = soft_spring_drop(seed=i)
        rows = "".join(f"{ti:.6f},{x:.5f},{y:.5f},{z:.5f}\n" for ti, (x, y, z) in zip(t, a))
        (d / f"soft{i}.csv").write_text("# sample_rate_hz: 4000\nt_s,a_x [m/s^2],a_y [m/s^2],a_z [m/s^2]\n" + rows)
        (d / f"soft{i}.toml").write_text('nose = "cone"\ncone_half_angle_deg = 45.0\nimpact_velocity_mps = 4.4\n'
                                         "mass_kg = 0.5\n")
    return root


def test_fit_impact_without_deceleration_is_flagged_and_exits_1(tmp_path: Path, capsys) -> None:
    root = _soft_campaign(tmp_path / "c")
    out = tmp_path / "fit.json"
    assert main(["fit", "impact", str(root), "--fix-cb", "--max-time", "0.05", "--json", str(out)]) == 1
    cap = capsys.readouterr()
    assert "FLAGGED: soft0: the window holds no deceleration" in cap.out and "flag(s)" in cap.err
    js = json.loads(out.read_text())
    assert any("holds no deceleration" in f for f in js["flags"])
    assert all(d["peak_decel_mps2"] <= 0 for d in js["drops"])


def test_compare_with_a_parameter_at_its_bound_is_flagged_and_exits_1(tmp_path: Path, capsys) -> None:
    root = _soft_campaign(tmp_path / "c")
    out = tmp_path / "cmp.json"
    assert main(["compare", str(root), "--model", "impact", "--fit", "C_B,C_V", "--json", str(out)]) == 1
    cap = capsys.readouterr()
    assert "FLAGGED: compare fit: C_B" in cap.out and "AT ITS BOUND" in cap.out
    js = json.loads(out.read_text())
    assert js["parameters"]["C_B"]["at_bound"] is True and js["parameters"]["C_B"]["value"] < 1e-6
    assert any(f.startswith("compare fit: C_B") for f in js["flags"])
    # the pipeline report: flags in the summary (and its headline), shown before the fitted values
    results = {"steps": [{"kind": "impact", "step": "compare", "scope": "pooled", "status": "ok",
                          "trials": ["soft0", "soft1"], "result": js}], "trials": [], "failures": []}
    summ = summarize(results)
    assert summ["flags"] and summ["flags"][0]["flag"] == js["flags"][0]
    assert any("flagged" in h for h in summ["headline"])
    page = render_report({**results, "summary": summ, "pipeline": {"name": "p"}, "run": {}, "provenance": {}})
    assert 'id="flags"' in page and "ended on its bound" in page


def test_run_exit_code_counts_flags() -> None:
    from suwave_analysis.pipeline.run import RunResult

    ok = RunResult(Path("."), {"failures": [], "summary": {"flags": []}}, Path("i"), Path("r"), Path("p"), None)
    bad = RunResult(Path("."), {"failures": [], "summary": {"flags": [{"flag": "x"}]}}, Path("i"), Path("r"),
                    Path("p"), None)
    assert ok.exit_code == 0 and bad.exit_code == 1

