"""``suwave sweep --points`` is bounded: a huge value is a usage error (exit 2) naming the maximum."""

import pytest

from suwave_analysis.cli import main
from suwave_analysis.cli.sweep import MAX_IMPACT_POINTS, MAX_TAKEOFF_POINTS


@pytest.mark.parametrize("sub, limit", [("takeoff", MAX_TAKEOFF_POINTS), ("impact", MAX_IMPACT_POINTS)])
@pytest.mark.parametrize("excess", [1, 10**12])
def test_points_above_the_maximum_is_a_usage_error(capsys, sub, limit, excess):
    assert main(["sweep", sub, "--points", str(limit + excess)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # refused before any simulation
    assert "--points" in captured.err and str(limit) in captured.err


@pytest.mark.parametrize("sub", ["takeoff", "impact"])
def test_help_shows_the_range(capsys, sub):
    assert main(["sweep", sub, "--help"]) == 0
    limit = MAX_TAKEOFF_POINTS if sub == "takeoff" else MAX_IMPACT_POINTS
    assert f"x<={limit}" in capsys.readouterr().out


def test_points_at_the_lower_bound_still_run(capsys):
    assert main(["sweep", "impact", "--points", "1", "--json", "-"]) == 0
    assert '"velocity_mps": 2.0' in capsys.readouterr().out
