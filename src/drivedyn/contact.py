"""Contact loss: time integration of a gear mesh with backlash (a piecewise-linear mesh spring).

The linear answers of :mod:`drivedyn.mesh_response` hold while the mesh force stays positive.  Past
that the teeth separate: with x = δ_s + δ − e the mesh deflection less the transmission error
(δ_s = W/k̄ the static deflection under the load W) and a backlash b, the tooth force is

    F = km(θ)·x         x ≥ 0          drive-side contact
    F = 0               −b < x < 0     teeth apart (separation)
    F = km(θ)·(x + b)   x ≤ −b         back-side contact (impact)

and the drive's dynamic deflection about its static state obeys (the notation of mesh_response)

    M q̈ + D q̇ + K q = −[F − k̄·(δ_s + cᵀq)]·c,

linear again (and identical to the harmonic balance) while x stays ≥ 0.  It is integrated with
scipy's DOP853 in the modes kept by :class:`~drivedyn.mesh_response.MeshModel`, each switch of the
force law located as an event (so that the integrator never steps across a kink blindly).  A speed
sweep continues from the state reached at the previous speed, upwards and downwards: where the
two branches differ the response jumps (the softening of a mesh that loses contact).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .mesh_response import MeshModel, MeshWave

__all__ = ["ContactSweep", "contact_sweep", "integrate_contact"]


@dataclass
class PeriodicState:
    """Statistics of the last recorded mesh periods at one speed (dimensionless unless named)."""

    x_min: float  # smallest x = δ_s + δ − e over the record
    x_max: float
    force_max: float  # largest tooth force (dimensionless force)
    force_min: float
    separated_fraction: float  # share of the record with the teeth apart (−b < x < 0)
    back_fraction: float  # share in back-side contact (x <= −b)
    separations: int  # separations (x falling through 0) over the record
    impacts: int  # back-side impacts (x falling through −b) over the record
    rms: float  # root mean square of x − mean
    dte_min: float = 0.0  # smallest δ_s + δ (the dynamic transmission error, the STE not subtracted)
    dte_max: float = 0.0


def _force_law(kbar: float, b: float):
    def F(km_rel: np.ndarray | float, x: np.ndarray | float):
        x = np.asarray(x, float)
        return kbar * km_rel * np.where(x >= 0, x, np.where(x > -b, 0.0, x + b))

    return F


def integrate_contact(model: MeshModel, speed: float, teeth: int, *, wave: MeshWave | None = None, ste: Sequence[complex] = (),
                      delta_s: float = 0.0, backlash: float = math.inf, periods: int = 100, record: int = 10, y0=None,
                      samples: int = 64, rtol: float = 1e-8) -> tuple[PeriodicState, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Integrate ``periods`` mesh periods from state ``y0`` (default rest); statistics over the last
    ``record``.  Dimensionless (the drive's scales): ``ste`` complex amplitudes of mesh orders 1, 2, …,
    ``delta_s`` static deflection, ``backlash`` b (inf: a one-sided contact that never hits the back).
    Returns (statistics, final state, sample times of the record, x at those times)."""
    wave = MeshWave() if wave is None else wave
    if not (isinstance(periods, int) and isinstance(record, int) and 1 <= record <= periods):
        raise InputError("record", record, f"an integer within 1..periods ({periods})")
    if not backlash > 0:
        raise InputError("backlash", backlash, "> 0")
    K, D = model.matrices(speed)
    c, kb = model.c, model.kbar
    m = c.size
    wm = teeth * speed
    T = 2 * math.pi / wm
    ste = np.asarray(ste, complex)
    n_e = np.arange(1, ste.size + 1)
    F = _force_law(kb, backlash)

    orders = np.arange(1, len(wave.orders) + 1)
    a_w = np.asarray(wave.orders, complex)

    def x_of(t, y):
        th = wm * t
        e = (ste @ np.exp(1j * n_e * th)).real if ste.size else 0.0
        return delta_s + c @ y[:m] - e, th

    def rhs(t, y):
        # scalar arithmetic on the mesh: this runs tens of thousands of times per speed
        th = wm * t
        d = delta_s + c @ y[:m]  # δ_s + δ
        x = d - ((ste @ np.exp(1j * n_e * th)).real if ste.size else 0.0)
        km = 1.0 + (a_w @ np.exp(1j * orders * th)).real if a_w.size else 1.0
        f = kb * km * (x if x >= 0 else (0.0 if x > -backlash else x + backlash)) - kb * d
        out = np.empty(2 * m)
        out[:m] = y[m:]
        out[m:] = -D @ y[m:] - K @ y[:m] - c * f
        return out

    def contact(t, y):
        return x_of(t, y)[0]

    def back(t, y):
        return x_of(t, y)[0] + backlash

    contact.direction, back.direction = -1, -1  # count the falls: separations, impacts
    y = np.zeros(2 * m) if y0 is None else np.asarray(y0, float)
    t0, t_rec = 0.0, (periods - record) * T
    events = [contact] + ([back] if math.isfinite(backlash) else [])
    scale = max(abs(delta_s), float(np.abs(ste).max(initial=0.0)), 1e-300)
    atol = np.concatenate([np.full(m, scale), np.full(m, scale * max(wm, float(model.w.max(initial=1.0))))]) * rtol * 1e-2
    if t_rec > 0:  # settle (no samples kept)
        y = _solve(rhs, (t0, t_rec), y, rtol, atol, T, None, ()).y[:, -1]
    ts = np.minimum(t_rec + T * np.arange(record * samples + 1) / samples, periods * T)  # the span's end included: the final state
    sol = _solve(rhs, (t_rec, periods * T), y, rtol, atol, T, ts, events)
    xs = np.array([x_of(t, sol.y[:, j])[0] for j, t in enumerate(sol.t)])[:-1]
    fs = F(wave.values(wm * sol.t[:-1]), xs)
    n_sep = int(sol.t_events[0].size)
    n_imp = int(sol.t_events[1].size) if len(sol.t_events) > 1 else 0
    stats = PeriodicState(float(xs.min()), float(xs.max()), float(fs.max()), float(fs.min()), float(np.mean((xs < 0) & (xs > -backlash))),
                          float(np.mean(xs <= -backlash)), n_sep, n_imp, float(np.std(xs)))  # fmt: skip
    dte = xs + ((np.exp(1j * np.outer(wm * sol.t[:-1], n_e)) @ ste).real if ste.size else 0.0)
    stats.dte_min, stats.dte_max = float(dte.min()), float(dte.max())
    return stats, sol.y[:, -1], sol.t[:-1], xs


