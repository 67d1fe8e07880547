"""Shared helpers of the benchmark scripts (not part of the package or the tests)."""

from __future__ import annotations

import os
import platform
import time


def best_of(fn, repeat: int = 5) -> tuple[float, float]:
    """(best wall time, its CPU time) over ``repeat`` calls, in seconds.

    CPU time is reported too because the machine may be shared: wall time then includes waits.
    """
    best = (float("inf"), float("inf"))
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        w, c = time.perf_counter() - t0, time.process_time() - c0
        if w < best[0]:
            best = (w, c)
    return best


def machine() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    blas = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, OPENBLAS_NUM_THREADS={blas}, load {load:.1f}"
