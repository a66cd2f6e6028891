"""Time alignment: step detection and the coarse grid search."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.signals.offset import detect_step, grid_offset, uniform_rate


def test_detect_step_on_a_sampled_and_a_ramped_command() -> None:
    t = np.arange(0, 2, 0.02)
    assert detect_step(t, np.where(t >= 0.7, 1.0, 0.0)) == pytest.approx(0.7)
    ramp = np.clip((t - 0.5) / 0.2, 0, 1)  # the middle of a ramp is interpolated
    assert detect_step(t, ramp) == pytest.approx(0.6, abs=1e-9)
    assert np.isnan(detect_step(t, np.ones_like(t)))


def test_grid_offset_finds_the_minimum_to_a_fraction_of_the_step() -> None:
    best = grid_offset(lambda x: (x - 0.4321) ** 2, 0.0, 1.0, 0.01, refine=2)
    assert best == pytest.approx(0.4321, abs=2e-4)
    assert np.isnan(grid_offset(lambda x: float("nan"), 0.0, 1.0, 0.1))
    with pytest.raises(ValueError):
        grid_offset(lambda x: x, 1.0, 0.0, 0.1)


def test_uniform_rate() -> None:
    assert uniform_rate(np.arange(0, 1, 0.002)) == pytest.approx(500.0)
    assert np.isnan(uniform_rate(np.array([1.0])))


def test_detect_step_takes_the_first_step_of_a_multi_step_test() -> None:
    t = np.arange(0, 20, 0.125)  # 8 Hz, as an RCbenchmark steps script
    u = 1000e-6 + 100e-6 * np.floor(np.clip(t - 2.0, 0, None) / 3.0 + (t >= 2.0))
    assert detect_step(t, u) == pytest.approx(2.0)
