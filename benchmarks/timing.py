"""Timing helper shared by the benchmark scripts."""

from __future__ import annotations

import statistics
import time

__all__ = ["median_time"]


def median_time(fn, repeat: int, number: int) -> float:
    """Median over ``repeat`` rounds of the mean seconds per call of ``fn`` (``number`` calls a round)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)
