"""Zero-phase Butterworth low-pass filtering (docs/model.md §1.2).

The paper's "12th-order zero-phase Butterworth, cutoff 8 Hz" is a **6th-order** design run forward
then backward (``scipy.signal.sosfiltfilt``): zero phase, a 12th-order (240 dB/decade) slope, and a
gain of 0.5 (−6 dB) at the cutoff instead of −3 dB.

Edges: ``sosfiltfilt`` extends the record at both ends by an *odd* reflection (``2·x[0] − x[k]``)
of ``padlen`` samples (scipy's default ``3·(2·n_sections + 1)``; 21 samples for order 6) so that the
start-up transient falls outside the record. A record no longer than the padding is filtered with
``padlen = n − 1`` and a :class:`SuwaveWarning`; the filter's memory (about ``1/cutoff`` seconds) also
means that the first and last ``~1/cutoff`` seconds depend on the padding, so a record shorter than
``3/cutoff`` is warned about too. NaN samples split the record: each finite run is filtered on its own
and the NaNs are kept.

>>> import numpy as np
>>> f = ZeroPhaseButterworth(order=6, cutoff_hz=8.0, fs_hz=1000.0)
>>> f.effective_order, round(f.minus_6db_hz, 3)
(12, 8.0)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal

from ..errors import ParameterError, SuwaveWarning

__all__ = ["ZeroPhaseButterworth", "lowpass"]


@dataclass(frozen=True)
class ZeroPhaseButterworth:
    """A Butterworth low-pass of design order ``order`` run forward-backward.

    Parameters
    ----------
    order : int
        Design order (the paper's "12th order" is ``order=6``).
    cutoff_hz : float
        Design cutoff [Hz]; the forward-backward gain there is 0.5 (−6 dB).
    fs_hz : float
        Sampling rate [Hz]. ``cutoff_hz >= fs_hz / 2`` raises :class:`ParameterError`; a cutoff above
        0.35·fs warns (the digital design departs from the analogue shape near Nyquist).
    """

    order: int
    cutoff_hz: float
    fs_hz: float

    def __post_init__(self) -> None:
        if int(self.order) != self.order or self.order < 1:
            raise ParameterError(f"filter order {self.order}; expected a positive integer")
        if not (math.isfinite(self.fs_hz) and self.fs_hz > 0):
            raise ParameterError(f"sampling rate {self.fs_hz} Hz; expected a positive number")
        if not 0 < self.cutoff_hz < 0.5 * self.fs_hz:
            raise ParameterError(f"cutoff {self.cutoff_hz} Hz with sampling rate {self.fs_hz:.6g} Hz; expected "
                                 f"0 < cutoff < fs/2 = {0.5 * self.fs_hz:.6g} Hz", cutoff_hz=self.cutoff_hz,
                                 fs_hz=self.fs_hz)
        if self.cutoff_hz > 0.35 * self.fs_hz:
            warnings.warn(f"cutoff {self.cutoff_hz} Hz is {self.cutoff_hz / self.fs_hz:.2f}·fs (fs = "
                          f"{self.fs_hz:.6g} Hz): the sampling rate is too low for a clean low-pass at this "
                          "cutoff; expected cutoff <= 0.35·fs", SuwaveWarning, stacklevel=3)

    @property
    def sos(self) -> np.ndarray:
        """Second-order sections of the one-way design."""
        return signal.butter(int(self.order), self.cutoff_hz, btype="low", fs=self.fs_hz, output="sos")

    @property
    def effective_order(self) -> int:
        """Order of the forward-backward magnitude response (2 × design order)."""
        return 2 * int(self.order)

    @property
    def padlen(self) -> int:
        """Default odd-reflection padding at each end [samples] (scipy's rule for ``sosfiltfilt``)."""
        sos = self.sos
        return 3 * (2 * len(sos) + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum())))

    def gain(self, f_hz: np.ndarray | float) -> np.ndarray:
        """Forward-backward magnitude ``|H(f)|²`` at ``f_hz``."""
        _, h = signal.sosfreqz(self.sos, worN=np.atleast_1d(np.asarray(f_hz, float)), fs=self.fs_hz)
        return np.abs(h) ** 2

    @property
    def minus_6db_hz(self) -> float:
        """Frequency [Hz] where the forward-backward gain is 0.5 (−6 dB)."""
        return float(optimize.brentq(lambda f: self.gain(f)[0] - 0.5, 1e-6 * self.fs_hz, 0.4999 * self.fs_hz))

    def describe(self) -> dict[str, float]:
        """Design summary (for reports and JSON)."""
        return {"design_order": int(self.order), "effective_order": self.effective_order,
                "cutoff_hz": float(self.cutoff_hz), "minus_6db_hz": self.minus_6db_hz,
                "fs_hz": float(self.fs_hz), "padlen": self.padlen, "padtype": "odd"}

    def apply(self, x: np.ndarray, axis: int = -1) -> np.ndarray:
        """Filter ``x`` (NaN-separated finite runs one by one; NaNs kept)."""
        x = np.asarray(x, float)
        if x.ndim > 1:
            return np.apply_along_axis(self.apply, axis, x)
        out = np.full_like(x, np.nan)
        finite = np.isfinite(x)
        if not finite.any():
            return out
        edges = np.flatnonzero(np.diff(np.concatenate([[0], finite.astype(np.int8), [0]])))
        min_s = 3.0 / self.cutoff_hz
        for a, b in zip(edges[::2], edges[1::2]):
            seg = x[a:b]
            n = seg.size
            if n < 2:
                out[a:b] = seg
                continue
            pad = self.padlen
            if n <= pad:
                warnings.warn(f"record of {n} samples is too short for the filter's edge padding of {pad} "
                              f"samples; filtered with padding {n - 1} (edge values are unreliable)",
                              SuwaveWarning, stacklevel=2)
                pad = n - 1
            elif n / self.fs_hz < min_s:
                warnings.warn(f"record of {n / self.fs_hz:.4g} s is shorter than 3/cutoff = {min_s:.4g} s: "
                              "edge effects of the padding reach its middle", SuwaveWarning, stacklevel=2)
            out[a:b] = signal.sosfiltfilt(self.sos, seg, padtype="odd", padlen=pad)
        return out


def lowpass(x: np.ndarray, fs_hz: float, cutoff_hz: float = 8.0, order: int = 6) -> np.ndarray:
    """Zero-phase Butterworth low-pass of ``x`` sampled at ``fs_hz`` (docs/model.md §1.2 defaults)."""
    return ZeroPhaseButterworth(order, cutoff_hz, fs_hz).apply(x)
