"""The diagnosis' fit pool (``compare.diagnose.pool``): results in order, errors where the serial code raises
them, the ``SUWAVE_WORKERS`` opt-out, and the same diagnosis with 1 and 2 workers (toy engine and a real
thrust campaign); plus the fast value resolution of ``Parameters.valuesdict_with``."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from suwave_analysis.compare.diagnose.core import run_diagnosis
from suwave_analysis.compare.diagnose.pool import WORKERS_ENV, FitPool, default_workers, pool_map
from suwave_analysis.compare.diagnose.threads import one_blas_thread
from suwave_analysis.errors import FitError, ParameterError
from suwave_analysis.models.params import Parameter, Parameters
from suwave_analysis.units import Quantity

from test_diagnose_engine import CANDS, TRUE, _build, _data, predict


def _strip(o):
    if isinstance(o, dict):
        return {k: _strip(v) for k, v in o.items() if k != "seconds"}
    if isinstance(o, list):
        return [_strip(v) for v in o]
    return o


def _same_report(a, b) -> bool:
    return json.dumps(_strip(a.to_dict()), default=str, sort_keys=True) == \
        json.dumps(_strip(b.to_dict()), default=str, sort_keys=True)


def test_pool_map_keeps_the_order_and_runs_in_workers():
    tasks = [lambda i=i: (i * i, os.getpid()) for i in range(5)]
    out = pool_map(tasks, workers=2)
    assert [v[0] for ok, v in out] == [0, 1, 4, 9, 16]
    assert all(ok for ok, _ in out)
    assert {v[1] for _, v in out} != {os.getpid()}  # forked workers did the work
    serial = pool_map(tasks, workers=1)
    assert [v[0] for _, v in serial] == [0, 1, 4, 9, 16]
    assert {v[1] for _, v in serial} == {os.getpid()}


def _boom():
    raise FitError("no convergence")


@pytest.mark.parametrize("workers", [1, 2])
def test_a_task_error_is_raised_where_its_result_is_asked_for(workers):
    with FitPool([lambda: 1, _boom, lambda: 3], workers) as pool:
        assert pool.result(0) == 1
        with pytest.raises(FitError, match="no convergence"):
            pool.result(1)
        assert pool.result(2) == 3
    ok, err = pool_map([_boom], workers)[0]
    assert not ok and isinstance(err, FitError)


def test_an_unpicklable_result_is_computed_here():
    # a lambda cannot travel back from a worker: the task runs again in this process
    out = pool_map([lambda: (lambda: 7), lambda: 2], workers=2)
    assert out[0][0] and out[0][1]() == 7 and out[1] == (True, 2)


def test_skipped_tasks_are_dropped(tmp_path):
    marker = tmp_path / "ran"

    def slow():
        import time

        time.sleep(30)
        marker.write_text("x")

    with FitPool([lambda: 1, slow, slow, slow], 2) as pool:
        assert pool.result(0) == 1
        for i in (1, 2, 3):
            pool.cancel(i)
    assert not marker.exists()  # the running ones were stopped, not waited for


def test_workers_from_the_environment(monkeypatch):
    monkeypatch.setenv(WORKERS_ENV, "1")
    assert default_workers() == 1
    monkeypatch.setenv(WORKERS_ENV, "3")
    assert default_workers() == 3
    monkeypatch.delenv(WORKERS_ENV)
    assert default_workers() == min(2, os.cpu_count() or 1)
    monkeypatch.setenv(WORKERS_ENV, "two")
    with pytest.raises(ParameterError, match="SUWAVE_WORKERS='two'.*positive integer"):
        default_workers()


def test_one_blas_thread_limits_and_restores():
    from threadpoolctl import threadpool_info

    before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    @one_blas_thread
    def inside():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    assert all(n == 1 for n in inside())
    assert [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"] == before


@pytest.mark.parametrize("seed", [3, 11])
def test_toy_diagnosis_is_the_same_with_one_and_two_workers(seed):
    truth = dict(TRUE, **{"sag.k": 0.04})
    y = _data(seed) + predict(truth, ("sag",)) - predict(TRUE, ())
    reports = [run_diagnosis(_build(y), CANDS, model="toy", workers=w) for w in (1, 2)]
    assert reports[0].verdict_effect == "sag"
    assert _same_report(*reports)


def test_thrust_campaign_diagnosis_is_the_same_with_one_and_two_workers(tmp_path):
    from suwave_analysis.compare.diagnose import diagnose
    from suwave_analysis.compare.problem import load_trials_for
    from suwave_analysis.synth import make_campaign

    make_campaign(tmp_path / "camp", "thrust", 2, seed=5, noise="low", hidden_effect="battery_sag")
    trials = load_trials_for([tmp_path / "camp"], "thrust")
    one = diagnose(trials, model="thrust", workers=1)
    two = diagnose(trials, model="thrust", workers=2)
    assert one.verdict_effect == "battery_sag"
    assert _same_report(one, two)


def test_valuesdict_with_matches_update_values():
    ps = Parameters([Parameter("L", 0.34, "m", 0.0, 1.0), Parameter("k", 2.0, "1", -5.0, 5.0),
                     Parameter("n", 3.0, "1", 0.0, 10.0)])
    for values in ({"L": 0.5}, {"k": np.float64(-1.5), "n": 4}, {"L": Quantity(340.0, "mm")}, {}):
        assert ps.valuesdict_with(values) == ps.copy().update_values(values).valuesdict()
    assert ps.valuesdict()["L"] == 0.34  # unchanged
    for bad in ({"L": 1.5}, {"k": math.nan}, {"x": 1.0}, {"L": "a"}, {"L": Quantity(2.0, "s")}):
        with pytest.raises(Exception) as fast:
            ps.valuesdict_with(bad)
        with pytest.raises(Exception) as slow:
            ps.copy().update_values(bad)
        assert type(fast.value) is type(slow.value) and str(fast.value) == str(slow.value)
