"""DataFlash read chunk by chunk (``read_dataflash_chunked``): the same recording as the whole-file read.

Every table (times, values, dtypes, units, meta), the message counts, spans, median rates, parameters,
text messages, sha256 and defects are compared with :func:`read_dataflash` on the real logs and on damaged
copies of the fixture, at chunk sizes that cut records, definitions and time stamps apart.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flight_test_helpers import DATA
from realdata import REAL_LOGS
from suwave_analysis.data import Recording
from suwave_analysis.ingest import _dataflash_columnar as col
from suwave_analysis.ingest.dataflash import read_dataflash
from suwave_analysis.ingest.dataflash_stream import read_chunked, read_dataflash_chunked

BINS = sorted((REAL_LOGS / "dataflash_bin").glob("*.BIN")) if (REAL_LOGS / "dataflash_bin").is_dir() else []


def assert_same(whole: Recording, part: Recording) -> None:
    """``part`` (chunked) holds exactly what ``whole`` does."""
    assert list(part.messages.items()) == list(whole.messages.items())
    assert list(part.tables) == list(whole.tables)
    for name, a in whole.tables.items():
        b = part.tables[name]
        np.testing.assert_array_equal(b.t_s, a.t_s, err_msg=name)
        assert list(b.columns) == list(a.columns) and dict(b.units) == dict(a.units) and dict(b.meta) == dict(a.meta)
        for c, va in a.columns.items():
            vb = b.columns[c]
            assert vb.dtype == va.dtype, (name, c)
            if va.dtype.kind == "O":
                assert vb.tolist() == va.tolist(), (name, c)
            else:
                np.testing.assert_array_equal(vb, va, err_msg=f"{name}.{c}")
        assert part.meta["spans"][name] == whole.meta["spans"][name]
        assert part.meta["rates_hz"][name] == a.rate_hz, name
    assert part.defects == whole.defects
    assert part.sha256 == whole.sha256
    for key in ("params", "messages_text", "skipped_bytes"):
        assert part.meta.get(key) == whole.meta.get(key), key


def _late_unit(buf: bytes) -> bytes:
    """The fixture with ATT's FMTU moved to the end: the whole-file read applies it to every ATT record."""
    dec = col.decode_columns(buf)
    k = int(np.flatnonzero(dec.columns["FMTU"]["FmtType"] == 6)[0])
    p = int(dec.offsets["FMTU"][k])
    n = dec.types["FMTU"].length
    return buf[:p] + buf[p + n:] + buf[p:p + n]


def _variants() -> dict[str, bytes]:
    buf = (DATA / "tiny.bin").read_bytes()
    flipped = bytearray(buf)
    for i in np.random.default_rng(7).integers(0, len(buf), 40).tolist():
        flipped[i] ^= 0xFF
    return {"intact": buf, "cut": buf[: len(buf) // 2 + 5], "garbage": buf[:2000] + b"\x00garbage\xa3\x95\xee!" + buf[2000:],
            "flipped": bytes(flipped), "partial_header": buf + b"\xa3", "repeated": buf + buf[: len(buf) // 3],
            "late_unit": _late_unit(buf)}


@pytest.mark.parametrize("variant", list(_variants()))
def test_chunked_read_equals_whole_read_on_damaged_fixtures(variant: str, tmp_path: Path) -> None:
    path = tmp_path / f"{variant}.bin"
    path.write_bytes(_variants()[variant])
    whole = read_dataflash(path)
    for chunk in (1 << 20, 3001, 777, 200):
        part = read_dataflash_chunked(path, chunk_bytes=chunk)
        assert_same(whole, part)
    assert part.meta["chunks"] > 5


def test_a_unit_defined_after_its_records_applies_to_all_of_them(tmp_path: Path) -> None:
    path = tmp_path / "late.bin"
    path.write_bytes(_variants()["late_unit"])
    part = read_dataflash_chunked(path, chunk_bytes=500)
    assert part.tables["ATT"].units["Roll"] == "rad"  # the FMTU at the end of the file, also for the first rows
    assert part.tables["ATT"].columns["Roll"][1] == pytest.approx(np.radians(5.0))


def test_only_the_types_asked_for_are_decoded_and_all_are_counted(tmp_path: Path) -> None:
    path = DATA / "tiny.bin"
    whole = read_dataflash(path, tables=lambda name: name == "ATT")
    part = read_dataflash_chunked(path, tables=lambda name: name == "ATT", chunk_bytes=900)
    assert_same(whole, part)
    assert "ATT" in part.tables and not any(t.startswith("IMU") for t in part.tables) and part.messages["IMU"] == 100


def test_a_type_redefined_mid_log_is_left_to_the_whole_file_read() -> None:
    path = DATA / "tiny_redef.bin"
    with pytest.raises(col.ColumnarUnsupported, match="redefined"):
        read_dataflash_chunked(path, chunk_bytes=1000)
    rec = read_chunked(path)  # read whole instead
    assert_same(read_dataflash(path), rec)


def test_reduce_sees_every_chunk_of_a_table() -> None:
    calls: list[tuple[str, int]] = []

    def count(name, kept, new):
        calls.append((name, len(new)))
        return new if kept is None else kept  # keeps the first chunk's rows only

    part = read_dataflash_chunked(DATA / "tiny.bin", reduce=count, chunk_bytes=600)
    whole = read_dataflash(DATA / "tiny.bin")
    assert sum(n for t, n in calls if t == "IMU[0]") == len(whole.tables["IMU[0]"])
    assert len(part.tables["IMU[0]"]) < len(whole.tables["IMU[0]"]) == part.meta["spans"]["IMU[0]"]["n"]


@pytest.mark.real_logs
@pytest.mark.parametrize("path", BINS, ids=lambda p: p.name)
def test_chunked_read_equals_whole_read_on_real_logs(path: Path) -> None:
    whole = read_dataflash(path)
    small = (40_000,) if path.stat().st_size < 500_000 else ()
    for chunk in (1 << 24, 150_000, *small):
        assert_same(whole, read_dataflash_chunked(path, chunk_bytes=chunk))
