"""Time alignment: the coarse grid search of an offset, the sampling rate."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.signals.offset import grid_offset, uniform_rate


def test_grid_offset_finds_the_minimum_to_a_fraction_of_the_step() -> None:
    best = grid_offset(lambda x: (x - 0.4321) ** 2, 0.0, 1.0, 0.01, refine=2)
    assert best == pytest.approx(0.4321, abs=2e-4)
    assert np.isnan(grid_offset(lambda x: float("nan"), 0.0, 1.0, 0.1))
    with pytest.raises(ValueError):
        grid_offset(lambda x: x, 1.0, 0.0, 0.1)


def test_uniform_rate() -> None:
    assert uniform_rate(np.arange(0, 1, 0.002)) == pytest.approx(500.0)
    assert np.isnan(uniform_rate(np.array([1.0])))
