"""Shared helpers of the benchmark scripts (not part of the package or the tests)."""

from __future__ import annotations

import importlib.util
import math
import os
import platform
import sys
import time
from pathlib import Path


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


def cpu(fn, repeat: int = 3) -> float:
    """Best CPU time of ``repeat`` calls (seconds): on a shared machine, waits are not our cost."""
    best = math.inf
    for _ in range(repeat):
        c = time.process_time()
        fn()
        best = min(best, time.process_time() - c)
    return best


def load_fe():
    """The independent finite-element reference of the tests (tests/fe_reference.py), as a module."""
    spec = importlib.util.spec_from_file_location("fe_reference", Path(__file__).resolve().parent.parent / "tests" / "fe_reference.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["fe_reference"] = mod
    spec.loader.exec_module(mod)
    return mod
