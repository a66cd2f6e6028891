"""The report shows each segment of a pipeline's flight log on the log's timeline (spec and HTML, not pixels)."""

from __future__ import annotations

import json
from pathlib import Path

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

    make_dive_log(tmp_path / "dives.bin", "dataflash", 4, seed=7)
    pipe = tmp_path / "p.toml"
    pipe.write_text('[pipeline]\nname = "flight"\n[inputs]\npaths = ["dives.bin#impact2-3"]\n[impact.fit]\n'
                    '[report]\nstatic = "svg"\n', encoding="utf-8")
    with FakeSteps():
        res = run_pipeline(pipe, out=tmp_path / "out", client=client)
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    (log,) = doc["logs"]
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
    data = __import__("pandas").read_parquet(tmp_path / "out" / "figure_data.parquet")
    assert "|specific force|" in set(data[data.figure == "log-dives-segments"].series)
