"""Output grids built from user values are bounded before anything is allocated (``--t-end 1e9``)."""

from __future__ import annotations

import pytest

from suwave_analysis.cli import main
from suwave_analysis.cli._common import MAX_OUTPUT_SAMPLES, check_output_samples
from suwave_analysis.errors import ParameterError
from suwave_analysis.kinds.registry import make_model
from suwave_analysis.models.takeoff import MAX_OUTPUT_SAMPLES as TAKEOFF_MAX


@pytest.mark.parametrize("kind, step_ms", [("thrust", "1"), ("takeoff", "1"), ("impact", "0.1")])
def test_huge_t_end_is_one_parameter_error(kind, step_ms, capsys):
    assert main(["simulate", kind, "--t-end", "1e9"]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --t-end 1e+09 s asks for "), err
    assert f"every {step_ms} ms" in lines[0] and f"the limit is {MAX_OUTPUT_SAMPLES:,} samples" in lines[0]


@pytest.mark.parametrize("kind", ["thrust", "takeoff", "impact"])
@pytest.mark.parametrize("t_end", ["-1", "0"])
def test_non_positive_t_end_is_one_parameter_error(kind, t_end, capsys):
    assert main(["simulate", kind, f"--t-end={t_end}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: --t-end {t_end} s: expected a duration > 0 s"]


def test_check_output_samples_counts_and_limits():
    assert check_output_samples("--t-end", 1.0, 1e-3) == 1001
    assert check_output_samples("--x", 0.999, 1e-3, limit=1000) == 1000
    with pytest.raises(ParameterError, match=r"--x 1 s asks for 1,001 output samples .*limit is 1,000 samples") as e:
        check_output_samples("--x", 1.0, 1e-3, limit=1000)
    assert e.value.option == "--x" and e.value.found == 1.0


def test_takeoff_model_bounds_its_default_grid():
    model = make_model("takeoff", ())
    with pytest.raises(ParameterError, match=f"the limit is {TAKEOFF_MAX:,}"):
        model.simulate(t_end=1e9)


def test_thrust_limit_is_inclusive(capsys):
    assert main(["simulate", "thrust", "--t-end", "999.999", "--json", "-"]) == 0
