"""``fit thrust`` and ``compare`` take the command time and the tare window of a stand log the same way."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from suwave_analysis.compare.problem import ComparisonProblem
from suwave_analysis.data import Table
from suwave_analysis.errors import FitError
from suwave_analysis.fit.thrust import fit_thrust
from suwave_analysis.kinds.thrust import COMMAND_COLUMNS, command_times, tare_window, thrust_table
from suwave_analysis.models.thrust import thrust_step

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "compare"))
from compare_fakes import make_trial  # noqa: E402


def _stand(name: str, t_cmd: float, fs: float, columns: dict[str, np.ndarray] | None = None, seed: int = 3,
           config: dict | None = None):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 3.0, 1.0 / fs)
    y = thrust_step(t - t_cmd, 8.5, 0.1, 0.05) + 0.2 + 0.02 * rng.standard_normal(t.size)
    cols = {"thrust": y, **{k: v(t) for k, v in (columns or {}).items()}}
    units = {k: ("s" if k == "esc" else "1" if k == "command" else "N") for k in cols}
    return make_trial(name, "thrust", {"thrust": Table("thrust", t, cols, units)}, config)


def test_command_column_order_and_midpoint() -> None:
    assert COMMAND_COLUMNS == ("command", "esc")
    # both columns: the command column decides (here it steps 0.2 s before the ESC echo)
    trial = _stand("both", 0.5, 1000.0, {"command": lambda t: (t >= 0.5) * 1.0,
                                         "esc": lambda t: np.where(t >= 0.7, 2000e-6, 1000e-6)})
    tab, _, _, rows = thrust_table(trial)
    cmd = command_times(trial, tab, rows)
    assert cmd.source == "command" and cmd.times_s == (pytest.approx(0.4995),) and cmd.resolution_s == (
        pytest.approx(0.001),)
    # a ramp is not a step: the kind says so (the fit refuses, the comparison estimates)
    ramp = _stand("ramp", 0.5, 1000.0, {"esc": lambda t: 1000e-6 + 1000e-6 * np.clip(t - 0.5, 0, 1)})
    tab, _, _, rows = thrust_table(ramp)
    with pytest.raises(FitError, match="no throttle step found in column 'esc'"):
        command_times(ramp, tab, rows)


@pytest.mark.parametrize("fs", [1000.0, 10.0])
def test_fit_and_compare_agree_on_command_time_and_tare_window(fs: float) -> None:
    trial = _stand("s", 1.0, fs, {"esc": lambda t: np.where(t >= 1.0, 2000e-6, 1000e-6)})
    step = fit_thrust([trial], pooled=False, cutoff_hz=min(8.0, 0.3 * fs)).logs[0]
    m = ComparisonProblem([trial], "thrust").measurements[0]
    assert m.nuisance["t_cmd"].value == step.t_command_s
    assert m.nuisance["t_cmd"].source == "esc column" and step.command_source == "esc"
    assert m.tare_s == tare_window(np.asarray(trial.recording.tables["thrust"].t_s)) == pytest.approx(max(0.3, 5.0 / fs))
    # the tare is the mean over that window before the command in both
    assert m.nuisance["tare"].value == pytest.approx(step.tare_N, rel=1e-12)
