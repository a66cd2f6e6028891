"""Binary flight logs that went through a text-mode newline conversion (every LF -> CR LF) are refused
with a one-line FormatError, never loaded with silently wrong values; untouched logs still load."""

from __future__ import annotations

from pathlib import Path

import pytest

from flight_test_helpers import DATA
from realdata import REAL_LOGS
from suwave_analysis import ingest
from suwave_analysis.errors import FormatError
from suwave_analysis.ingest._flight_common import CRLF_MIN_LF, newline_conversion

FIXTURES = [DATA / n for n in ("tiny.bin", "tiny_redef.bin", "tiny.tlog", "tiny_v1.tlog", "tiny.mcap")]
REAL = [("dataflash_bin", "ardusub_small.BIN"), ("dataflash_bin", "pymavlink_test.BIN"),
        ("tlog", "uavlogviewer_vtol.tlog"), ("ulog", "pyulog_sample_log_small.ulg"),
        ("mcap", "rosbag2_talker.mcap"), ("mcap", "lichtblick_custom-camera-model.mcap")]


def _crlf(src: Path, tmp_path: Path) -> Path:
    out = tmp_path / ("crlf_" + src.name)  # a copy: the original is never modified
    out.write_bytes(src.read_bytes().replace(b"\n", b"\r\n"))
    return out


def _check_refused(src: Path, tmp_path: Path) -> None:
    fmt = ingest.read(src).format  # the untouched file loads
    bad = _crlf(src, tmp_path)
    first = bad.read_bytes().find(b"\r\n")
    for forced in (None, fmt):
        with pytest.raises(FormatError) as info:
            ingest.read(bad, format=forced)
        msg = str(info.value)
        assert "\n" not in msg and str(bad) in msg and f"byte {first}:" in msg, msg
        assert "every LF preceded by CR" in msg and "text-mode newline conversion" in msg
        assert "expected a binary" in msg and info.value.location == f"byte {first}"


@pytest.mark.parametrize("src", FIXTURES, ids=lambda p: p.name)
def test_fixture_converted_is_refused(src, tmp_path):
    _check_refused(src, tmp_path)


@pytest.mark.parametrize("sub, name", REAL, ids=[n for _, n in REAL])
def test_real_log_converted_is_refused(sub, name, tmp_path):
    path = REAL_LOGS / sub / name
    if not path.is_file():
        pytest.skip(f"real log {sub}/{name} not present")
    _check_refused(path, tmp_path)


def test_every_untouched_real_binary_log_still_loads(real_logs):
    paths = [p for sub in ("dataflash_bin", "tlog", "ulog", "mcap") for p in sorted((real_logs / sub).glob("*"))
             if p.suffix.lower() in (".bin", ".tlog", ".ulg", ".mcap")]
    assert paths
    for p in paths:
        assert newline_conversion(p.read_bytes()) is None, p
        assert ingest.read(p).format in ("dataflash", "tlog", "ulog", "mcap"), p


def test_threshold():
    assert newline_conversion(b"x\r\n" * CRLF_MIN_LF) == (1, CRLF_MIN_LF, CRLF_MIN_LF)
    assert newline_conversion(b"x\r\n" * (CRLF_MIN_LF - 1)) is None  # too few LF bytes to judge
    assert newline_conversion(b"\n" * 3 + b"\r\n" * 97) is None  # 97 % after CR: not enough
    assert newline_conversion(b"\n" * 2 + b"\r\n" * 98) == (2, 100, 98)


def test_text_dataflash_with_crlf_line_ends_still_loads(tmp_path):
    text = _crlf(DATA / "tiny.log", tmp_path)  # a text log may have CR LF line ends legitimately
    assert ingest.read(text).format == "dataflash"


def test_crlf_csv_forced_as_a_flight_format_is_not_called_converted(tmp_path):
    p = tmp_path / "a.csv"
    p.write_bytes(b"t_s,a_x [g]\r\n" + b"".join(b"%d,0.5\r\n" % i for i in range(40)))
    for fmt in ("dataflash", "tlog", "mcap", "ulog"):
        with pytest.raises(FormatError) as info:
            ingest.read(p, format=fmt)
        assert "newline conversion" not in str(info.value)


