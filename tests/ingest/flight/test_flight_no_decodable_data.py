"""A recording with no decodable data fails `validate` (exit 1), saying so (issue 14).

The real pattern: a rosbag2 MCAP of service events only, whose ``ros2msg`` service schema (request ``---``
response) the ROS 2 decoder refuses, so not one message is decoded. The fixture is written here the same way.
"""

from __future__ import annotations

from pathlib import Path

from realdata import real_log

from suwave_analysis import ingest
from suwave_analysis.cli import main
from suwave_analysis.validate import validate

_SRV = "int64 a\nint64 b\n---\nint64 sum\n"  # a service definition, not a message definition


def _service_only_bag(path: Path) -> Path:
    from mcap.writer import Writer

    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="suwave-analysis tests")
        sid = w.register_schema(name="example_interfaces/srv/AddTwoInts_Event", encoding="ros2msg",
                                data=_SRV.encode())
        ch = w.register_channel(topic="/add_two_ints/_service_event", message_encoding="cdr", schema_id=sid)
        for k in range(6):
            t_ns = 1_700_000_000_000_000_000 + k * 1_000_000
            w.add_message(channel_id=ch, log_time=t_ns, publish_time=t_ns, data=b"\x00\x01\x00\x00" + bytes(16),
                          sequence=k)
        w.finish()
    return path


def test_service_only_bag_fails_validate(tmp_path: Path, capsys) -> None:
    bag = _service_only_bag(tmp_path / "services.mcap")
    rec = ingest.read(bag)  # reading is not an error: the file is a valid MCAP
    assert sum(len(t) for t in rec) == 0 and any(d.kind == "undecodable" for d in rec.defects)
    rep = validate([bag])
    (bad,) = [f for f in rep.findings if f.check == "ingest" and f.status == "fail"]
    assert "no decodable data" in bad.message and "6 records" in bad.message and "AddTwoInts_Event" in bad.message
    assert rep.exit_code == 1
    assert main(["validate", str(bag)]) == 1
    assert "no decodable data" in capsys.readouterr().out


def test_real_bag_with_some_decodable_data_still_passes_ingest() -> None:
    rep = validate([real_log("mcap", "rosbag2_topics_and_services.mcap")])  # /parameter_events decode
    (ok,) = [f for f in rep.findings if f.check == "ingest"]
    assert ok.status == "pass"


def test_real_bag_of_an_unknown_encoding_fails() -> None:
    rep = validate([real_log("mcap", "rosbag2_wrong_rmw_test_0.mcap")])  # every channel 'wrong_format'
    (bad,) = [f for f in rep.findings if f.check == "ingest"]
    assert bad.status == "fail" and "no decodable data" in bad.message and rep.exit_code == 1
