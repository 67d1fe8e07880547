"""(c) A 10⁴-point two-parameter sweep (km × K8, 100 × 100) of the Chapter 2 drive, 30 modes:
serial against local processes against a local Dask cluster, in one run.

    python benchmarks/sweep_backends.py [--points-per-axis 100] [--workers 2]
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
from _timing import machine

from drivedyn import BasisSizes
from drivedyn.study.backends import grid_points, run_study
from drivedyn.study.batch import SystemSpec


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points-per-axis", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    n = args.points_per_axis
    spec = SystemSpec.of("spur-ch2", basis=BasisSizes(11, 9))  # first 30 frequencies to 5e-9
    km0 = spec.nominal("km")
    pts = grid_points(("km", "K8"), [np.linspace(0.05 * km0, 3 * km0, n), np.linspace(0.4, 1.8, n)])
    print(f"machine: {machine()}")
    print(f"spur-ch2, basis 11/9, {len(pts)} points x 30 modes, results written to netCDF")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for backend in ("serial", "processes", "dask"):
            t0, c0 = time.perf_counter(), time.process_time()
            k0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            ds = run_study(spec, ("km", "K8"), pts, Path(tmp) / f"{backend}.nc", count=30, backend=backend, workers=args.workers, progress=False)
            k1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            kids = (k1.ru_utime + k1.ru_stime) - (k0.ru_utime + k0.ru_stime)
            rows.append((backend, time.perf_counter() - t0, time.process_time() - c0, kids, int(ds["completed"].sum())))
            if backend == "serial":
                ref = ds
            else:
                assert np.array_equal(ds["frequency_hz"].values, ref["frequency_hz"].values)
    # worker cpu / wall = cores the study actually got (the machine may be shared)
    print(f"{'backend':<12} {'workers':>7} {'wall s':>8} {'main cpu s':>10} {'worker cpu s':>12} {'cores used':>10} {'ms/point':>9} {'speed-up':>9}")
    for backend, w, c, kids, done in rows:
        k = 1 if backend == "serial" else args.workers
        used = (c + kids) / w
        print(f"{backend:<12} {k:>7} {w:>8.1f} {c:>10.1f} {kids:>12.1f} {used:>10.2f} {w / done * 1e3:>9.2f} {rows[0][1] / w:>9.2f}")


if __name__ == "__main__":
    main()
