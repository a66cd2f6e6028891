"""A reduced, seeded version of the acceptance matrix (benchmarks/bench_diagnose_matrix.py): synthetic
stand campaigns in the real file formats with one hidden effect each (catalogue and test-only), and
clean ones, diagnosed in the default configuration; the top verdict must name the effect (or, for a
test-only effect, a discovered term must explain it), and clean campaigns must be ``clean``."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_diagnose_matrix as M  # noqa: E402


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("matrix")


THRUST = [
    M.Case("thrust", "clean", None, seed=901),
    M.Case("thrust", "clean", None, seed=902),
    M.Case("thrust", "battery_sag", ("battery_sag", {"k_sag": 0.027}), expect="battery_sag", seed=903),
    M.Case("thrust", "slew_limit", ("slew_limit", {"t_ramp": 0.06}), expect="slew_limit", seed=904),
    M.Case("thrust", "stand_23hz", M.StandResonance23(g=0.4), expect_signal=("resonance 2",),
           expect_names=("loadcell_resonance",), seed=906),
    M.Case("thrust", "inflow_overshoot", M.InflowOvershoot(a=0.08), expect_signal=("lag", "d2T"),
           expect_names=("prop_wash",), seed=907),
]


@pytest.mark.slow
@pytest.mark.parametrize("case", THRUST, ids=lambda c: f"{c.label}-{c.seed}")
def test_thrust_matrix(case, workdir):
    row = M.run_case(case, workdir)
    assert row["right"], row
    if case.hidden is not None:  # the error after the named (or discovered) effect, against the truth refitted
        assert row["after_over_floor"] <= 1.2, row


@pytest.mark.slow
def test_observationally_equivalent_effects_are_reported_tied(workdir):
    # a first-order load-cell lag on a first-order rotor IS a second-order response (time constants tau and
    # tau_s): no data can tell them apart, so the strict top verdict is a coin toss and the diagnosis must
    # say it cannot separate them (the other name tied, confidence below 1)
    case = M.Case("thrust", "loadcell_lowpass", ("loadcell_lowpass", {"tau_s": 0.03}), expect="loadcell_lowpass",
                  seed=905)
    row = M.run_case(case, workdir)
    pair = {"loadcell_lowpass", "second_order"}
    assert row["verdict"] in pair and pair - {row["verdict"]} <= set(row["tied_with"]), row
    assert row["confidence"] < 1.0 and row["after_over_noise"] <= 1.2, row


def test_summary_counts():
    rows = [{"kind": "thrust", "label": "clean", "right": True, "after_over_floor": 1.0, "seconds": 1.0},
            {"kind": "thrust", "label": "battery_sag", "right": True, "after_over_floor": 1.05, "seconds": 2.0},
            {"kind": "thrust", "label": "slew_limit", "right": False, "after_over_floor": 1.5, "seconds": 3.0}]
    s = M.summarise(rows)["thrust"]
    assert s["fraction_right"] == 0.5 and s["false_positives"] == 0 and s["clean"] == 1
    assert s["median_after_over_truth_floor"] == 1.05
