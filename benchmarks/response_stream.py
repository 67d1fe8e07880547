"""A 10⁶-frequency steady response, streamed: CPU time and peak traced memory against the count.

    OPENBLAS_NUM_THREADS=1 python benchmarks/response_stream.py

spur-ch2 (default basis), STE at the mesh, every output; each block of frequencies is reduced to
the peak amplitude of every output and dropped, so the peak memory is that of one block.
"""

from __future__ import annotations

import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine

import drivedyn as dd
from drivedyn.study.runup import response_stream


def run(drive, count: int, block: int) -> tuple[float, int, dict]:
    e = dd.STE("mesh", 1.0)
    peaks: dict[str, float] = {}
    tracemalloc.start()
    c = time.process_time()
    for r in response_stream(drive, e, 0.01, 3.0, count, block=block):
        for k, v in r.outputs.items():
            peaks[k] = max(peaks.get(k, 0.0), float(np.abs(v).max()))
    t = time.process_time() - c
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return t, peak, peaks


def main() -> None:
    print(machine())
    drive = dd.Drive(dd.spur_pair_ch2())
    n_out = len(drive.response(dd.STE("mesh", 1.0), [0.5]).outputs)
    print(f"spur-ch2, {drive.dof} dof, {n_out} outputs, frequencies 0.01 … 3 (dimensionless), blocks of 65536")
    print(f"{'frequencies':>12} {'CPU s':>8} {'µs / frequency':>15} {'peak traced MB':>15} {'held in full (MB)':>18}")
    for count in (10_000, 100_000, 1_000_000):
        t, peak, _ = run(drive, count, 65536)
        print(f"{count:>12} {t:>8.2f} {1e6 * t / count:>15.2f} {peak / 1e6:>15.1f} {16 * n_out * count / 1e6:>18.1f}")


if __name__ == "__main__":
    main()
