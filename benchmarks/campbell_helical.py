"""(b) A 1000-speed Campbell diagram of the Chapter 3 helical drive, 20 modes (inertial model).

    python benchmarks/campbell_helical.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/campbell_helical.py

Times drivedyn.study.campbell.campbell (Ritz-projected batches, tracking, critical speeds) and the
plain batched first-order solve of drivedyn.study.batch (speed as a swept parameter, energies, no
tracking), on the smallest basis that converges the 20 modes at Ω = 1 to 1e-6.
"""

from __future__ import annotations

import numpy as np
from _timing import best_of, machine

from drivedyn import BasisSizes, Drive, helical_pair_ch3
from drivedyn.study.batch import ParametricModel, SystemSpec

COUNT, SPEEDS = 20, np.linspace(0.0, 2.0, 1000)


def main() -> None:
    system = helical_pair_ch3()
    ref = Drive(system, BasisSizes(24, 20)).modes(COUNT, 1.0).frequencies_dimensionless
    for b, t in [(8, 8), (10, 10), (10, 12), (12, 12), (14, 12), (14, 14)]:
        err = np.max(np.abs(Drive(system, BasisSizes(b, t)).modes(COUNT, 1.0).frequencies_dimensionless[1:] / ref[1:] - 1))
        if err <= 1e-6:
            break
    basis = BasisSizes(b, t)
    drive = Drive(system, basis)
    print(f"machine: {machine()}")
    print(f"helical-ch3 inertial, basis {b}/{t} ({drive.dof} dof), max rel error at Ω = 1: {err:.1e}")
    rows = []
    try:
        from drivedyn.study.campbell import campbell

        rows.append(("study.campbell (tracking, criticals)", best_of(lambda: campbell(drive, SPEEDS, COUNT), 2)))
    except ImportError:
        print("drivedyn.study.campbell not available")
    pm = ParametricModel(SystemSpec.of("helical-ch3", basis=basis), ("speed",))
    rows.append(("study.batch, speed swept", best_of(lambda: pm.solve(SPEEDS[:, None], COUNT), 2)))
    rows.append(("study.batch, no energies", best_of(lambda: pm.solve(SPEEDS[:, None], COUNT, energies=False), 2)))
    print(f"{'1000 speeds x 20 modes':<40} {'wall s':>8} {'cpu s':>8} {'ms/speed':>9}")
    for label, (w, c) in rows:
        print(f"{label:<40} {w:>8.2f} {c:>8.2f} {w:>9.2f}")


if __name__ == "__main__":
    main()
