"""Shared fixtures: where the real public logs are, and deterministic seeds."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from realdata import REAL_LOGS, ROOT, real_log  # noqa: F401  (import these from realdata in test modules)

# Tests are deterministic: hypothesis draws the same examples on every run (and CI has no example database).
settings.register_profile("suwave", derandomize=True, database=None, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("suwave")

# The CLI's heartbeat (suwave_analysis.progress) would add "suwave X: N s, ..." lines to the stderr that tests
# compare line by line on a loaded machine; tests/test_cli_behaviour.py tests it on its own stream.
os.environ.setdefault("SUWAVE_PROGRESS", "0")


@pytest.fixture(scope="session")
def real_logs() -> Path:
    """``../shared/real_logs`` (or ``$SUWAVE_REAL_LOGS``); the test is skipped when it is absent."""
    if not REAL_LOGS.is_dir():
        pytest.skip(f"real logs not present at {REAL_LOGS}")
    return REAL_LOGS


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
