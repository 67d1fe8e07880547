"""Steady-state response of a drive whose gear-mesh stiffness varies over the mesh cycle.

The mesh spring of :class:`~drivedyn.model.GearMesh` carries the deflection δ = c·q less the
static transmission error e; with a periodic stiffness km(θ) = k̄·(1 + κ(θ)), θ = ω_m·t the mesh
phase (ω_m = teeth × shaft-1 speed), and a static mesh force W (the transmitted load along the tooth
normal), the drive's dynamic deflection q about its static state under the mean stiffness obeys

    M q̈ + D q̇ + K q = −k̄·κ(θ)·(cᵀq)·c + g(θ)·c,   g = k̄·[(1 + κ)·e − κ·δ_s],   δ_s = W / k̄,

(K, D: the constant-spring drive at the speed, the mean mesh spring included; −κ·δ_s is the
parametric excitation by the load, (1 + κ)·e the transmission error).  The static state needs only
δ_s: the torque that loads the gears is carried by the mesh alone, so the mean mesh force is W.

Harmonic balance (Hill's method) with q = Σ_{|k|≤H} Q_k e^{ikθ}: the parametric term has rank one,
so with u_k = Z_k⁻¹c, Z_k = K − (kω_m)²M + ikω_m·D, every harmonic is Q_k = u_k·s_k and the mesh
deflections δ_k = cᵀQ_k solve one (2H+1) × (2H+1) system

    δ_k + h_k·k̄·Σ_j κ_{k−j}·δ_j = h_k·g_k,    h_k = cᵀZ_k⁻¹c  (the mesh receptance of the drive),

exact for the basis (no modal truncation unless ``modes`` asks for it) and, at κ = 0, the constant-
spring response itself.  Convergence in H is reported as the change of the mesh-force harmonics
from H/2 to H harmonics.  The model is that of :mod:`drivedyn.parametric`: the undamped modes at rest
(all of them by default), modal damping 2ζω on each, the drive's own dampers, gyroscopic and
centripetal terms at the speed, bearings by coefficients at the speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError

__all__ = ["MeshModel", "MeshResponse", "MeshWave", "mesh_response"]

#: ratio of the double- to the single-contact stiffness that makes a rectangular wave's mean the ISO 6336-1
#: mesh stiffness cγ = c′·(0.75·εα + 0.25) with c′ the single-pair level: c′·(1 + (r − 1)(εα − 1)) = cγ gives r = 1.75
ISO_DOUBLE_TO_SINGLE = 1.75
#: the most mesh orders a stiffness wave keeps (a finer table is truncated to these)
MAX_ORDERS = 1000


@dataclass(frozen=True)
class MeshWave:
    """Relative mesh stiffness over one mesh cycle: km(θ)/k̄ = 1 + Σ_n Re(a_n·e^{inθ}), n = 1..N.

    ``orders`` holds the complex amplitudes a_n of mesh orders 1..N (the mean is 1 by construction:
    k̄ is the mesh's stiffness).  Build with :meth:`cosine`, :meth:`fourier`, :meth:`table` or
    :meth:`contact_ratio`; the stiffness must stay positive over the cycle.
    """

    orders: tuple[complex, ...] = ()
    label: str = "constant"

    def __post_init__(self) -> None:
        a = np.asarray(self.orders, complex)
        if a.ndim != 1 or not np.all(np.isfinite(a)):
            raise InputError("stiffness wave", list(self.orders)[:8], "finite complex amplitudes of mesh orders 1..N")
        if a.size > MAX_ORDERS:
            raise InputError("orders", a.size, f"at most {MAX_ORDERS} mesh orders in a stiffness wave")
        lo = float(self.values(np.linspace(0, 2 * math.pi, 64 * a.size + 64, endpoint=False)).min()) if a.size else 1.0
        if not lo > 0:
            raise InputError(
                "stiffness wave", self.label, f"a stiffness that stays positive over the mesh cycle (its minimum is {lo:.4g}·k̄)"
            )

    @classmethod
    def cosine(cls, variation: float) -> MeshWave:
        """km = k̄·(1 + ε·cos θ), the wave of ``drivedyn stability``."""
        eps = float(variation)
        if not (math.isfinite(eps) and 0 <= eps < 1):
            raise InputError("variation", variation, "a value within [0, 1) (km·(1 ± ε) stays positive)")
        return cls((complex(eps),) if eps else (), f"1 + {eps:g}·cos θ")

    @classmethod
    def fourier(cls, amplitudes: Sequence[float], phases_deg: Sequence[float] | None = None) -> MeshWave:
        """Relative amplitudes of mesh orders 1, 2, … with phases: 1 + Σ A_n cos(nθ + φ_n)."""
        amp = np.atleast_1d(np.asarray(amplitudes, float))
        ph = np.zeros_like(amp) if phases_deg is None else np.atleast_1d(np.asarray(phases_deg, float))
        if amp.shape != ph.shape or not np.all(np.isfinite(amp)) or not np.all(np.isfinite(ph)):
            raise InputError("stiffness harmonics", amp.tolist(), "finite amplitudes, one phase per amplitude")
        return cls(tuple(amp * np.exp(1j * np.radians(ph))), "Fourier series")

    @classmethod
    def table(cls, values: Sequence[float], orders: int | None = None) -> MeshWave:
        """Stiffness samples at equally spaced phases over one mesh period (the first at θ = 0, the
        period's end not repeated), in any unit: normalised by their mean, truncated at ``orders``
        (default: every order the samples resolve, below Nyquist)."""
        v = np.asarray(values, float)
        if v.ndim != 1 or v.size < 3 or not np.all(np.isfinite(v)) or not np.all(v > 0):
            raise InputError("stiffness table", v.tolist()[:8], "at least 3 finite stiffness values > 0 over one mesh period")
        if v.size > 10**6:
            raise InputError("stiffness table", f"{v.size} samples", "at most 1e6 samples over one mesh period")
        top = min((v.size - 1) // 2, MAX_ORDERS)
        n = top if orders is None else int(orders)
        if not 1 <= n <= top:
            raise InputError("orders", orders, f"within 1..{top} for {v.size} samples")
        c = np.fft.rfft(v) / v.size
        return cls(tuple(2 * c[1 : n + 1] / c[0].real), f"table of {v.size} samples")

    @classmethod
    def contact_ratio(cls, contact_ratio: float, *, ratio: float = ISO_DOUBLE_TO_SINGLE, smoothing: float = 0.0,
                      orders: int = 40) -> MeshWave:  # fmt: skip
        """Single/double tooth contact of a spur pair with contact ratio 1 < εα < 2.

        Over a mesh cycle two pairs are in contact for the fraction εα − 1 (from θ = 0, when a pair
        enters), one pair for the rest; the double-contact stiffness is ``ratio`` × the single
        (default 1.75: the mean is then ISO 6336-1's cγ with the single-pair level c′).
        ``smoothing`` > 0: each step becomes a linear ramp over that fraction of the cycle (the
        rectangle convolved with a box, Fourier factor sinc(n·smoothing)).  Exact Fourier
        coefficients, truncated at ``orders``.
        """
        ea = float(contact_ratio)
        if not (math.isfinite(ea) and 1 < ea < 2):
            raise InputError("contact_ratio", contact_ratio, "within (1, 2) (single and double tooth contact)")
        if not (math.isfinite(ratio) and ratio > 0):
            raise InputError("ratio", ratio, "> 0 (double- over single-contact stiffness)")
        w = ea - 1.0
        if not (math.isfinite(smoothing) and 0 <= smoothing <= min(w, 1 - w)):
            raise InputError("smoothing", smoothing, f"within [0, {min(w, 1 - w):.4g}] (a ramp shorter than either contact zone)")
        if not (isinstance(orders, (int, np.integer)) and orders >= 1):
            raise InputError("orders", orders, "an integer >= 1")
        n = np.arange(1, int(orders) + 1)
        single = 1.0 / (1.0 + (ratio - 1.0) * w)  # the single-contact level relative to the mean
        pulse = (1 - np.exp(-2j * math.pi * n * w)) / (2j * math.pi * n)  # two-sided coefficients of 1 on [0, w)
        a = 2 * single * (ratio - 1.0) * pulse * np.sinc(n * smoothing)
        shape = f"smoothed over {smoothing:g} of the cycle" if smoothing else "rectangular"
        return cls(tuple(a), f"contact ratio {ea:g}, {shape}, double/single {ratio:g}")

    def values(self, theta) -> np.ndarray:
        """km(θ)/k̄ at mesh phases θ (rad)."""
        th = np.asarray(theta, float)
        if not self.orders:
            return np.ones_like(th)
        a = np.asarray(self.orders, complex)
        return 1.0 + (np.exp(1j * th[..., None] * np.arange(1, a.size + 1)) @ a).real

    def two_sided(self) -> np.ndarray:
        """κ_n for n = −N..N (κ_0 = 0): κ(θ) = Σ κ_n e^{inθ}."""
        a = np.asarray(self.orders, complex)
        return np.concatenate([np.conj(a[::-1]) / 2, [0.0], a / 2])


def _two_sided(one_sided: Sequence[complex], mean: float = 0.0) -> np.ndarray:
    a = np.asarray(one_sided, complex)
    return np.concatenate([np.conj(a[::-1]) / 2, [mean], a / 2])


@dataclass
class MeshModel:
    """The drive reduced for a time-varying mesh: modes at rest, the mesh row, projected matrices."""

    drive: object
    mesh: str
    kbar: float  # mean mesh stiffness, dimensionless
    w: np.ndarray  # natural frequencies at rest of the kept modes (dimensionless)
    X: np.ndarray  # reduced → modal (mass-normalised, reduced coordinates × modes)
    c: np.ndarray  # the mesh deflection row in modal coordinates
    G: np.ndarray
    Kc: np.ndarray
    C: np.ndarray
    damping: float

    @classmethod
    def of(cls, drive, mesh: str | None = None, modes: int | None = None, damping: float = 0.02) -> MeshModel:
        from .assemble import coupling_rows
        from .model import GearMesh
        from .solve import symmetric_modes

        if not (isinstance(damping, (int, float)) and math.isfinite(damping) and 0 <= damping < 1):
            raise InputError("damping", damping, "a damping ratio within [0, 1)")
        meshes = [c for c in drive.system.couplings if isinstance(c, GearMesh)]
        names = [c.name for c in meshes]
        if not meshes:
            raise InputError("system", drive.system.name, "a drive with a gear mesh")
        if mesh is None:
            if len(meshes) > 1:
                raise InputError("mesh", None, f"named when the drive has several gear meshes: one of {names}")
            mesh = names[0]
        if mesh not in names:
            raise InputError("mesh", mesh, f"one of the gear meshes {names}")
        count = drive.dof if modes is None else modes
        if not (isinstance(count, (int, np.integer)) and 1 <= count <= drive.dof):
            raise InputError("modes", modes, f"an integer within 1..{drive.dof}")
        w2, X = symmetric_modes(drive.M, drive.K, int(count))
        c = X.T @ (drive.red.T.T @ coupling_rows(drive.disc, mesh)["delta"])
        kbar = meshes[names.index(mesh)].stiffness / drive.scales.translational_stiffness
        G, Kc, C = (X.T @ A @ X for A in (drive.G, drive.Kc, drive.C))
        return cls(drive, mesh, kbar, np.sqrt(np.maximum(w2, 0.0)), X, c, G, Kc, C, float(damping))

    @classmethod
    def single_degree(cls, damping: float = 0.05) -> MeshModel:
        """The single-mesh torsional model (Kahraman & Singh 1990): one degree of freedom, the relative
        displacement along the line of action, made dimensionless by the mesh natural frequency and
        the mesh stiffness (ω_n = 1, k̄ = 1; speed = mesh frequency / ω_n with ``teeth`` = 1)."""
        z = np.zeros((1, 1))
        return cls(None, "mesh", 1.0, np.ones(1), np.eye(1), np.ones(1), z, z, z, float(damping))

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """(K, D) of the constant-spring drive at shaft-1 speed Ω in the kept modes."""
        K = np.diag(self.w**2) - speed**2 * self.Kc
        D = np.diag(2 * self.damping * self.w) + speed * self.G + self.C
        if self.drive is not None and getattr(self.drive, "Kq", None) is not None:  # internal shaft damping: circulatory Ω·Kq
            K = K + speed * (self.X.T @ self.drive.Kq @ self.X)
        if self.drive is not None and self.drive.coefficient_bearings:
            Kb, Cb = self.drive.bearing_matrices(speed)
            K, D = K + self.X.T @ Kb @ self.X, D + self.X.T @ Cb @ self.X
        return K, D


@dataclass
class MeshResponse:
    """Harmonic-balance steady state over shaft-1 speed (SI).

    Harmonic arrays are one-sided complex amplitudes A_k of mesh orders k = 0..H: x(t) = A_0 +
    Σ_{k≥1} Re(A_k·e^{ikω_m t}), shape (speeds, H + 1).
    """

    speeds_rpm: np.ndarray
    mesh_frequency_hz: np.ndarray
    teeth: int
    harmonics: int
    wave: str
    load_N: float
    damping: float
    modes_kept: int
    dte_m: np.ndarray  # dynamic transmission error δ (the mesh deflection along the tooth normal, m)
    mesh_force_N: np.ndarray  # km(t)·(δ − e), the static load included (order 0)
    dte_peak_to_peak_m: np.ndarray
    mesh_force_max_N: np.ndarray
    mesh_force_min_N: np.ndarray
    convergence: np.ndarray  # max |F_k(H) − F_k(H/2)| / max |F(H)| per speed
    bearing_loads_N: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (speeds, H + 1, 2) y, z

    @property
    def dynamic_factor(self) -> np.ndarray:
        """K_v = largest mesh force over the cycle / static mesh force W (NaN without a load)."""
        return self.mesh_force_max_N / self.load_N if self.load_N > 0 else np.full(self.speeds_rpm.size, np.nan)

    @property
    def contact_loss(self) -> np.ndarray:
        """Speeds where the linear answer predicts a negative mesh force: the teeth would separate,
        so the linear model stops holding there (see :mod:`drivedyn.contact`)."""
        return self.mesh_force_min_N < 0

    def to_dict(self) -> dict:
        def num(x):
            return [None if not math.isfinite(v) else float(v) for v in np.asarray(x, float)]

        def amp(a):
            return [[float(v) for v in row] for row in np.abs(a)]

        return {"speeds_rpm": self.speeds_rpm.tolist(), "mesh_frequency_hz": self.mesh_frequency_hz.tolist(), "teeth": self.teeth,
                "harmonics": self.harmonics, "stiffness_wave": self.wave, "load_N": self.load_N, "damping_ratio": self.damping,
                "modes_kept": self.modes_kept, "orders": list(range(self.harmonics + 1)),
                "dte_amplitude_m": amp(self.dte_m), "mesh_force_amplitude_N": amp(self.mesh_force_N),
                "dte_peak_to_peak_m": num(self.dte_peak_to_peak_m), "mesh_force_max_N": num(self.mesh_force_max_N),
                "mesh_force_min_N": num(self.mesh_force_min_N), "dynamic_factor": num(self.dynamic_factor),
                "contact_loss": self.contact_loss.tolist(), "harmonic_convergence": num(self.convergence),
                "bearing_load_amplitude_N": {k: amp(np.hypot(np.abs(v[..., 0]), np.abs(v[..., 1])))
                                             for k, v in self.bearing_loads_N.items()}}  # fmt: skip

    def table(self, orders: int = 3) -> str:
        k = min(orders, self.harmonics)
        head = f"{'rpm':>9} {'f_mesh Hz':>10} {'DTE p-p um':>11} " + " ".join(
            f"{'F' + str(i) + ' N':>9}" for i in range(1, k + 1)
        )
        head += f" {'F max N':>9} {'K_v':>7} {'contact':>8} {'conv':>8}"
        lines = [head]
        for j, rpm in enumerate(self.speeds_rpm):
            kv = self.dynamic_factor[j]
            lines.append(f"{rpm:>9.5g} {self.mesh_frequency_hz[j]:>10.5g} {self.dte_peak_to_peak_m[j] * 1e6:>11.4g} "
                         + " ".join(f"{abs(self.mesh_force_N[j, i]):>9.4g}" for i in range(1, k + 1))
                         + f" {self.mesh_force_max_N[j]:>9.4g} {'-' if not math.isfinite(kv) else f'{kv:.4f}':>7} "
                         f"{'LOST' if self.contact_loss[j] else 'kept':>8} {self.convergence[j]:>8.1e}")  # fmt: skip
        return "\n".join(lines)

    def plot(self, path: str, title: str = "", orders: int = 6) -> None:
        """Order map (dynamic mesh force per mesh order over rpm) above DTE peak-to-peak and K_v."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.colors import LogNorm

        k = max(1, min(orders, self.harmonics))
        fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6.4), layout="constrained", sharex=True)
        F = np.abs(self.mesh_force_N[:, 1 : k + 1]).T
        pos = F[F > 0]
        if pos.size and self.speeds_rpm.size > 1:
            norm = LogNorm(vmin=max(pos.min(), pos.max() * 1e-4), vmax=pos.max())
            pc = ax.pcolormesh(
                self.speeds_rpm, np.arange(1, k + 1), np.maximum(F, norm.vmin), norm=norm, shading="nearest", cmap="viridis"
            )
            fig.colorbar(pc, ax=ax, label="dynamic mesh force amplitude (N)")
        ax.set_ylabel("mesh order (× mesh frequency)")
        ax.set_yticks(np.arange(1, k + 1))
        import textwrap

        title = title or f"dynamic mesh response, {self.teeth} teeth, {self.harmonics} harmonics"
        ax.set_title("\n".join(textwrap.fill(line, 80) for line in title.splitlines()), fontsize=9)
        bx.plot(self.speeds_rpm, self.dte_peak_to_peak_m * 1e6, color="tab:blue", label="DTE peak-to-peak")
        bx.set_ylabel("dynamic transmission error p-p (µm)", color="tab:blue")
        bx.set_xlabel("shaft-1 speed (rpm)")
        if self.load_N > 0:
            cx = bx.twinx()
            cx.plot(self.speeds_rpm, self.dynamic_factor, color="tab:red")
            cx.axhline(1.0, color="tab:red", lw=0.6, ls=":")
            cx.set_ylabel("dynamic factor K_v (–)", color="tab:red")
            lost = self.contact_loss
            if lost.any():
                cx.plot(
                    self.speeds_rpm[lost], self.dynamic_factor[lost], "x", color="k", ms=4, label="contact loss (linear invalid)"
                )
                cx.legend(loc="upper left", fontsize=8)
        fig.savefig(path, dpi=120)
        plt.close(fig)


def _check_int(name: str, value, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise InputError(name, value, f"an integer >= {lo}")
    return int(value)


def solve_harmonics(model: MeshModel, speed: float, omega: float, wave: MeshWave, g: np.ndarray, H: int,
                    rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:  # fmt: skip
    """Two-sided mesh-deflection harmonics δ_k (k = −H..H) of the dynamic deflection, and (with
    ``rows``, outputs × modes) the outputs' harmonics, (outputs, 2H + 1)."""
    K, D = model.matrices(speed)
    ks = np.arange(0, H + 1)
    Z = K[None] - (ks * omega)[:, None, None] ** 2 * np.eye(K.shape[0])[None] + 1j * (ks * omega)[:, None, None] * D[None]
    u = np.array([np.linalg.solve(z, model.c) for z in Z])  # (H + 1, modes); (a loop: LAPACK's batched path is slower here)
    u = np.concatenate([np.conj(u[:0:-1]), u])  # k = −H..H: real matrices, u_{−k} = conj(u_k)
    h = u @ model.c
    kap = wave.two_sided()
    N = (kap.size - 1) // 2
    T = np.zeros((2 * H + 1, 2 * H + 1), complex)
    for n in range(-min(N, 2 * H), min(N, 2 * H) + 1):
        if n:
            T += np.eye(2 * H + 1, k=-n) * kap[N + n]  # T[k, j] = κ_{k−j}
    A = np.eye(2 * H + 1) + model.kbar * h[:, None] * T
    delta = np.linalg.solve(A, h * g)
    if rows is None:
        return delta, None
    s = g - model.kbar * (T @ delta)  # the scalar load on the mesh row per harmonic: Q_k = u_k·s_k
    return delta, (rows @ u.T) * s[None, :]


def _window(two: np.ndarray, H: int) -> np.ndarray:
    """Harmonics −H..H of a two-sided coefficient array (zero outside its own range)."""
    N = (two.size - 1) // 2
    out = np.zeros(2 * H + 1, complex)
    m = min(N, H)
    out[H - m : H + m + 1] = two[N - m : N + m + 1]
    return out


def _grid_values(two: np.ndarray, n: int) -> np.ndarray:
    """Samples over one period at n equally spaced phases of the signal with two-sided coefficients ``two``."""
    N = (two.size - 1) // 2
    spec = np.zeros(n, complex)
    for k in range(-N, N + 1):
        spec[k % n] += two[N + k]
    return (np.fft.ifft(spec) * n).real


def mesh_response(drive, teeth: int, speeds, *, wave: MeshWave | None = None, ste_m: Sequence[complex] = (), load_N: float = 0.0,
                  damping: float = 0.02, harmonics: int = 16, mesh: str | None = None, modes: int | None = None,
                  parametric: bool = True, progress=None) -> MeshResponse:  # fmt: skip
    """Harmonic-balance steady state of ``drive`` under a periodic mesh stiffness, over shaft-1 speed.

    ``speeds``: shaft-1 speeds, dimensionless Ω (> 0; ``drive.speed_of`` converts quantities);
    ``teeth``: teeth of the shaft-1 gear (mesh frequency = teeth × speed); ``wave``: the stiffness
    over the mesh cycle (default constant); ``ste_m``: complex amplitudes (m) of the static
    transmission error at mesh orders 1, 2, …, e(θ) = Σ Re(E_n e^{inθ}); ``load_N``: static mesh
    force W (N) along the tooth normal; ``damping``: modal damping ratio; ``harmonics``: H;
    ``modes``: undamped modes at rest kept (default all).  ``parametric=False`` is the dissertation's
    reading (§2.3, after Liu & Parker): a constant spring k̄ excited by the loaded STE, the stiffness
    variation entering only through the force g = k̄·[(1 + κ)·e − κ·δ_s] (mesh force k̄·(δ_s + δ) − g).
    """
    teeth = _check_int("teeth", teeth, 1)
    H = _check_int("harmonics", harmonics, 1)
    wave = MeshWave() if wave is None else wave
    if not isinstance(wave, MeshWave):
        raise InputError("wave", type(wave).__name__, "a drivedyn.MeshWave")
    sp = np.atleast_1d(np.asarray(speeds, float))
    if sp.ndim != 1 or not sp.size or not np.all(np.isfinite(sp)) or not np.all(sp > 0):
        raise InputError("speeds", sp.tolist(), "finite speeds > 0 (the mesh period is 1/(teeth·speed))")
    ste = np.atleast_1d(np.asarray(ste_m, complex)) if len(ste_m) else np.zeros(0, complex)
    if not np.all(np.isfinite(ste)):
        raise InputError("ste", ste.tolist(), "finite amplitudes (m)")
    if not (math.isfinite(load_N) and load_N >= 0):
        raise InputError("load", load_N, "a static mesh force >= 0 N")
    from .guards import check_memory

    nsup = len(drive.mats.supports)
    check_memory("speeds", sp.size, 16.0 * sp.size * (H + 1) * (2 + 2 * nsup) + 8.0 * (2 * H + 1) ** 2 * 4,
                 "the harmonics at every speed")  # fmt: skip
    model = MeshModel.of(drive, mesh, modes, damping)
    sc = drive.scales
    kbar = model.kbar
    delta_s = load_N / sc.force / kbar
    e2 = _two_sided(ste / sc.length)
    kap = wave.two_sided()
    one_kap = kap.copy()
    one_kap[(one_kap.size - 1) // 2] += 1.0
    # g = k̄[(1 + κ)·e − κ·δ_s]: a product of two Fourier series is the convolution of their coefficients
    g_all = kbar * (np.convolve(one_kap, e2) - delta_s * np.pad(kap, (e2.size - 1) // 2))
    # outputs: journals of bearings on springs (their load = bearing matrices × deflection)
    sup = [(nm, i, b, rows @ drive.red.T @ model.X) for nm, i, b, rows in drive.mats.supports]
    rows = np.vstack([r for *_, r in sup]) if sup else None
    ng = 1 << max(6, math.ceil(math.log2(8 * (H + wave.two_sided().size + e2.size))))
    out = {k: np.zeros((sp.size, H + 1), complex) for k in ("dte", "force")}
    stats = np.zeros((sp.size, 4))
    loads = {nm: np.zeros((sp.size, H + 1, 2), complex) for nm, *_ in sup}
    for j, om in enumerate(sp):
        wm = teeth * om
        forces = []
        for HH in (max(1, H // 2), H):
            g = _window(g_all, HH)
            delta, ob = solve_harmonics(model, om, wm, wave if parametric else MeshWave(), g, HH, rows if HH == H else None)
            d_tot = delta.copy()
            d_tot[HH] += delta_s
            # mesh force km(θ)·(δ − e): the product on a grid, its harmonics by FFT (the grid resolves them)
            x = _grid_values(d_tot, ng) - _grid_values(e2, ng)
            if parametric:
                F = kbar * wave.values(2 * math.pi * np.arange(ng) / ng) * x
            else:  # the constant spring on the deflection less the equivalent (loaded) STE g/k̄
                F = kbar * _grid_values(d_tot, ng) - _grid_values(g, ng)
            Fk = np.fft.rfft(F) / ng
            forces.append(Fk[: HH + 1] * np.r_[1.0, 2 * np.ones(HH)])
        dgrid = _grid_values(d_tot, ng)
        out["dte"][j] = np.r_[d_tot[H], 2 * d_tot[H + 1 :]] * sc.length
        out["force"][j] = forces[1] * sc.force
        stats[j] = (np.ptp(dgrid) * sc.length, F.max() * sc.force, F.min() * sc.force,
                    np.abs(forces[1][: forces[0].size] - forces[0]).max() / max(np.abs(forces[1][1:]).max(initial=0.0), np.abs(forces[1]).max() * 1e-300, 1e-300))  # fmt: skip
        if ob is not None:
            for s, (nm, i, b, _) in enumerate(sup):
                w = ob[2 * s : 2 * s + 2] * sc.length  # (2, 2H + 1) journal (y, z) in m
                kk, cc = (np.asarray(a, float) for a in b.matrices_at(drive.journal_rpm(i, om)))
                for kx in range(H + 1):
                    fk = (kk + 1j * kx * wm / sc.time * cc) @ w[:, H + kx]
                    loads[nm][j, kx] = fk * (1.0 if kx == 0 else 2.0)
        if progress:
            progress(j + 1, sp.size)
    rpm = np.asarray(sc.speed_rad_s(sp)) * 60 / (2 * math.pi)
    return MeshResponse(rpm, teeth * rpm / 60, teeth, H, wave.label, float(load_N), float(damping), int(model.w.size),
                        out["dte"], out["force"], stats[:, 0], stats[:, 1], stats[:, 2], stats[:, 3], loads)  # fmt: skip
