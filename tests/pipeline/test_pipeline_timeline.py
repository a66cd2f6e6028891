"""The report shows each segment of a pipeline's flight log on the log's timeline (spec and HTML, not pixels)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline_fakes import FakeSteps
from suwave_analysis.pipeline import run_pipeline

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster, \
            Client(cluster) as c:
        yield c


def test_every_segment_of_a_log_is_on_its_timeline(tmp_path: Path, client) -> None:
    from suwave_analysis.synth.flight import make_dive_log

    from suwave_analysis.synth.flight_writers import DataflashStream, write_dataflash

    make_dive_log(tmp_path / "dives.bin", "dataflash", 4, seed=7)
    t = np.arange(0.0, 20.0, 0.02)  # a throttle and nothing to analyse its steps with: refused, with the reason
    write_dataflash(tmp_path / "idle.bin", [DataflashStream("RCOU", t, {"C1": 1500, "C3": 1000 + 800 * (t > 5)})])
    pipe = tmp_path / "p.toml"
    pipe.write_text('[pipeline]\nname = "flight"\n[inputs]\npaths = ["dives.bin#impact2-3", "idle.bin"]\n'
                    '[impact.fit]\n[report]\nstatic = "svg"\n', encoding="utf-8")
    with FakeSteps():
        res = run_pipeline(pipe, out=tmp_path / "out", client=client)
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    log, idle = sorted(doc["logs"], key=lambda lg: lg["log"] != "dives")
    assert idle["log"] == "idle" and idle["segments"] == [] and "no thrust and no pose" in idle["refusal"]
    assert log["log"] == "dives" and [s["name"] for s in log["segments"]] == [f"dives#impact{i}" for i in range(1, 5)]
    status = {s["name"]: (s["status"], s["reason"]) for s in log["segments"]}
    assert status["dives#impact2"] == ("used", "") and status["dives#impact3"] == ("used", "")
    assert status["dives#impact1"][0] == "refused" and "selector 'impact2-3'" in status["dives#impact1"][1]
    assert status["dives#impact4"][0] == "refused"
    for s in log["segments"]:
        assert s["t0_s"] < s["t_event_s"] < s["t1_s"]
    html = res.index_html.read_text()
    assert 'id="logs"' in html and "2 used" in html
    for i in range(1, 5):  # the table under the figure and the span labels in its Bokeh document
        assert f"dives#impact{i}" in html
    assert html.count("refused: not chosen by the selector") >= 2  # the hover texts of the two refused spans
    svg = (tmp_path / "out" / "figures" / "log-dives-segments.svg").read_text()
    assert all(f"dives#impact{i}" in svg for i in range(1, 5))
    assert "log refused: a throttle but no thrust" in html
    data = __import__("pandas").read_parquet(tmp_path / "out" / "figure_data.parquet")
    assert "|specific force|" in set(data[data.figure == "log-dives-segments"].series)
    assert "throttle" in set(data[data.figure == "log-idle-segments"].series)
    _renders(res.index_html)


def _renders(page_path: Path) -> None:
    """Every figure of the page renders in a headless browser, without a console or script error."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from browser import embed_all, need_browser, open_page

    need_browser()
    with open_page(page_path) as (page, errors, _):
        state = embed_all(page)
        assert state["figuresLoaded"] == "true" and state["scriptErrors"] == "" and errors == [], state


def test_a_pipeline_compares_a_takeoff_on_its_companion_log_clock(tmp_path: Path, client) -> None:
    from suwave_analysis.synth.companions import make_takeoff_with_log

    truth = make_takeoff_with_log(tmp_path / "data", seed=2)
    pipe = tmp_path / "p.toml"
    pipe.write_text('[pipeline]\nname = "pair"\n[inputs]\npaths = ["data"]\n[takeoff.compare]\n', encoding="utf-8")
    res = run_pipeline(pipe, out=tmp_path / "out", client=client)
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert [t["name"] for t in doc["trials"]] == ["takeoff"] and res.failures == []  # the log is no trial
    roles = {Path(p["path"]).name: p["role"] for p in doc["provenance"]["inputs"]}
    assert roles["takeoff_ap.bin"] == "companion"
    (step,) = [o for o in doc["steps"] if o["step"] == "compare"]
    clk = step["result"]["trials"][0]["clocks"]["takeoff_ap.bin"]
    assert abs(clk["refined"]["value"] - truth["clock_offset_s"]) < truth["imu_period_s"]
    assert any(r["name"] == "clock_offset" and r["unit"] == "s" for r in step["result"]["records"]["parameters"])
