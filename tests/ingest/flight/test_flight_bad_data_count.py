"""`validate` counts corrupt frames right when there are more than the 50 listed one by one (issue 14).

The real pattern: a BlueOS/ArduSub tlog with 1,967 BAD_DATA frames among 52,103 messages was reported as
"51 corrupt frames among 52154 records" (the 50 listed defects plus their summary, added to the total again).
The fixture corrupts the CRC of 80 frames of the project's tiny tlog; pymavlink is the reference count.
"""

from __future__ import annotations

import re
from pathlib import Path

from flight_test_helpers import DATA, pymavlink_tlog

from suwave_analysis.validate import validate


def _corrupt_frames(src: Path, dst: Path, every: int = 3, limit: int = 80) -> int:
    """Flip one payload byte of every ``every``-th MAVLink 2 frame (at most ``limit``); returns how many."""
    buf = bytearray(src.read_bytes())
    pos, k, n = 0, 0, 0
    while pos + 9 < len(buf):
        if buf[pos + 8] != 0xFD:
            pos += 1
            continue
        plen = buf[pos + 9]
        signed = buf[pos + 10] & 0x01
        flen = 12 + plen + (13 if signed else 0)
        if k % every == 0 and plen > 0 and n < limit:
            buf[pos + 8 + 10] ^= 0x5A  # first payload byte: the CRC no longer matches
            n += 1
        k += 1
        pos += 8 + flen
    dst.write_bytes(bytes(buf))
    return n


def test_bad_data_count_beyond_the_listed_defects_matches_pymavlink(tmp_path: Path) -> None:
    dst = tmp_path / "many_bad.tlog"
    assert _corrupt_frames(DATA / "tiny.tlog", dst) == 80
    ref = pymavlink_tlog(dst)
    n_bad = sum(1 for m in ref if m[0] == "BAD_DATA")
    assert n_bad > 50  # more than the ingester lists one by one
    rep = validate([dst])
    (f,) = [x for x in rep.findings if x.check == "bad_data"]
    m = re.match(r"(\d+) corrupt frames among (\d+) records", f.message)
    assert m, f.message
    assert int(m.group(1)) == n_bad and int(m.group(2)) == len(ref)
    assert f.value >= n_bad / len(ref) * (1 - 1e-12)  # the larger of the frame and the byte fractions
    assert f.status == "fail" and rep.exit_code == 1


def test_real_tlog_bad_data_count_matches_pymavlink() -> None:
    from realdata import real_log

    path = real_log("tlog", "ardusub_small.tlog")
    ref = pymavlink_tlog(path)
    n_bad = sum(1 for m in ref if m[0] == "BAD_DATA")
    (f,) = [x for x in validate([path]).findings if x.check == "bad_data"]
    assert f.message.startswith(f"{n_bad} corrupt frames among {len(ref)} records")  # 4 among 35,916
