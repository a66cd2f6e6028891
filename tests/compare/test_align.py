"""Time alignment: the coarse grid search of an offset, the sampling rate."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.data import median_step, sampling_rate
from suwave_analysis.errors import ParameterError
from suwave_analysis.signals.offset import grid_offset


def test_grid_offset_finds_the_minimum_to_a_fraction_of_the_step() -> None:
    best = grid_offset(lambda x: (x - 0.4321) ** 2, 0.0, 1.0, 0.01, refine=2)
    assert best == pytest.approx(0.4321, abs=2e-4)
    assert np.isnan(grid_offset(lambda x: float("nan"), 0.0, 1.0, 0.1))
    with pytest.raises(ValueError):
        grid_offset(lambda x: x, 1.0, 0.0, 0.1)


def test_sampling_rate() -> None:
    assert sampling_rate(np.arange(0, 1, 0.002)) == pytest.approx(500.0)
    assert np.isnan(sampling_rate(np.array([1.0])))
    with pytest.raises(ParameterError, match="fewer than two increasing"):
        sampling_rate(np.array([1.0, 1.0]), required=True)
    # repeated and backward time stamps do not count (one rule for every caller)
    assert median_step(np.array([0.0, 0.01, 0.01, 0.02, 0.015, 0.03])) == pytest.approx(0.01)
