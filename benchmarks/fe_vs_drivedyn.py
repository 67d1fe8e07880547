"""(a) drivedyn against an independent fine Hermite finite-element model of the Chapter 2 drive,
at equal accuracy: relative error of the first 30 frequencies ≤ 1e-6.

    python benchmarks/fe_vs_drivedyn.py            # default BLAS threads
    OPENBLAS_NUM_THREADS=1 python benchmarks/fe_vs_drivedyn.py

The FE model is tests/fe_reference.py (Hermite-cubic bending, quadratic torsion, sparse
shift-invert Lanczos), imported by path.  The reference frequencies are drivedyn's at a large
basis; each model gets the smallest discretisation that meets 1e-6 on all 30.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from _timing import best_of, load_fe, machine

from drivedyn import BasisSizes, Drive, spur_pair_ch2
from drivedyn.study.batch import ParametricModel, SystemSpec

HERE = Path(__file__).resolve().parent
COUNT, TOL = 30, 1e-6


def main() -> None:
    fe = load_fe()
    system = spur_pair_ch2()
    ref = Drive(system, BasisSizes(30, 26)).modes(COUNT).frequencies_dimensionless
    print(f"machine: {machine()}")
    print("reference: drivedyn basis 30/26; independent check vs Romberg-extrapolated FE: ", end="")
    w_fe, err = fe.fe_static(fe.from_drive_system(system), COUNT)[:2]
    print(f"max rel diff {np.max(np.abs(w_fe[1:] / ref[1:] - 1)):.1e} (FE error estimate {err[1:].max():.1e})")

    def rel(w):
        return np.max(np.abs(w[1:] / ref[1:] - 1))

    # drivedyn: smallest basis meeting the tolerance
    for b, t in [(8, 6), (9, 7), (10, 8), (10, 9), (11, 9), (12, 10)]:
        e = rel(Drive(system, BasisSizes(b, t)).modes(COUNT).frequencies_dimensionless)
        if e <= TOL:
            break
    basis = BasisSizes(b, t)
    dd_build = best_of(lambda: Drive(system, basis).modes(COUNT), 5)
    d = Drive(system, basis)
    dd_solve = best_of(lambda: d.modes(COUNT), 10)
    pm = ParametricModel(SystemSpec.of("spur-ch2", basis=basis), ("km",))
    pts = np.linspace(40.0, 54.0, 256)[:, None]
    batch = best_of(lambda: pm.solve(pts, COUNT), 3)
    print(f"drivedyn basis {b}/{t}: {d.dof} dof, max rel error {e:.1e}")

    # FE: smallest mesh density (elements per unit length) meeting the tolerance, no extrapolation
    rs = fe.from_drive_system(system)
    for density in (20, 30, 45, 60, 90, 120, 180, 240, 360):
        model = fe.FEModel(rs, float(density), 1)
        w, _ = fe.static_modes(model, COUNT, vectors=False)
        if rel(w) <= TOL:
            break
    fe_err = rel(w)
    fe_build = best_of(lambda: fe.static_modes(fe.FEModel(rs, float(density), 1), COUNT, vectors=True), 3)
    fe_solve = best_of(lambda: fe.static_modes(model, COUNT, vectors=True), 3)
    print(f"FE density {density}/length: {model.n} dof, max rel error {fe_err:.1e}")
    print()
    print(f"{'time per solve (30 modes, shapes)':<44} {'wall ms':>9} {'cpu ms':>9} {'FE / this':>10}")
    rows = [
        ("FE: assemble + solve", fe_build, 1),
        ("FE: solve (matrices reused)", fe_solve, 1),
        ("drivedyn: build Drive + modes", dd_build, 1),
        ("drivedyn: Drive.modes (matrices reused)", dd_solve, 1),
        ("drivedyn: batched sweep, per point", batch, len(pts)),
    ]
    for label, (wt, ct), n in rows:
        print(f"{label:<44} {wt / n * 1e3:>9.2f} {ct / n * 1e3:>9.2f} {fe_solve[0] / (wt / n):>10.1f}")


if __name__ == "__main__":
    main()
