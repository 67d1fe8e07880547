"""A 10⁶-frequency steady response, streamed: CPU time and peak resident memory against the count.

    OPENBLAS_NUM_THREADS=1 python benchmarks/response_stream.py

spur-ch2 (default basis), STE at the mesh, every output; each block of frequencies is reduced to
the peak amplitude of every output and dropped, so the memory is that of one block.  Each count
runs in its own interpreter (``--child COUNT``) so that its peak resident set (getrusage's
ru_maxrss, the real memory, not only what Python allocates) is its own: the table shows the
process's resident set after imports, the drive build and one response at a single frequency, its peak while
streaming, and the difference against what holding the outputs of every frequency would take.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import machine

import drivedyn as dd
from drivedyn.study.runup import response_stream

BLOCK = 65536


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux


def child(count: int) -> None:
    drive = dd.Drive(dd.spur_pair_ch2())
    e = dd.STE("mesh", 1.0)
    drive.response(e, [0.5])  # warm-up: lazy imports and the modal solve count in the resident set before
    base = _rss_mb()
    peaks: dict[str, float] = {}
    c = time.process_time()
    for r in response_stream(drive, e, 0.01, 3.0, count, block=BLOCK):
        for k, v in r.outputs.items():
            peaks[k] = max(peaks.get(k, 0.0), float(np.abs(v).max()))
    t = time.process_time() - c
    print(json.dumps({"cpu_s": t, "base_mb": base, "peak_mb": _rss_mb(), "outputs": len(peaks), "dof": drive.dof}))


def main() -> None:
    if "--child" in sys.argv:
        child(int(sys.argv[-1]))
        return
    print(machine())
    print(f"spur-ch2, STE at the mesh, every output, frequencies 0.01 … 3 (dimensionless), blocks of {BLOCK}")
    print(f"{'frequencies':>12} {'CPU s':>8} {'µs / freq':>10} {'RSS before (MB)':>16} {'peak RSS (MB)':>14} {'growth (MB)':>12} {'held in full (MB)':>18}")
    for count in (10_000, 100_000, 1_000_000):
        res = subprocess.run([sys.executable, __file__, "--child", str(count)], check=True, capture_output=True, text=True)
        r = json.loads(res.stdout.strip().splitlines()[-1])
        full = 16 * r["outputs"] * count / 1e6  # complex128 per output and frequency
        print(f"{count:>12} {r['cpu_s']:>8.2f} {1e6 * r['cpu_s'] / count:>10.2f} {r['base_mb']:>16.1f} {r['peak_mb']:>14.1f} "
              f"{r['peak_mb'] - r['base_mb']:>12.1f} {full:>18.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
