"""Headline timings of the issues, side by side in one run: a nominal Chapter 2 solve and
200-speed Campbell diagrams of the Chapter 3 drive in both formulations.

    OPENBLAS_NUM_THREADS=1 python benchmarks/headline.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import best_of, machine

import drivedyn as dd
from drivedyn.study.campbell import campbell


def main() -> None:
    print(machine())
    spur = dd.spur_pair_ch2()
    wall, cpu = best_of(lambda: dd.Drive(spur).modes(30), repeat=20)
    drive = dd.Drive(spur)
    print(f"spur-ch2, default basis {drive.basis.bending}/{drive.basis.torsion} ({drive.dof} dof), build + 30 modes: "
          f"{1e3 * wall:.1f} ms wall, {1e3 * cpu:.1f} ms cpu")  # fmt: skip
    wall, cpu = best_of(lambda: drive.modes(30), repeat=20)
    print(f"spur-ch2, 30 modes with the drive built: {1e3 * wall:.1f} ms wall")
    for form in ("inertial", "dissertation"):
        helical = dd.Drive(dd.helical_pair_ch3(), formulation=form)
        for n in (200, 1000):
            speeds = np.linspace(0.0, 2.0, n)
            wall, cpu = best_of(lambda d=helical, s=speeds: campbell(d, s, 20), repeat=3)
            print(f"helical-ch3 {form}: {n}-speed Campbell of 20 modes (energies, whirl, tracking, critical speeds): "
                  f"{wall:.2f} s wall, {cpu:.2f} s cpu")  # fmt: skip


if __name__ == "__main__":
    main()
