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


def write_report(name: str, text: str, argv) -> None:
    """Print a benchmark's report section and, unless --no-write is in `argv`, write it to
    benches/out/<name>.md (the section RESULTS.md is rewritten from)."""
    from pathlib import Path

    print(text)
    if "--no-write" not in argv:
        out = Path(__file__).parent / "out"
        out.mkdir(exist_ok=True)
        (out / f"{name}.md").write_text(text)
