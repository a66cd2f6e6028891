"""Regenerate ``tests/data/ingest/labview_shock_5kHz.txt``, the layout of a LabVIEW text export of a shock test
(deterministic).

    python tests/ingest/labview_fixture.py

Five ``Key - value`` preamble lines (``Sampling Frequency - 5000``), TAB-separated names, a units row, then
CR-LF lines of numbers in LabVIEW's ``%.5E`` notation with the shortest exponent (``2.44141E-3``): 400
samples at 5 kHz of free fall, entry and a 35 g half-sine shock, quantised to 12-bit counts of a +-5 g range.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1] / "data" / "ingest"


def _e(x: float) -> str:
    mant, ex = f"{x + 0.0:.5E}".split("E")  # + 0.0: no "-0.00000E0"
    return f"{mant}E{int(ex)}"


def make_labview() -> str:
    rng = np.random.default_rng(14)
    fs, n = 5000.0, 400
    t = np.arange(n) / fs
    a = np.where(t < 0.02, 0.0, 1.0)
    pulse = (t >= 0.03) & (t < 0.042)
    a = a + np.where(pulse, 35.0 * np.sin(np.pi * (t - 0.03) / 0.012), 0.0)
    q = 2.44140625e-3  # one count
    axes = [np.round((a + rng.normal(0, 0.004, n)) / q) * q] + [np.round(rng.normal(0, 0.004, n) / q) * q
                                                                 for _ in range(2)]
    lines = ["Test Name - Shock pulse 07", "Operator - bench 2", "Date - 2024-03-12 10:41:07",
             "Sampling Frequency - 5000", "Samples per Channel - 400",
             "Time\tAccel X\tAccel Y\tAccel Z", "s\tg\tg\tg"]
    lines += ["\t".join(_e(v) for v in row) for row in zip(t, *axes)]
    return "\r\n".join(lines) + "\r\n"


if __name__ == "__main__":
    (HERE / "labview_shock_5kHz.txt").write_bytes(make_labview().encode("ascii"))
