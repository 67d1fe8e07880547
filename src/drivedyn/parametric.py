"""Parametric stability of a drive whose gear-mesh stiffness varies over the mesh cycle.

The mesh spring is km·(c·q)² with c the mesh-deflection functional (:func:`drivedyn.assemble.coupling_rows`),
so its stiffness is one energy category K_mesh of the assembled drive.  With
km(t) = km·(1 + ε·cos(ω_m t)), ω_m = teeth × shaft-1 speed, the drive's equations become the linear
time-periodic system

    M q̈ + (C + Ω·G) q̇ + (K − Ω²·Kc + ε·cos(ω_m t)·K_mesh) q = 0,

reduced here to the lowest ``modes`` undamped modes at rest (M = I, K = diag ω², modal damping
2ζω on the diagonal, the drive's own dampers and gyroscopics projected).  Two independent methods:

* Floquet: the monodromy matrix Φ(T) over one mesh period T = 2π/ω_m, integrated with the
  fourth-order Magnus method (two Gauss points per step; exact for a constant system, so ε = 0 gives
  the constant-spring result to round-off); the spectral radius of Φ is the largest multiplier.
* Hill: the Fourier expansion x = e^{λt}·Σ c_k e^{ikω_m t}, truncated at ±H harmonics, as one
  eigenvalue problem for the Floquet exponents λ; |multiplier| = exp(Re λ·T).

A multiplier above 1 means the response grows without bound: parametric resonance near
ω_m ≈ 2ω_i/n (principal) and (ω_i ± ω_j)/n (combination).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .errors import InputError

__all__ = ["StabilityChart", "floquet_multipliers", "hill_exponents", "mesh_stability", "monodromy", "periodic_system"]


def periodic_system(M, C, K0, K1) -> tuple[np.ndarray, np.ndarray]:
    """First-order matrices (A0, A1) of M q̈ + C q̇ + (K0 + cos(ωt)·K1) q = 0, x = (q, q̇)."""
    M = np.atleast_2d(np.asarray(M, float))
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    Z, I = np.zeros((n, n)), np.eye(n)
    A0 = np.block([[Z, I], [-Mi @ np.atleast_2d(K0), -Mi @ np.atleast_2d(C)]])
    A1 = np.block([[Z, Z], [-Mi @ np.atleast_2d(K1), Z]])
    return A0, A1


def monodromy(A0: np.ndarray, A1: np.ndarray, omega: float, steps: int, kappa=None, states: bool = False):
    """Φ(T) of x' = (A0 + κ(ωt)·A1) x over T = 2π/ω: fourth-order Magnus, ``steps`` equal steps.

    κ is cos by default, else a function of the phase θ = ωt (e.g. ``MeshWave.values(θ) − 1``).  Per
    step exp(h/2·(A(t1)+A(t2)) + √3/12·h²·[A(t2), A(t1)]) at the Gauss points t1,2; the
    exponentials are formed in one batched call.  ``states``: also return the step exponentials.
    """
    T = 2 * math.pi / omega
    h = T / steps
    t = h * np.arange(steps)[:, None] + h * (0.5 + np.array([-1, 1]) * math.sqrt(3) / 6)[None, :]
    f = np.cos if kappa is None else kappa
    c1, c2 = np.asarray(f(omega * t[:, 0]), float), np.asarray(f(omega * t[:, 1]), float)
    comm = A1 @ A0 - A0 @ A1  # [A(t2), A(t1)] = (c2 − c1)·[A1, A0]
    W = (
        h * A0[None]
        + (0.5 * h * (c1 + c2))[:, None, None] * A1[None]
        + (math.sqrt(3) / 12 * h * h * (c2 - c1))[:, None, None] * comm[None]
    )
    E = sla.expm(W)
    Phi = np.eye(A0.shape[0])
    for Ek in E:
        Phi = Ek @ Phi
    return (Phi, E) if states else Phi


def floquet_multipliers(A0, A1, omega: float, steps: int) -> np.ndarray:
    """Eigenvalues of the monodromy matrix (the Floquet multipliers)."""
    return np.linalg.eigvals(monodromy(A0, A1, omega, steps))


def hill_exponents(A0, A1, omega: float, harmonics: int, kappa: np.ndarray | None = None) -> np.ndarray:
    """Floquet exponents λ (one per state) from Hill's truncated harmonic expansion.

    (λ + ikω) c_k = A0 c_k + Σ_n κ_n A1 c_{k−n}, k = −H..H, with κ_n the two-sided Fourier
    coefficients of κ(θ) (n = −N..N; default cos: κ_±1 = ½).  Every exponent appears once
    per harmonic shift; the copy whose eigenvector sits nearest the middle of the window (the
    truncation disturbs the edges) is kept, one per state (a copy of a kept one is skipped).
    """
    m, H = A0.shape[0], int(harmonics)
    ks = np.arange(-H, H + 1)
    big = np.kron(np.eye(2 * H + 1), A0) - np.kron(np.diag(1j * omega * ks), np.eye(m))
    kap = np.array([0.5, 0.0, 0.5]) if kappa is None else np.asarray(kappa, complex)
    N = (kap.size - 1) // 2
    off = sum(np.eye(2 * H + 1, k=-n) * kap[N + n] for n in range(-min(N, 2 * H), min(N, 2 * H) + 1) if n)  # T[k, j] = κ_{k−j}
    big = big + np.kron(off, A1)
    lam, V = np.linalg.eig(big)
    w = np.abs(V.reshape(2 * H + 1, m, -1)) ** 2
    w = w.sum(axis=1)
    centroid = (ks[:, None] * w).sum(axis=0) / w.sum(axis=0)
    keep: list[complex] = []
    for j in np.argsort(np.abs(centroid), kind="stable"):  # best-resolved first; skip shifted copies λ + ikω
        d = lam[j] - np.array(keep)
        tol = 1e-7 * (abs(lam[j]) + omega)
        if not np.any((np.abs(d.real) < tol) & (np.abs(d.imag / omega - np.round(d.imag / omega)) * omega < tol)):
            keep.append(lam[j])
        if len(keep) == m:
            break
    return np.array(keep)


@dataclass
class StabilityChart:
    """Largest Floquet multiplier per mesh-stiffness variation ε (rows) and shaft-1 speed (columns)."""

    speeds_rpm: np.ndarray
    variation: np.ndarray
    max_multiplier: np.ndarray  # (variation, speed)
    teeth: int
    damping: float
    mesh: str
    frequencies_hz: np.ndarray  # the modes kept, at rest
    mesh_fraction: np.ndarray  # share of each kept mode's strain energy in the mesh spring (which modes it can pump)
    steps: list[int] = field(default_factory=list)  # Magnus steps per mesh period, per speed
    mode_numbers: np.ndarray | None = None  # the drive's 1-based numbers of the kept modes (as Drive.modes counts them)
    wave: str = "cos θ"  # the stiffness wave that ε scales: km = k̄·(1 + ε·κ(θ))
    dominant_mode: np.ndarray | None = None  # (variation, speed): mode number with the largest energy share, 0 if stable
    unstable_solutions: list[dict] = field(default_factory=list)  # per ε the most unstable point: which modes take part

    def __post_init__(self) -> None:
        if self.mode_numbers is None:
            self.mode_numbers = np.arange(1, self.frequencies_hz.size + 1)

    @property
    def unstable(self) -> np.ndarray:
        return self.max_multiplier > 1.0

    def to_dict(self) -> dict:
        return {"speeds_rpm": self.speeds_rpm.tolist(), "variation": self.variation.tolist(),
                "max_multiplier": self.max_multiplier.tolist(), "teeth": self.teeth, "damping_ratio": self.damping,
                "mesh": self.mesh, "modes_kept": int(self.frequencies_hz.size),
                "mode_frequencies_hz": self.frequencies_hz.tolist(), "mode_mesh_energy_fraction": self.mesh_fraction.tolist(),
                "steps_per_period": self.steps, "mode_numbers": [int(n) for n in self.mode_numbers], "stiffness_wave": self.wave,
                "dominant_mode": None if self.dominant_mode is None else self.dominant_mode.tolist(),
                "unstable_solutions": self.unstable_solutions}  # fmt: skip

    def principal_resonances_rpm(self, orders=(1, 2), min_fraction: float = 0.01) -> list[tuple[int, int, float]]:
        """(mode, n, rpm) where the mesh frequency is 2·f_i/n, within the speed range (the drive's mode numbers),
        for the modes with at least ``min_fraction`` of their strain energy in the mesh (the others
        the mesh barely modulates)."""
        lo, hi = float(self.speeds_rpm.min()), float(self.speeds_rpm.max())
        out = []
        for i, f in enumerate(self.frequencies_hz):
            for n in orders if self.mesh_fraction[i] >= min_fraction else ():
                rpm = 60 * 2 * f / (n * self.teeth)
                if lo <= rpm <= hi:
                    out.append((int(self.mode_numbers[i]), n, rpm))
        return out

    def combination_resonances_rpm(self, min_fraction: float = 0.01) -> list[tuple[int, int, float]]:
        """(mode i, mode j, rpm) where the mesh frequency is f_i + f_j (i < j, both with at least
        ``min_fraction`` of their strain energy in the mesh), within the speed range."""
        lo, hi = float(self.speeds_rpm.min()), float(self.speeds_rpm.max())
        active = [i for i in range(self.frequencies_hz.size) if self.mesh_fraction[i] >= min_fraction]
        out = []
        for a, i in enumerate(active):
            for j in active[a + 1 :]:
                rpm = 60 * (self.frequencies_hz[i] + self.frequencies_hz[j]) / self.teeth
                if lo <= rpm <= hi:
                    out.append((int(self.mode_numbers[i]), int(self.mode_numbers[j]), rpm))
        return out

    def plot(self, path: str, title: str = "") -> None:
        """Ince–Strutt-type chart: speed × ε coloured by the largest multiplier, |μ| = 1 contoured."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.colors import TwoSlopeNorm

        fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
        mu = self.max_multiplier
        lo, hi = float(mu.min()), float(mu.max())
        norm = TwoSlopeNorm(vcenter=1.0, vmin=min(lo, 1 - 1e-9), vmax=max(hi, 1 + 1e-9))
        if mu.shape[0] > 1 and mu.shape[1] > 1:
            pc = ax.pcolormesh(self.speeds_rpm, self.variation, mu, cmap="coolwarm", norm=norm, shading="nearest")
            if lo < 1 < hi:
                ax.contour(self.speeds_rpm, self.variation, mu, levels=[1.0], colors="k", linewidths=1.2)
        else:
            pc = ax.scatter(np.tile(self.speeds_rpm, mu.shape[0]), np.repeat(self.variation, mu.shape[1]), c=mu.ravel(),
                            cmap="coolwarm", norm=norm)  # fmt: skip
        fig.colorbar(pc, ax=ax, label="largest Floquet multiplier |μ| (> 1 unstable)")
        ymax = float(self.variation.max()) or 1.0
        for mode, n, rpm in self.principal_resonances_rpm():
            ax.axvline(rpm, color="0.3", ls="--" if n == 1 else ":", lw=0.8)
            ax.text(rpm, ymax, f" 2f{mode}/{n}", rotation=90, va="top", ha="right", fontsize=7, color="0.2")
        for i, j, rpm in self.combination_resonances_rpm():
            ax.axvline(rpm, color="tab:green", ls="-.", lw=0.8)
            ax.text(rpm, ymax, f" f{i}+f{j}", rotation=90, va="top", ha="right", fontsize=7, color="tab:green")
        ax.set_xlabel("shaft-1 speed (rpm)")
        ax.set_ylabel("mesh-stiffness variation ε (–)")
        import textwrap

        from .guards import save_figure

        title = title or f"parametric stability, {self.teeth} teeth, damping ratio {self.damping:g}"
        ax.set_title("\n".join(textwrap.fill(line, 90) for line in title.splitlines()), fontsize=9)
        save_figure(fig, path, dpi=120)
        plt.close(fig)


def _check(name: str, value, rule: str, ok: bool) -> None:
    if not ok:
        raise InputError(name, value, rule)


#: Magnus steps one mesh period may take, and one chart in all (counted as steps of a 12-mode
#: system, about 1 ms each: the cost of a step grows as the cube of the modes kept)
MAX_STEPS_PER_PERIOD = 1e5
MAX_WORK = 5e5


def mesh_stability(drive, teeth: int, speeds, variation, damping: float, *, mesh: str | None = None, modes: int = 12,
                   steps_per_cycle: int = 8, wave=None, progress=None) -> StabilityChart:  # fmt: skip
    """Parametric-stability chart of ``drive`` (a :class:`drivedyn.Drive`).

    ``speeds``: shaft-1 speeds, dimensionless Ω (> 0); ``variation``: ε values, km(t) = km·(1 + ε cos ω_m t)
    (0 <= ε < 1), or with ``wave`` (a :class:`~drivedyn.mesh_response.MeshWave`) km = km·(1 + ε·(w(θ) − 1)),
    ε = 1 the wave itself; ``teeth``: teeth of the shaft-1 gear (ω_m = teeth·Ω); ``damping``: modal
    damping ratio ζ; ``modes``: undamped modes at rest kept; ``steps_per_cycle``: Magnus steps per
    period of the highest kept mode (at least 64 steps per mesh period, and 8 per order of the wave).

    Where a point is unstable the eigenvector of its largest multiplier is followed over one period:
    its time-averaged energy share per kept mode (½|η̇|² + ½ω²|η|²) names the modes that take part
    (``dominant_mode``), and for the most unstable point of each ε the strain energy per category
    of the drive (``unstable_solutions``).
    """
    from .analysis import energy_fractions
    from .assemble import coupling_categories
    from .model import GearMesh
    from .solve import reduced_parts, strain_energies, symmetric_modes

    _check("teeth", teeth, "an integer >= 1", isinstance(teeth, (int, np.integer)) and not isinstance(teeth, bool) and teeth >= 1)
    _check("damping", damping, "a damping ratio within [0, 1)", math.isfinite(damping) and 0 <= damping < 1)
    _check("modes", modes, "an integer >= 1", isinstance(modes, (int, np.integer)) and modes >= 1)
    speeds = np.atleast_1d(np.asarray(speeds, float))
    eps = np.atleast_1d(np.asarray(variation, float))
    _check(
        "speeds",
        speeds.tolist(),
        "finite speeds > 0 (the mesh period is 1/(teeth·speed))",
        bool(np.all(np.isfinite(speeds)) and np.all(speeds > 0)),
    )
    if wave is None:
        _check("variation", eps.tolist(), "values within [0, 1) (km·(1 ± ε) stays positive)",
               bool(np.all(np.isfinite(eps)) and np.all((eps >= 0) & (eps < 1))))  # fmt: skip
        kappa, orders, label = None, 1, "cos θ"
    else:
        lo = float(wave.values(np.linspace(0, 2 * math.pi, 4096, endpoint=False)).min())
        top = 1.0 / (1.0 - lo) if lo < 1 else math.inf  # 1 + ε(w − 1) > 0 for ε < 1/(1 − min w)
        _check("variation", eps.tolist(), f"values within [0, {top:.4g}) (the scaled wave stays positive)",
               bool(np.all(np.isfinite(eps)) and np.all((eps >= 0) & (eps < top))))  # fmt: skip

        def kappa(th):
            return wave.values(th) - 1.0

        orders, label = max(len(wave.orders), 1), f"w(θ) − 1, w: {wave.label}"
    meshes = [c for c in drive.system.couplings if isinstance(c, GearMesh)]
    names = [c.name for c in meshes]
    _check("system", drive.system.name, "a drive with a gear mesh", bool(meshes))
    if mesh is None:
        _check("mesh", None, f"named when the drive has several gear meshes: one of {names}", len(meshes) == 1)
        mesh = names[0]
    _check("mesh", mesh, f"one of the gear meshes {names}", mesh in names)
    cat = coupling_categories(drive.system, meshes[names.index(mesh)])["delta"]
    Kmesh = reduced_parts(drive.mats, drive.red)[cat]
    count = min(int(modes), drive.dof)
    w2, X = symmetric_modes(drive.M, drive.K, count)
    w = np.sqrt(np.maximum(w2, 0.0))
    K1 = X.T @ Kmesh @ X
    G, Kc, Cd = (X.T @ A @ X for A in (drive.G, drive.Kc, drive.C))
    Kq = X.T @ drive.Kq @ X if getattr(drive, "Kq", None) is not None else None  # internal shaft damping: Ω·Kq
    Cm = np.diag(2 * damping * w) + Cd
    # the work before it is done: each mesh period takes steps_per_cycle steps per period of the
    # highest kept mode, each a matrix exponential of the 2·count states (cost ~ count³), so many
    # modes at a low speed, or a large grid, would run for hours
    per = steps_per_cycle * float(w[-1]) / (teeth * speeds)
    if per.max() > MAX_STEPS_PER_PERIOD:
        j = int(np.argmax(per))
        _check("modes", modes, f"fewer modes, or speeds above {speeds[j]:.4g}: mode {count} ({float(drive.scales.frequency_hz(w[-1])):.4g} Hz) "
               f"needs {per[j]:.3g} steps per mesh period there (at most {MAX_STEPS_PER_PERIOD:g})", False)  # fmt: skip
    work = eps.size * float(np.maximum(64, np.ceil(per)).sum()) * max(1.0, (count / 12) ** 3)
    if work > MAX_WORK:  # named by what makes it large: the modes kept, or the grid
        big = "modes" if (count / 12) ** 3 > eps.size * speeds.size else "variation"
        _check(big, f"{eps.size} values × {speeds.size} speeds × {count} modes",
               f"a smaller chart: it needs {work:.3g} Magnus steps of a 12-mode system (at most {MAX_WORK:g}, minutes)", False)  # fmt: skip
    mu = np.empty((eps.size, speeds.size))
    dom = np.zeros((eps.size, speeds.size), dtype=int)
    numbers = np.arange(count) + 1 + drive.red.rigid_count
    worst: dict[int, tuple] = {}
    steps_used = []
    for j, om in enumerate(speeds):
        wm = teeth * om
        steps = max(64, math.ceil(steps_per_cycle * w[-1] / wm), 8 * orders)
        steps_used.append(steps)
        Kw = np.diag(w2) - om * om * Kc + (om * Kq if Kq is not None else 0.0)
        Dw = Cm + om * G
        if drive.coefficient_bearings:  # bearings by coefficients at this speed
            Kb, Cb = drive.bearing_matrices(om)
            Kw, Dw = Kw + X.T @ Kb @ X, Dw + X.T @ Cb @ X
        A0, A1 = periodic_system(np.eye(count), Dw, Kw, K1)
        for i, e in enumerate(eps):
            Phi, E = monodromy(A0, e * A1, wm, steps, kappa, states=True)
            lam, V = np.linalg.eig(Phi)
            k = int(np.argmax(np.abs(lam)))
            mu[i, j] = abs(lam[k])
            if mu[i, j] > 1.0:
                share, shapes = _modal_shares(V[:, k], E, w2)
                dom[i, j] = numbers[int(np.argmax(share))]
                if i not in worst or mu[i, j] > worst[i][0]:
                    worst[i] = (mu[i, j], j, share, shapes)
        if progress:
            progress(j + 1, speeds.size)
    rpm = drive.scales.speed_rad_s(speeds) * 60 / (2 * math.pi)
    solutions = []
    for i, (m_, j, share, shapes) in sorted(worst.items()):
        full = drive.red.T @ (X @ shapes)  # full coordinates of the solution at sampled phases
        fr = energy_fractions(strain_energies(drive.mats, drive.red, full))
        cats = {c: float(np.mean(v)) for c, v in fr.items() if np.mean(v) >= 0.01}
        solutions.append({"variation": float(eps[i]), "speed_rpm": float(rpm[j]), "max_multiplier": float(m_),
                          "mode_energy_fraction": {int(n): float(f) for n, f in zip(numbers, share) if f >= 0.01},
                          "strain_energy_fraction": dict(sorted(cats.items(), key=lambda kv: -kv[1]))})  # fmt: skip
    return StabilityChart(np.asarray(rpm), eps, mu, int(teeth), float(damping), mesh, np.asarray(drive.scales.frequency_hz(w)),
                          np.diag(K1) / w2, steps_used, numbers, label, dom, solutions)  # fmt: skip


def _modal_shares(v: np.ndarray, E: np.ndarray, w2: np.ndarray, samples: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Energy share per mode of the Floquet solution x(t) = Φ(t)·v over one period, averaged over
    ``samples`` phases (each phase normalised: the growth e^{σt} cancels), and the modal
    displacements at those phases (modes × samples)."""
    m = w2.size
    pick = set(np.linspace(0, E.shape[0], samples, endpoint=False).astype(int).tolist())
    x = v.astype(complex)
    shares, shapes = [], []
    for k, Ek in enumerate(E):
        if k in pick:
            e = 0.5 * (np.abs(x[m:]) ** 2 + w2 * np.abs(x[:m]) ** 2)
            shares.append(e / e.sum())
            shapes.append(x[:m] / math.sqrt(e.sum()))
        x = Ek @ x
    return np.mean(shares, axis=0), np.array(shapes).T
