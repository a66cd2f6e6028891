"""Timing shared by the benchmark scripts."""

from __future__ import annotations

import time
from typing import Any, Callable


def best_of(fn: Callable[[], Any], n: int = 3, *, warmup: bool = False) -> float:
    """Best of ``n`` wall times [s] (like timeit: on a shared machine the minimum is the least disturbed
    figure); ``warmup`` runs ``fn`` once first, untimed (imports, caches)."""
    if warmup:
        fn()
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
