"""The honest verdict (issue 13 item 3) on the toy problem of test_diagnose_engine: clean, explained,
partly explained (something remains, and where) and unexplained (never silent)."""

from __future__ import annotations

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.core import run_diagnosis
from suwave_analysis.compare.diagnose.verdict import STATUSES

from test_diagnose_engine import CANDS, TRUE, T, _build, _data, predict


def _findings(fit, problem):
    """One finding per 0.25 s window of the residual (as compare.locate reports them)."""
    r = problem.residual(fit.values)
    out = []
    for a in np.arange(0.0, 2.0, 0.25):
        sel = (T >= a) & (T < a + 0.25)
        ratio = float(np.sqrt(np.mean(r[sel] ** 2)))
        out.append({"trial": "toy", "phase": "window", "t_start_s": float(a), "t_end_s": float(a + 0.25),
                    "channel": "thrust", "ratio": ratio, "significant": ratio > 1.5})
    return out


def test_clean_data_has_status_clean():
    rep = run_diagnosis(_build(_data(0)), CANDS, model="toy", findings=_findings)
    d = rep.to_dict()
    assert d["status"] == "clean" and d["verdict"]["status"] == "clean"
    assert d["remaining_over_noise"] == pytest.approx(1.0, abs=0.1)
    assert d["verdict"]["missing_effect"] is None


def test_named_effect_is_explained():
    truth = dict(TRUE, **{"sag.k": 0.04})
    y = _data(3) + predict(truth, ("sag",)) - predict(TRUE, ())
    d = run_diagnosis(_build(y), CANDS, model="toy", findings=_findings).to_dict()
    assert d["verdict"]["missing_effect"] == "sag"
    assert d["status"] == "explained" and d["remaining_over_noise"] <= 1.3


def test_what_remains_after_the_best_effect_is_located():
    # a sag (in the catalogue) plus a burst at 1.5-1.75 s that no candidate explains
    truth = dict(TRUE, **{"sag.k": 0.04})
    burst = 0.12 * np.sin(2 * np.pi * 41.0 * T) * ((T >= 1.5) & (T < 1.75))
    y = _data(4) + predict(truth, ("sag",)) - predict(TRUE, ()) + burst
    d = run_diagnosis(_build(y), CANDS, model="toy", findings=_findings).to_dict()
    v = d["verdict"]
    assert v["missing_effect"] == "sag"
    assert d["status"] == "partly_explained" and d["remaining_over_noise"] > 1.3
    assert v["where"] and v["where"][0]["t_start_s"] == pytest.approx(1.5)
    assert "partly explained" in v["explanation"].lower()


def test_a_residual_nothing_explains_is_an_unexplained_verdict():
    burst = 0.15 * np.sin(2 * np.pi * 41.0 * T) * ((T >= 0.5) & (T < 0.75))
    d = run_diagnosis(_build(_data(5) + burst), CANDS, model="toy", findings=_findings).to_dict()
    v = d["verdict"]
    assert v["missing_effect"] is None
    assert d["status"] == "unexplained" and d["remaining_over_noise"] > 1.5
    assert v["where"][0]["t_start_s"] == pytest.approx(0.5)
    assert v["summary"].startswith("unexplained residual") and "0.500-0.750 s" in v["summary"]
    assert d["status"] in STATUSES
