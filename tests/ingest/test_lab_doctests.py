"""The docstring examples of the lab-ingest modules run (docs are tested code)."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["_csv", "timing", "sidecar", "campaign", "vicon", "accel", "thrust_stand", "matlab", "endaq"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(f"suwave_analysis.ingest.{name}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_examples_exist_where_promised():
    counts = {n: doctest.testmod(importlib.import_module(f"suwave_analysis.ingest.{n}")).attempted
              for n in ("_csv", "sidecar", "campaign")}
    assert all(c > 0 for c in counts.values()), counts
