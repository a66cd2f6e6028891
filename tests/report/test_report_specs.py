"""Figure specs, their renderers (Bokeh, matplotlib), the tables for people and the equation rendering."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from suwave_analysis.report.html_parts import equation_html, param_table, unit_text
from suwave_analysis.report.interactive import bokeh_layout, json_for_script
from suwave_analysis.report.specs import display_xy, figure_data_frame, figure_spec, panel, series
from suwave_analysis.report.specs_fit import offset_note
from suwave_analysis.report.static import write_static
from suwave_analysis.report.tables import describe, finding_rows, fit_text, row, step_params


def _spec(n: int = 30_000) -> dict:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 3.0, n)
    y = np.sin(5 * t) + rng.normal(0, 0.01, n)
    y[n // 2] = 40.0  # a spike decimation must keep
    y[100:120] = np.nan  # a gap
    return figure_spec("f1", "t", [panel("x", "m", [series("measured", t, y, "dots"), series("model", t, np.sin(5 * t))],
                                         spans=[{"x0": 1.0, "x1": 1.5}], vlines=[{"x": 0.5, "label": "phase"}]),
                                   panel("r", "m", [series("residual", t, y - np.sin(5 * t))],
                                         bands=[{"y0": -0.01, "y1": 0.01}])])


def test_decimation_keeps_the_extremes_and_the_gaps_while_the_data_stay_whole() -> None:
    spec = _spec()
    s = spec["panels"][0]["series"][1]
    x, y = display_xy(s, n_out=1000)
    assert x.size == 1000 and np.all(np.diff(x) > 0)
    assert np.isclose(np.nanmax(y), 1.0, atol=1e-3) and np.isclose(np.nanmin(y), -1.0, atol=1e-3)
    xs, ys = display_xy(spec["panels"][1]["series"][0], n_out=1000)
    assert np.nanmax(ys) > 39.0  # the spike survives
    frame = figure_data_frame([spec])
    assert len(frame) == 3 * 30_000 and frame["y"].isna().sum() == 2 * 20  # full resolution, gaps kept
    with pytest.raises(ValueError, match="style"):
        series("bad", [0], [0], "bars")
    with pytest.raises(ValueError, match="1 x values but 2"):
        series("bad", [0], [0, 1])


def test_bokeh_layout_links_the_panels_and_the_json_is_script_safe() -> None:
    lay = bokeh_layout(_spec(2000))
    a, b = lay.children
    assert a.x_range is b.x_range  # zoom one, the other follows
    assert a.legend[0].click_policy == "hide"
    hover = [t for t in a.tools if type(t).__name__ == "HoverTool"][0]
    assert any("mm" in v for _, v in hover.tooltips)  # hover with units (m shown as mm)
    text = json_for_script({"name": "</script><b>&"})
    assert "<" not in text and ">" not in text and "&" not in text and json.loads(text)["name"] == "</script><b>&"


def test_static_figures_are_written_for_every_spec(tmp_path: Path) -> None:
    paths = write_static([_spec(3000), figure_spec("empty", "nothing", [])], tmp_path, "svg")
    assert [p.name for p in paths] == ["f1.svg"] and paths[0].read_text().lstrip().startswith("<?xml")
    with pytest.raises(ValueError, match="png or svg"):
        write_static([_spec(10)], tmp_path, "pdf")


def test_parameters_get_names_units_bounds_and_sources() -> None:
    d = describe("takeoff", "wing_aero.A_W")
    assert d["symbol"] == "A_W" and d["unit"] == "m^2" and "wing planform area" in d["doc"]
    assert describe("thrust", "T_ss_N")["unit"] == "N" and describe("thrust", "T_ss_N")["symbol"] == "T_ss"
    n = describe("takeoff", "takeoff_01:yaw")
    assert n["role"] == "nuisance" and n["trial"] == "takeoff_01"
    r = row("impact", "C_B", {"value": 0.6, "stderr": 0.01}, "fitted")
    assert r["ci95"] == pytest.approx((0.6 - 0.0196, 0.6 + 0.0196)) and "±1.96 stderr" in r["source"]
    typed = row("impact", "C_V", {"value": 50.0, "stderr": 1.0, "interval": [48.0, 52.0], "unit": "kg/m^3",
                                  "at_bound": "upper", "source": "Table I"}, "fitted")
    assert typed["ci95"] == (48.0, 52.0) and typed["at_bound"] == "upper" and typed["source"] == "Table I"
    html = param_table([typed])
    assert "kg/m³" in html and "[48, 52]" in html and "upper" in html
    assert unit_text("m/s^2") == "m/s²" and unit_text("1") == ""


def test_step_params_show_each_parameter_once_with_its_trial() -> None:
    o = {"kind": "takeoff", "step": "compare", "scope": "trial", "trials": ["t1"],
         "result": {"parameters": {}, "trials": [{"name": "t1", "model_values": {"qC": {"value": -0.08, "unit": "rad",
                                                                                        "default": -0.09}},
                                                  "nuisance": {"yaw": {"value": 1e-4, "unit": "rad", "stderr": 1e-4,
                                                                       "source": "still-frame mean"}}}],
                    "before": {"parameters": {"qC": {"value": 1.0}}}}}
    rows = step_params(o)
    assert [(r["symbol"], r["trial"], r["role"]) for r in rows] == [("qC", "t1", "model"), ("yaw", "t1", "nuisance")]
    assert all("trials.[" not in r["parameter"] for r in rows)
    diag = dict(o, step="diagnose", result={"baseline": {"params": {"x": {"value": 1.0}}}})
    assert step_params(diag) == []  # a diagnosis's copies are shown with its story, not here


def test_findings_and_flat_channels_for_people() -> None:
    steps = [{"kind": "takeoff", "step": "compare", "status": "ok", "trials": ["t1"],
              "result": {"trials": [{"name": "t1", "findings": [
                  {"trial": "t1", "channel": "W1.x", "phase": "latch", "t_start_s": 0.1, "t_end_s": 0.2,
                   "ratio": 5.0, "rmse": 1e-3, "noise_rms": 2e-4, "significant": True, "unit": "m"},
                  {"trial": "t1", "channel": "W1.x", "phase": "window", "t_start_s": 0.1, "t_end_s": 0.2,
                   "ratio": 9.0, "significant": True}]}]}}]
    rows = finding_rows(steps)
    assert len(rows) == 1 and rows[0]["unit"] == "m" and rows[0]["phase"] == "latch"
    assert fit_text(-0.4) == "n/a: flat channel" and fit_text(97.25) == "97.2 %"


def test_equations_render_as_unicode_html() -> None:
    h = equation_html("M = 0.5 rho_air |v_A|^2 A_W c_bar C_m0 <x>")
    assert "ρ<sub>air</sub>" in h and "<sup>2</sup>" in h and "<i>A</i><sub>W</sub>" in h and "0.5" in h
    assert "&lt;<i>x</i>&gt;" in h  # data are escaped


def test_offset_note_says_whether_the_offset_is_systematic() -> None:
    model = np.array([0.3, 0.35, 0.4, 0.45])
    assert "10.0 % above" in offset_note("maximum depths", model * 1.10, model)
    assert "systematic offset, not noise" in offset_note("maximum depths", model * 1.10, model)
    assert offset_note("maximum depths", model * 1.005, model).endswith("no systematic offset.")
    assert offset_note("maximum depths", np.array([np.nan]), np.array([1.0])) is None
