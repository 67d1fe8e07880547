"""Per-point cost of a batched Chapter 2 solve: 30 modes converged to 1e-8, nominal geometry.

    python benchmarks/batch_spur.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/batch_spur.py

Basis 11/9 converges the first 30 frequencies to 5e-9 (checked here against basis 30/26).  Rows:
a loop of Drive.modes, and ParametricModel.solve over km × K8 points (eigen-methods 'stack' and
'subset'; BLAS limited to one thread inside the solve, or left as the environment sets it).
"""

from __future__ import annotations

import numpy as np
from _timing import best_of, machine

from drivedyn import BasisSizes, Drive, spur_pair_ch2
from drivedyn.study.batch import ParametricModel, SystemSpec

BASIS = BasisSizes(11, 9)


def main() -> None:
    system = spur_pair_ch2()
    ref = Drive(system, BasisSizes(30, 26)).modes(30).frequencies_dimensionless
    d = Drive(system, BASIS)
    err = np.max(np.abs(d.modes(30).frequencies_dimensionless[1:] / ref[1:] - 1))
    print(f"machine: {machine()}")
    print(f"spur-ch2 basis 11/9 ({d.dof} dof): max rel error of 30 frequencies {err:.1e}")
    spec = SystemSpec.of("spur-ch2", basis=BASIS)
    pm = ParametricModel(spec, ("km", "K8"))
    km0 = spec.nominal("km")
    n = 512
    pts = np.column_stack([np.linspace(0.5 * km0, 2 * km0, n), np.linspace(0.8, 1.8, n)])
    res = pm.solve(pts[:4], 30)
    for i in range(4):  # the batch reproduces a fresh Drive at its points
        f = spec.drive({"km": pts[i, 0], "K8": pts[i, 1]}).modes(30).frequencies_dimensionless
        assert np.allclose(res.frequencies_dimensionless[i], f, rtol=1e-10)
    rows = [("Drive.modes loop (matrices built once)", best_of(lambda: [d.modes(30) for _ in range(20)], 3), 20)]
    for method in ("stack", "subset"):
        for threads, label in ((1, "BLAS 1 thread"), (None, "BLAS as configured")):
            rows.append(
                (f"batch {method}, energies, {label}", best_of(lambda m=method, t=threads: pm.solve(pts, 30, method=m, threads=t), 3), n)
            )
    rows.append(("batch stack, frequencies only, 1 thread", best_of(lambda: pm.solve(pts, 30, energies=False), 3), n))
    rows.append(("batch stack, energies + full shapes, 1 thread", best_of(lambda: pm.solve(pts, 30, shapes=True), 3), n))
    print(f"{'per solve':<48} {'wall ms':>8} {'cpu ms':>8}")
    for label, (w, c), k in rows:
        print(f"{label:<48} {w / k * 1e3:>8.2f} {c / k * 1e3:>8.2f}")


if __name__ == "__main__":
    main()