def _solve(rhs, span, y, rtol, atol, T, t_eval, events):
    from scipy.integrate import solve_ivp

    # at most T/32 a step: the kinks of the force law and of a rectangular stiffness wave are not stepped over
    sol = solve_ivp(rhs, span, y, method="DOP853", t_eval=t_eval, events=list(events) or None, rtol=rtol, atol=atol, max_step=T / 32)
    if not sol.success:
        raise InputError("contact integration", sol.message, "an integrable case (fewer modes, more damping)")
    return sol


@dataclass
class ContactSweep:
    """Speed sweep up and down with backlash: per speed and direction, the periodic-state statistics (SI)."""

    speeds_rpm: np.ndarray
    up: list[PeriodicState]
    down: list[PeriodicState]  # in the order of speeds_rpm (integrated from the top speed down)
    length_m: float  # the drive's length scale (x in m = x · length_m)
    force_N: float  # force per unit dimensionless force
    load_N: float
    backlash_m: float
    linear_contact_loss: np.ndarray | None = None  # where the harmonic balance predicts a negative force

    def _col(self, branch, name, scale=1.0):
        return np.array([getattr(s, name) * scale for s in branch])

    @property
    def separated_up(self) -> np.ndarray:
        return self._col(self.up, "separated_fraction") + self._col(self.up, "back_fraction") > 0

    @property
    def separated_down(self) -> np.ndarray:
        return self._col(self.down, "separated_fraction") + self._col(self.down, "back_fraction") > 0

    def dte_pp_m(self, branch: str = "up") -> np.ndarray:
        """Peak-to-peak dynamic transmission error δ_s + δ (m) per speed on one branch."""
        b = self.up if branch == "up" else self.down
        return (self._col(b, "dte_max") - self._col(b, "dte_min")) * self.length_m

    def jumps(self, rel: float = 0.05) -> np.ndarray:
        """Speeds (rpm) where the up and down branches differ by more than ``rel`` of the larger: the
        multi-valued (hysteresis) region between a jump up and a jump down."""
        a, b = self.dte_pp_m("up"), self.dte_pp_m("down")
        return self.speeds_rpm[np.abs(a - b) > rel * np.maximum(a, b)]

    def to_dict(self) -> dict:
        def branch(b):
            return {"dte_peak_to_peak_m": [(s.dte_max - s.dte_min) * self.length_m for s in b],
                    "tooth_deflection_min_m": [s.x_min * self.length_m for s in b],
                    "mesh_force_max_N": [s.force_max * self.force_N for s in b],
                    "separated_fraction": [s.separated_fraction for s in b], "back_contact_fraction": [s.back_fraction for s in b],
                    "separations": [s.separations for s in b], "impacts": [s.impacts for s in b]}  # fmt: skip

        out = {"speeds_rpm": self.speeds_rpm.tolist(), "load_N": self.load_N,
               "backlash_m": None if not math.isfinite(self.backlash_m) else self.backlash_m,
               "up": branch(self.up), "down": branch(self.down), "hysteresis_rpm": self.jumps().tolist()}  # fmt: skip
        if self.linear_contact_loss is not None:
            out["linear_predicts_contact_loss"] = self.linear_contact_loss.tolist()
        return out

    def plot(self, path: str, title: str = "") -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4.2), layout="constrained")
        ax.plot(self.speeds_rpm, self.dte_pp_m("up") * 1e6, "-o", ms=3, label="sweep up")
        ax.plot(self.speeds_rpm, self.dte_pp_m("down") * 1e6, "--s", ms=3, mfc="none", label="sweep down")
        sep = self.separated_up | self.separated_down
        if sep.any():
            ax.plot(self.speeds_rpm[sep], np.maximum(self.dte_pp_m("up"), self.dte_pp_m("down"))[sep] * 1e6, "x", color="k",
                    label="teeth separate")  # fmt: skip
        ax.set_xlabel("shaft-1 speed (rpm)")
        ax.set_ylabel("dynamic transmission error p-p (µm)")
        ax.set_title(title or "mesh with backlash: speed sweep up and down", fontsize=10)
        ax.legend(fontsize=8)
        fig.savefig(path, dpi=120)
        plt.close(fig)