def _check_lf_refused(src: Path, tmp_path: Path) -> None:
    """The opposite direction (CR-LF -> LF, as git autocrlf or dos2unix do): named as such, at the magic."""
    from suwave_analysis.validate import validate

    bad = tmp_path / ("lf_" + src.name)
    bad.write_bytes(src.read_bytes().replace(b"\r\n", b"\n"))
    for forced in (None, "mcap"):
        with pytest.raises(FormatError) as info:
            ingest.read(bad, format=forced)
        msg = str(info.value)
        assert "\n" not in msg and "CR-LF turned into LF" in msg and "text-mode newline conversion" in msg, msg
        assert info.value.location == "byte 6" and "found content starting" not in msg
    rep = validate([bad])
    (fail,) = [f for f in rep.findings if f.check == "ingest" and f.status == "fail"]
    assert "CR-LF turned into LF" in fail.message and rep.exit_code == 1


def test_mcap_converted_crlf_to_lf_is_named(tmp_path):
    _check_lf_refused(DATA / "tiny.mcap", tmp_path)


def test_real_mcap_converted_crlf_to_lf_is_named(tmp_path):
    path = REAL_LOGS / "mcap" / "rosbag2_talker.mcap"
    if not path.is_file():
        pytest.skip("real log mcap/rosbag2_talker.mcap not present")
    _check_lf_refused(path, tmp_path)


def _tlog_with_crlf_payloads(n: int = 30) -> bytes:
    """A MAVLink 2 tlog whose NAMED_VALUE_FLOAT values hold the bytes 0x0D 0x0A (as real telemetry does)."""
    import struct

    from pymavlink.dialects.v20 import ardupilotmega as m

    mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
    out = bytearray()
    crlf = struct.unpack("<f", b"\x0d\x0a\x20\x41")[0]  # a float whose first two bytes are CR LF
    for k in range(n):
        t_us = 1_700_000_000_000_000 + k * 100_000
        out += struct.pack(">Q", t_us) + m.MAVLink_heartbeat_message(1, 3, 81, 0, 4, 3).pack(mav)
        value = crlf if k % 3 == 0 else 1.0 + k
        out += struct.pack(">Q", t_us + 10) + m.MAVLink_named_value_float_message(k, b"Depth", value).pack(mav)
    return bytes(out)


def test_tlog_converted_crlf_to_lf_is_named(tmp_path):
    good = tmp_path / "crlf_payloads.tlog"
    good.write_bytes(_tlog_with_crlf_payloads())
    assert good.read_bytes().count(b"\r\n") >= 10
    assert not [d for d in ingest.read(good).defects if d.kind == "bad_data"]  # untouched: reads clean
    bad = tmp_path / "lf.tlog"
    bad.write_bytes(good.read_bytes().replace(b"\r\n", b"\n"))
    with pytest.raises(FormatError) as info:
        ingest.read(bad)
    msg = str(info.value)
    assert "CR-LF -> LF" in msg and "become valid when a CR is put back" in msg and "\n" not in msg


def test_real_tlog_converted_crlf_to_lf_is_named(tmp_path):
    for name in ("ardusub_small.tlog", "uavlogviewer_vtol.tlog"):
        src = REAL_LOGS / "tlog" / name
        if not src.is_file():
            pytest.skip(f"real log tlog/{name} not present")
        bad = tmp_path / ("lf_" + name)
        bad.write_bytes(src.read_bytes().replace(b"\r\n", b"\n"))  # 7 and 10 CR-LF pairs lose their CR
        with pytest.raises(FormatError, match="CR-LF -> LF"):
            ingest.read(bad)


def test_a_corrupt_but_unconverted_tlog_is_not_called_converted(tmp_path):
    """Random damage makes frames fail too; a CR put back does not make THOSE frames valid."""
    import numpy as np

    buf = bytearray(_tlog_with_crlf_payloads(120))
    rng = np.random.default_rng(14)
    for i in rng.integers(200, len(buf), 150):  # the first frames intact: it is still recognisably a tlog
        buf[i] ^= 0x55
    p = tmp_path / "flipped.tlog"
    p.write_bytes(bytes(buf))
    rec = ingest.read(p, format="tlog")  # read with its BAD_DATA, not refused as newline-converted
    assert [d for d in rec.defects if d.kind == "bad_data"]
