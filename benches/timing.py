"""Timing helper of the benchmark scripts."""

from __future__ import annotations

import time


def best(f, repeats: int = 5) -> float:
    """The shortest of `repeats` wall-clock times of `f()`, in seconds."""
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return min(out)
