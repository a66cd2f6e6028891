"""Signal processing: zero-phase filters, resampling and alignment, derivatives, smoothing, events.

One module per concept:

* :mod:`.filters` -- zero-phase Butterworth (docs/model.md §1.2), :class:`ZeroPhaseButterworth`, :func:`lowpass`.
* :mod:`.resample` -- onto a common time base, gaps kept as NaN.
* :mod:`.align` -- clock offset by cross-correlation with sub-sample refinement.
* :mod:`.derivatives` -- Savitzky–Golay differentiation.
* :mod:`.smoothing` -- Kalman + RTS smoother for velocities from noisy positions.
* :mod:`.events` -- typed :class:`Event` records with sub-sample timing (steps, onset, free fall,
  water entry, peak, zero crossing).

Questionable-but-recoverable conditions warn with :class:`SuwaveWarning`.
"""

from __future__ import annotations

from .align import LagEstimate, estimate_lag
from .derivatives import savgol_derivative, savgol_smooth
from .events import (Event, detect_free_fall, detect_onset, detect_peak, detect_steps, detect_water_entry,
                     detect_zero_crossing, robust_std)
from ..data import sampling_rate
from .filters import ZeroPhaseButterworth, lowpass
from .resample import common_time_base, resample, uniform_time_base
from .smoothing import rts_smooth
from ..errors import SuwaveWarning

__all__ = ["SuwaveWarning", "ZeroPhaseButterworth", "lowpass", "sampling_rate", "resample", "uniform_time_base",
           "common_time_base", "LagEstimate", "estimate_lag", "savgol_derivative", "savgol_smooth", "rts_smooth",
           "Event", "detect_steps", "detect_onset", "detect_free_fall", "detect_water_entry", "detect_peak",
           "detect_zero_crossing", "robust_std"]
