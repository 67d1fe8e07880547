"""200-speed parametric-stability chart of the spur template on compliant shafts, Floquet (Magnus
monodromy) side by side with direct time integration of the same linear time-periodic system.

    OPENBLAS_NUM_THREADS=1 python benchmarks/parametric_stability.py [--check-every 10]

The chart: `drivedyn init spur` (FZG type C gears, 189 dof), 12 modes kept, 16 teeth, ζ = 0.01,
ε = 0.1 and 0.3, 200 speeds 10 000..45 000 rpm (what `drivedyn stability` computes).  The direct
estimate: the monodromy matrix by scipy's DOP853 (rtol 1e-10) from the 24 unit initial states over
one mesh period, integrated as one 24 × 24 matrix ODE (the cheapest time integration that gives
the multiplier; estimating growth from a long simulation costs many periods more).  DOP853 runs at
every ``check_every``-th speed; its cost per point is compared with Magnus's, and the multipliers
at those points are compared.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from _timing import machine
from scipy.integrate import solve_ivp

from drivedyn import Drive
from drivedyn.parametric import mesh_stability, periodic_system
from drivedyn.solve import reduced_parts, symmetric_modes
from drivedyn.templates import TEMPLATES


def dop853_multiplier(d: Drive, teeth: int, om: float, eps: float, zeta: float, modes: int, periods: int = 0) -> float:
    """periods = 0: the monodromy matrix over one period (24 unit states at once); periods > 0: one
    random free vibration over that many periods, |μ| from its growth over the last ten."""
    w2, X = symmetric_modes(d.M, d.K, modes)
    w = np.sqrt(w2)
    K1 = X.T @ reduced_parts(d.mats, d.red)["mesh"] @ X
    A0, A1 = periodic_system(np.eye(modes), np.diag(2 * zeta * w) + om * X.T @ d.G @ X + X.T @ d.C @ X,
                             np.diag(w2) - om**2 * X.T @ d.Kc @ X, eps * K1)  # fmt: skip
    wm = teeth * om
    n = A0.shape[0]

    def rhs(t, y):
        return ((A0 + math.cos(wm * t) * A1) @ y.reshape(n, n)).ravel()

    T = 2 * math.pi / wm
    if periods == 0:
        sol = solve_ivp(rhs, (0, T), np.eye(n).ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
        return float(np.abs(np.linalg.eigvals(sol.y[:, -1].reshape(n, n))).max())

    def one(t, y):
        return (A0 + math.cos(wm * t) * A1) @ y

    y0 = np.random.default_rng(0).standard_normal(n)
    sol = solve_ivp(one, (0, periods * T), y0, method="DOP853", rtol=1e-10, atol=1e-14, t_eval=[(periods - 10) * T, periods * T])
    return float((np.linalg.norm(sol.y[:, 1]) / np.linalg.norm(sol.y[:, 0])) ** 0.1)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--check-every", type=int, default=10)
    args = ap.parse_args()
    import tempfile
    from pathlib import Path

    path = Path(tempfile.mkdtemp()) / "spur.toml"
    path.write_text(TEMPLATES["spur"])
    d = Drive(path)
    teeth, zeta, modes, eps = 16, 0.01, 12, np.array([0.1, 0.3])
    speeds = d.scales.speed_dimensionless(np.linspace(10000, 45000, 200) * math.pi / 30)
    print(f"machine: {machine()}")
    c0, t0 = time.process_time(), time.perf_counter()
    chart = mesh_stability(d, teeth, speeds, eps, zeta, modes=modes)
    c_magnus, w_magnus = time.process_time() - c0, time.perf_counter() - t0
    pts = [(i, j) for j in range(0, speeds.size, args.check_every) for i in range(eps.size)]
    c0, t0 = time.process_time(), time.perf_counter()
    ref = {p: dop853_multiplier(d, teeth, float(speeds[p[1]]), float(eps[p[0]]), zeta, modes) for p in pts}
    c_dop, w_dop = time.process_time() - c0, time.perf_counter() - t0
    err = max(abs(chart.max_multiplier[p] / ref[p] - 1) for p in pts)
    c0, t0 = time.process_time(), time.perf_counter()
    sim = {p: dop853_multiplier(d, teeth, float(speeds[p[1]]), float(eps[p[0]]), zeta, modes, periods=100) for p in pts}
    c_sim, w_sim = time.process_time() - c0, time.perf_counter() - t0
    # the growth of one free vibration tends to the largest multiplier only where one mode dominates;
    # where it decays the slowest mode wins slowly: compare where the chart says unstable
    bad = [p for p in pts if chart.max_multiplier[p] > 1]
    err_sim = max((abs(chart.max_multiplier[p] / sim[p] - 1) for p in bad), default=float("nan"))
    agree = sum((sim[p] > 1) == (chart.max_multiplier[p] > 1) for p in pts)
    per_magnus = c_magnus / chart.max_multiplier.size
    per_dop = c_dop / len(pts)
    unstable = int(chart.unstable.sum())
    print(f"chart: {speeds.size} speeds x {eps.size} variations, {modes} modes; {unstable} unstable points")
    print(f"{'method':<44} {'points':>6} {'cpu s':>8} {'wall s':>8} {'cpu ms/point':>13}")
    print(f"{'Floquet, Magnus monodromy (drivedyn)':<44} {chart.max_multiplier.size:>6} {c_magnus:>8.2f} {w_magnus:>8.2f} {per_magnus * 1e3:>13.1f}")
    print(f"{'direct time integration, DOP853 rtol 1e-10':<44} {len(pts):>6} {c_dop:>8.2f} {w_dop:>8.2f} {per_dop * 1e3:>13.1f}")
    print(f"{'direct simulation, 100 periods, growth of one':<44} {len(pts):>6} {c_sim:>8.2f} {w_sim:>8.2f} {c_sim / len(pts) * 1e3:>13.1f}")
    print(f"cost ratio per point (DOP853 monodromy / Magnus): {per_dop / per_magnus:.1f}x; largest multiplier difference {err:.1e} (relative)")
    print(f"cost ratio per point (100-period simulation / Magnus): {c_sim / len(pts) / per_magnus:.1f}x; stable/unstable verdict agrees at "
          f"{agree}/{len(pts)} points, multiplier at the unstable ones within {err_sim:.1e}")


if __name__ == "__main__":
    main()
