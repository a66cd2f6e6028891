"""``suwave plot`` on a DataFlash log read chunk by chunk: bucket extremes kept exactly, summary and panels
as from the whole-file read."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from realdata import REAL_LOGS, ROOT

from suwave_analysis.data import Table
from suwave_analysis.ingest.dataflash import read_dataflash
from suwave_analysis.ingest.dataflash_stream import read_chunked
from suwave_analysis.report.decimate import BucketExtremes, bucket_extremes
from suwave_analysis.report.quicklook import display_keys, plot_specs, summary_html, wanted_tables

TINY = ROOT / "tests" / "data" / "flight" / "tiny.bin"
JN89B = REAL_LOGS / "dataflash_bin" / "jn89b_00000013.BIN"


def _table(n: int = 50_000, seed: int = 3) -> Table:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.001, 0.003, n))
    t[n // 2:] -= 5.0  # a backward jump: buckets by time, rows kept in file order
    a = np.cumsum(rng.normal(size=n))
    a[rng.integers(0, n, 300)] = np.nan
    b = rng.integers(-3, 4, n).astype(float)  # many ties
    return Table("X", t, {"a": a, "b": b, "c": np.arange(n), "s": np.array(["x"] * n, dtype=object)},
                 {"a": "m", "b": "1", "c": "1", "s": ""})


def test_streamed_bucket_extremes_equal_one_pass_over_the_whole_table() -> None:
    tab = _table()
    keys = lambda name, t: ["a", "b"]  # noqa: E731
    one = BucketExtremes(keys, buckets=300, min_rows=1000)("X", None, tab)
    cuts = np.sort(np.random.default_rng(5).choice(np.arange(1, len(tab)), 40, replace=False))
    red, kept = BucketExtremes(keys, buckets=300, min_rows=1000), None
    for lo, hi in zip(np.r_[0, cuts], np.r_[cuts, len(tab)]):
        part = Table("X", tab.t_s[lo:hi], {c: v[lo:hi] for c, v in tab.columns.items()}, dict(tab.units))
        kept = red("X", kept, part)
    assert kept is not None and 1000 < len(kept) < len(tab) // 4
    np.testing.assert_array_equal(kept.columns["c"], one.columns["c"])  # the same rows (c is the row number)
    np.testing.assert_array_equal(kept.t_s, one.t_s)
    assert kept.columns["s"].tolist() == one.columns["s"].tolist()


def test_bucket_extremes_keep_the_ends_and_every_bucket_extreme() -> None:
    tab = _table(seed=11)
    width = 0.25
    red = bucket_extremes(tab, ["a"], float(tab.t_s[0]), width)
    rows = red.columns["c"]
    assert rows[0] == 0 and rows[-1] == len(tab) - 1 and np.all(np.diff(rows) > 0)  # real rows, in order
    b = np.floor((tab.t_s - tab.t_s[0]) / width)
    a = tab.columns["a"]
    for k in np.unique(b)[::37]:
        sel = np.flatnonzero(b == k)
        if np.isfinite(a[sel]).any():
            assert sel[np.nanargmin(a[sel])] in rows and np.nanmax(a[sel]) in a[rows]
    assert np.nanmin(red.columns["a"]) == np.nanmin(a) and np.nanmax(red.columns["a"]) == np.nanmax(a)


def test_small_tables_and_tables_without_keys_are_kept_whole() -> None:
    tab = _table(n=500)
    assert len(BucketExtremes(lambda n, t: ["a"])("X", None, tab)) == 500  # under min_rows
    assert len(BucketExtremes(lambda n, t: [], min_rows=10)("X", None, _table())) == 50_000
    with pytest.raises(ValueError, match="buckets"):
        BucketExtremes(lambda n, t: ["a"], buckets=0)


def _compare_quicklook(path: Path, channels: tuple[str, ...] = ()) -> None:
    whole = read_dataflash(path, tables=wanted_tables(channels))
    part = read_chunked(path, tables=wanted_tables(channels),
                        reduce=BucketExtremes(display_keys(channels), buckets=200, min_rows=500))
    assert summary_html(part) == summary_html(whole)  # duration, messages per type, rates, defects, events
    sw, sp = plot_specs([whole], channels), plot_specs([part], channels)
    assert [p["title"] for p in sp["panels"]] == [p["title"] for p in sw["panels"]]
    shrunk = 0
    for pw, pp in zip(sw["panels"], sp["panels"]):
        assert [s["name"] for s in pp["series"]] == [s["name"] for s in pw["series"]] and pp["unit"] == pw["unit"]
        for sw_, sp_ in zip(pw["series"], pp["series"]):
            yw, yp = (np.array([np.nan if v is None else v for v in s["y"]], float) for s in (sw_, sp_))
            assert np.nanmin(yp) == np.nanmin(yw) and np.nanmax(yp) == np.nanmax(yw)  # every peak is there
            assert sp_["x"][0] == sw_["x"][0] and sp_["x"][-1] == sw_["x"][-1]
            shrunk += len(yp) < len(yw)
    assert shrunk or max(len(tb) for tb in whole.tables.values()) <= 500


def test_chunked_quick_look_shows_what_the_whole_read_shows_on_the_fixture() -> None:
    _compare_quicklook(TINY, ("IMU[1].AccZ",))


@pytest.mark.real_logs
def test_chunked_quick_look_shows_what_the_whole_read_shows_on_a_real_log() -> None:
    if not JN89B.is_file():
        pytest.skip(f"{JN89B} absent")
    _compare_quicklook(JN89B, ("XKF1[0].PN",))