def contact_sweep(drive, teeth: int, speeds, *, wave: MeshWave | None = None, ste_m: Sequence[complex] = (), load_N: float = 0.0,
                  backlash_m: float = math.inf, damping: float = 0.02, modes: int = 8, mesh: str | None = None,
                  periods: int = 80, record: int = 10, rtol: float = 1e-7, linear_check: bool = True,
                  progress=None) -> ContactSweep:  # fmt: skip
    """Speed sweep of ``drive`` with a backlash mesh, up then down, each speed continued from the
    last state.  Arguments as in :func:`~drivedyn.mesh_response.mesh_response`; ``backlash_m`` the
    total backlash b (m, inf: one-sided contact); ``modes``: undamped modes at rest kept; ``periods``
    mesh periods per speed of which the last ``record`` are kept (the first settle the transient)."""
    from .mesh_response import mesh_response

    sp = np.atleast_1d(np.asarray(speeds, float))
    if sp.ndim != 1 or not sp.size or not np.all(np.isfinite(sp)) or not np.all(sp > 0):
        raise InputError("speeds", sp.tolist(), "finite speeds > 0")
    if not (math.isfinite(load_N) and load_N > 0):
        raise InputError("load", load_N, "a static mesh force > 0 N (the teeth are held in contact by the load)")
    if not backlash_m > 0:
        raise InputError("backlash", backlash_m, "> 0 m (inf: one-sided contact)")
    model = MeshModel.of(drive, mesh, modes, damping)
    sc = drive.scales
    ds = load_N / sc.force / model.kbar
    ste = np.asarray(ste_m, complex) / sc.length
    b = backlash_m / sc.length
    up, down = [], [None] * sp.size
    y = None
    order = np.argsort(sp)
    for n, j in enumerate(order):
        st, y, *_ = integrate_contact(model, float(sp[j]), teeth, wave=wave, ste=ste, delta_s=ds, backlash=b, periods=periods,
                                      record=record, y0=y, rtol=rtol)  # fmt: skip
        up.append((j, st))
        if progress:
            progress(n + 1, 2 * sp.size)
    for n, j in enumerate(order[::-1]):
        st, y, *_ = integrate_contact(model, float(sp[j]), teeth, wave=wave, ste=ste, delta_s=ds, backlash=b, periods=periods,
                                      record=record, y0=y, rtol=rtol)  # fmt: skip
        down[j] = st
        if progress:
            progress(sp.size + n + 1, 2 * sp.size)
    ups = [None] * sp.size
    for j, st in up:
        ups[j] = st
    lin = None
    if linear_check:
        lin = mesh_response(drive, teeth, sp, wave=wave, ste_m=ste_m, load_N=load_N, damping=damping, harmonics=24, mesh=mesh,
                            modes=modes).contact_loss  # fmt: skip
    rpm = np.asarray(sc.speed_rad_s(sp)) * 60 / (2 * math.pi)
    return ContactSweep(rpm, ups, down, sc.length, sc.force * 1.0, float(load_N), float(backlash_m), lin)
