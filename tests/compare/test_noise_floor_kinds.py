"""The noise floor is right on every measurement kind (issue 13 item 3): white noise of a known sigma,
written in each real format, is read back at that sigma, per channel unit (a takeoff from ROS 2 pose
topics has positions in m and pitch angles in rad, which are never mixed into one floor)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from suwave_analysis.compare.diagnose.adapters import ProblemView
from suwave_analysis.compare.problem import ComparisonProblem, load_trials_for
from suwave_analysis.kinds.registry import make_model as resolve_model
from suwave_analysis.synth import make_campaign
from suwave_analysis.synth.sensors import Noise

MOCAP, ACCEL_G, THRUST = 0.5e-3, 0.02, 0.02
WHITE = replace(Noise.preset("none"), mocap_m=MOCAP, accel_g=ACCEL_G, thrust_N=THRUST)

# (kind, synth settings, expected floors per unit): the synthetic MCAP bridge publishes poses with
# 0.6 x the marker noise on positions and 4 x it (rad per m) on the pitch angles (synth.campaign)
CASES = {
    "vicon": ("takeoff", {"takeoff_format": "vicon"}, {"m": MOCAP}),
    "mcap": ("takeoff", {"takeoff_format": "mcap"}, {"m": 0.6 * MOCAP, "rad": 4.0 * MOCAP}),
    "accel": ("impact", {}, {"m/s^2": ACCEL_G * 9.80665}),
    "stand_1kHz": ("thrust", {"thrust_format": "plain"}, {"N": THRUST}),
    "stand_rcbenchmark": ("thrust", {"thrust_format": "rcbenchmark"}, {"N": THRUST}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_white_noise_of_known_sigma_is_the_noise_floor(case, tmp_path):
    kind, settings, expected = CASES[case]
    make_campaign(tmp_path, kind, 2, seed=11, noise=WHITE, **settings)
    view = ProblemView(ComparisonProblem(load_trials_for([tmp_path], kind), resolve_model(kind), []))
    assert set(view.noise_floors) == set(expected)
    for unit, sigma in expected.items():
        assert view.noise_floors[unit] == pytest.approx(sigma, rel=0.15), unit
    first = next(iter(expected))
    assert view.unit == first and view.noise_rms == view.noise_floors[first]
