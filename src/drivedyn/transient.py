"""Run-up transient: time integration of the modal model through critical speeds.

Shaft 1 accelerates at a constant rate, Ω(t) = Ω0 + a·t, the angle turned is φ(t) = Ω0·t + a·t²/2.
Every excitation is a harmonic of that angle, of order k (signed, in orders of shaft 1), so its
phase is integrated from the varying speed, not taken as k·Ω·t:

* an unbalance U at angle φu on a shaft of signed speed ratio r (k = r) loads the shaft with the
  inertial reaction of its mass point, F = −Re[U·e^{iφu}·(y − i·z)·d²/dt² e^{ikφ}], i.e.

      F(t) = U·[k²φ̇²·(cos ψ, sin ψ) − k·φ̈·(−sin ψ, cos ψ)],   ψ = k·φ + φu   (in y, z),

  the centrifugal term and the tangential one of the angular acceleration;
* an :class:`~drivedyn.analysis.STE` (mesh transmission error e(t) = E0·cos kφ, k the mesh order,
  N1 for a gear of N1 teeth on shaft 1), a :class:`~drivedyn.analysis.ShaftTorque` or a
  :class:`~drivedyn.analysis.ShaftForce` of amplitude F: Re[F·e^{ikφ}] (F as
  :meth:`Drive.load_vector` gives it, its phase included), the same amplitude at every speed, as
  ``drivedyn runup`` takes it.

The reduced equations M q̈ + D(Ω) q̇ + K(Ω) q = f(t), D = ΩG + C (+ bearings by coefficients),
K = K (+ bearings), are projected on the lowest ``modes`` undamped modes at the start speed
(mass-normalised, q = Φη), with a modal damping ratio ζ (``damping``) added as 2ζω_k on each of
them that has no damping of its own (diag(ΦᵀDΦ)_k ≤ 1e-8·2ω_k at the start speed, D the drive's
damping; as :meth:`Drive.response` and ``drivedyn runup`` add it only to modes with no growth
rate of their own) — and integrated by an
explicit Runge–Kutta method of order 8 (scipy's DOP853) with the work of the forces and the
dissipated energy carried as two more states, so that the energy balance E(t) = W_in(t) − W_diss(t)
is checkable (:attr:`RunupTransient.energy_error`).

The envelope of a station's orbit is the largest radius √(y² + z²) within each period of the
slowest excitation order (a revolution of shaft 1 for an unbalance on it), at the speed where it occurs (of an output, the largest |x|).  The steady state
of the same modal model at each speed (:meth:`RunupTransient.steady_state`, every harmonic solved in
the frequency domain and summed over one revolution) is the limit of an infinitely slow run-up: a
fast run-up peaks later (at a higher speed) and lower; a slow one follows it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError, require_positive
from .solve import symmetric_modes
from .unbalance import Unbalance, _describe, _shaft_rows, _station_rows

__all__ = ["RunupTransient", "runup_transient"]

#: samples of the steady-state response per period of the highest order (the envelope over a revolution)
_STEADY_SAMPLES = 64


@dataclass
class RunupTransient:
    """Time history of a run-up (SI): time, shaft-1 speed, station displacements, outputs, energies."""

    time_s: np.ndarray
    speed_rpm: np.ndarray
    stations: dict[str, np.ndarray]  # name -> (2, nt) y, z displacement (m)
    energy_J: np.ndarray  # kinetic + strain energy of the modal model
    work_in_J: np.ndarray  # work done by the excitation forces
    dissipated_J: np.ndarray  # energy dissipated by the damping
    revolutions: np.ndarray  # revolutions of shaft 1 (φ/2π)
    outputs: dict[str, np.ndarray] = field(default_factory=dict)  # name with unit (mesh_force_N, disk1_torsion_rad) -> (nt,)
    acceleration_rpm_per_s: float = 0.0
    damping: float = 0.0
    system: str = "drive"
    _model: object = field(default=None, repr=False, compare=False)

    @property
    def energy_error(self) -> float:
        """max |E − (W_in − W_diss)| / max |W_in| over the run (round-off and integration error)."""
        scale = max(float(np.abs(self.work_in_J).max()), 1e-300)
        return float(np.abs(self.energy_J - (self.work_in_J - self.dissipated_J)).max() / scale)

    def _series(self, name: str) -> np.ndarray:
        if name in self.stations:
            return np.hypot(*self.stations[name])
        if name in self.outputs:
            return np.abs(self.outputs[name])
        raise InputError("station", name, f"one of {sorted(self.stations) + sorted(self.outputs)}")

    @property
    def cycles(self) -> np.ndarray:
        """Periods of the slowest excitation order elapsed (revolutions of shaft 1 for an unbalance on it)."""
        return self.revolutions * float(np.abs(self._model.k).min()) if self._model is not None else self.revolutions

    def envelope(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(speed in rpm, largest orbit radius in m) of station ``name`` per period of the slowest excitation
        order (per revolution of shaft 1 for an unbalance on it, per mesh period for an STE alone); of an
        output (``mesh_force_N``), its largest magnitude.  The speed is that of the largest sample (not the
        period's mean: near a resonance the amplitude changes within a period)."""
        r = self._series(name)
        rev = np.floor(self.cycles).astype(int)
        edges = np.flatnonzero(np.diff(rev)) + 1
        top = [g[np.argmax(r[g])] for g in np.split(np.arange(r.size), edges) if g.size]
        return self.speed_rpm[top], r[top]

    def peak(self, name: str) -> tuple[float, float]:
        """(speed in rpm, radius in m or the output's unit) of the envelope's maximum."""
        sp, env = self.envelope(name)
        k = int(np.argmax(env))
        return float(sp[k]), float(env[k])

    def steady_state(self, name: str, speeds_rpm) -> np.ndarray:
        """The steady-state envelope of the same modal model (same modes and damping) at constant
        speeds: every harmonic solved in the frequency domain, their sum's largest value over a
        revolution of shaft 1 (the limit of an infinitely slow run-up; without the tangential force)."""
        self._series(name)  # the name is known
        return self._model.steady(name, np.atleast_1d(np.asarray(speeds_rpm, dtype=float)))

    def names(self) -> list[str]:
        """Stations, then the outputs the excitation reaches (mesh forces first): the largest in the drive's
        own units (deflection / L1, force / its scale) above 1e-9 of the largest of all, not the round-off
        of an output it does not reach (the torsion of a rotor under unbalance)."""
        size = {nm: float(self._series(nm).max()) / self._model.rows[nm][2] for nm in [*self.stations, *self.outputs]}
        top = max(size.values(), default=0.0)
        reached = [nm for nm in self.outputs if size[nm] > 1e-9 * top]
        return list(self.stations) + sorted(reached, key=lambda nm: (not nm.startswith("mesh_force"), not nm.startswith("mesh")))

    def unit(self, name: str) -> str:
        """SI unit of a station's radius (m) or an output (the suffix of its name: mesh_force_N -> N)."""
        return "m" if name in self.stations else name.rsplit("_", 1)[1]

    def to_dict(self, steady_speeds_rpm=None) -> dict:
        """What ``drivedyn runup --acceleration`` prints as JSON (SI, speeds in rpm): per station
        (output) the envelope and the steady state at the envelope's speeds, the steady state also on
        ``steady_speeds_rpm`` (default 401 speeds over the run), and per name the peak of each and the lag."""
        fine = np.linspace(self.speed_rpm[0], self.speed_rpm[-1], 401) if steady_speeds_rpm is None else np.asarray(steady_speeds_rpm, float)
        names = self.names()
        peaks, stations, outputs, curve = [], {}, {}, {}
        sp = None
        units = {}
        for nm in names:
            sp, env = self.envelope(nm)
            ss, ssf = self.steady_state(nm, sp), self.steady_state(nm, fine)
            k, j = int(np.argmax(env)), int(np.argmax(ssf))
            units[nm] = self.unit(nm)
            peaks.append({"name": nm, "speed_rpm": float(sp[k]), "amplitude": float(env[k]), "steady_state_speed_rpm": float(fine[j]),
                          "steady_state_amplitude": float(ssf[j]), "unit": units[nm], "lag_rpm": float(sp[k] - fine[j]),
                          "amplitude_ratio": float(env[k] / ssf[j]) if ssf[j] > 0 else None})  # fmt: skip
            # as `drivedyn runup` and `response` print an output: its values and their "unit"
            (stations if nm in self.stations else outputs)[nm] = {"envelope": env.tolist(), "steady_state": ss.tolist(), "unit": units[nm]}
            curve[nm] = ssf.tolist()
        return {"system": self.system, "acceleration_rpm_per_s": self.acceleration_rpm_per_s, "damping_ratio": self.damping,
                "modes": self._model.modes, "excitations": self._model.described, "speeds_rpm": [] if sp is None else sp.tolist(),
                "stations": stations, "outputs": outputs, "steady_state": {"speeds_rpm": fine.tolist(), "values": curve, "units": units}, "peaks": peaks,
                "energy_balance_error": self.energy_error, "time_s": float(self.time_s[-1]), "revolutions": float(self.revolutions[-1])}  # fmt: skip

    def table(self, steady_speeds_rpm=None) -> str:
        """Peaks of every station and output against the steady state, and the energy balance."""
        d = self.to_dict(steady_speeds_rpm)
        lines = [(f"Run-up transient of {self.system!r}: {self.speed_rpm[0]:.6g} … {self.speed_rpm[-1]:.6g} rpm at "
                  f"{self.acceleration_rpm_per_s:.6g} rpm/s ({d['time_s']:.4g} s, {d['revolutions']:.6g} revolutions of shaft 1), "
                  f"{d['modes']} modes, modal damping ratio {self.damping:g}"),
                 "excitation: " + "; ".join(d["excitations"]),
                 f"{'station / output':<30} {'unit':>4} {'peak':>11} {'at rpm':>9} {'steady peak':>11} {'at rpm':>9} {'lag rpm':>8} {'ratio':>6}"]  # fmt: skip
        from .plot.response import display_unit  # µm, mrad: as the figures and other tables show them

        for p in d["peaks"]:
            unit, f = display_unit(p["unit"])
            ratio = "-" if p["amplitude_ratio"] is None else f"{p['amplitude_ratio']:.3g}"
            lines.append(f"{p['name']:<30} {unit:>4} {p['amplitude'] * f:>11.5g} {p['speed_rpm']:>9.6g} {p['steady_state_amplitude'] * f:>11.5g} "
                         f"{p['steady_state_speed_rpm']:>9.6g} {p['lag_rpm']:>8.4g} {ratio:>6}")  # fmt: skip
        lines.append(f"energy balance |E − (W_in − W_diss)| / max W_in = {self.energy_error:.2g}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.table()

    def plot(self, target=None, names: Sequence[str] | None = None, steady_speeds_rpm=None):
        """Envelope against speed of the stations (two) and reached outputs (two), the steady state beside it."""
        from .plot.response import display_unit
        from .plot.style import figure

        if names is None:
            every = self.names()
            names = [nm for nm in every if nm in self.stations][:2] + [nm for nm in every if nm not in self.stations][:2]
        names = list(names)
        fine = np.linspace(self.speed_rpm[0], self.speed_rpm[-1], 401) if steady_speeds_rpm is None else np.asarray(steady_speeds_rpm, float)
        fig, axes = figure(len(names), 1, width=8.0, height=2.4 * len(names) + 0.4, sharex=True)
        axes = np.atleast_1d(axes)
        for ax, nm in zip(axes, names):
            sp, env = self.envelope(nm)
            unit = self.unit(nm)
            shown, factor = display_unit(unit)
            ss = self.steady_state(nm, fine)
            ax.plot(fine, ss * factor, color="0.45", ls="--", lw=1.2, label="steady state")
            ax.plot(sp, env * factor, color="tab:blue", lw=1.2, label=f"run-up at {self.acceleration_rpm_per_s:.4g} rpm/s")
            k, j = int(np.argmax(env)), int(np.argmax(ss))
            ax.plot(sp[k], env[k] * factor, "o", color="tab:blue", ms=4)
            ax.plot(fine[j], ss[j] * factor, "o", color="0.45", ms=4)
            stem = f"{nm}: orbit radius" if nm in self.stations else nm.removesuffix(f"_{unit}")
            ax.set_ylabel(f"{stem.replace('_', ' ')} ({shown})", fontsize=8)
            ax.set_title(f"{nm}: peak {env[k] * factor:.4g} {shown} at {sp[k]:.0f} rpm, steady {ss[j] * factor:.4g} {shown} at {fine[j]:.0f} rpm",
                         loc="left", fontsize=8)  # fmt: skip
            ax.legend(fontsize=7, loc="best")
        axes[-1].set_xlabel("speed of shaft 1 (rpm)")
        fig.suptitle(f"{self.system}: run-up envelope (energy balance error {self.energy_error:.1g})", fontsize=10)
        if target is None:
            return fig
        from .plot.style import save

        save(fig, target)
        return None


def _excitation_harmonic(drive, exc, order: float) -> tuple[np.ndarray, str]:
    """Force pattern (full coordinates, complex) of an STE, ShaftTorque or ShaftForce at ``order``, and a description."""
    from .analysis import STE, ShaftForce, ShaftTorque

    if not isinstance(exc, (STE, ShaftForce, ShaftTorque)):
        raise InputError("excitation", type(exc).__name__, "an STE, ShaftTorque or ShaftForce with its order")
    try:
        k = float(order)
    except (TypeError, ValueError):
        raise InputError("order", order, "a number: the excitation's order of shaft-1 speed") from None
    if not (math.isfinite(k) and k > 0):
        raise InputError("order", order, "> 0 (orders of shaft-1 speed)")
    sc = drive.scales
    if isinstance(exc, STE):
        what = f"STE {exc.amplitude(sc) * sc.length * 1e6:.4g} µm at mesh {exc.mesh!r}"
    elif isinstance(exc, ShaftTorque):
        what = f"torque {exc.amplitude(sc) * sc.rotational_stiffness:.4g} N m on shaft {exc.shaft}"
    else:
        what = f"force {exc.amplitude(sc) * sc.force:.4g} N on shaft {exc.shaft} ({exc.plane})"
    return np.asarray(drive.load_vector(exc), dtype=complex), f"{what}, order {k:g}"


class _Model:
    """The modal model of a run-up: matrices at a speed, the harmonics of the excitation, output rows."""

    def __init__(self, drive, Phi, w2, zeta, harmonics, rows, ste, modes, described, Ks):
        sc = drive.scales
        self.drive, self.sc, self.modes, self.described, self.Phi = drive, sc, modes, described, Phi
        self.G = Phi.T @ drive.G @ Phi
        self.C0 = Phi.T @ drive.C @ Phi + np.diag(2.0 * zeta * np.sqrt(np.maximum(w2, 0.0)))  # zeta: per mode
        self.K0 = Phi.T @ drive.K @ Phi
        self.Kq = None if drive.Kq is None else Phi.T @ drive.Kq @ Phi  # internal damping: circulatory, ∝ speed
        TPhi = drive.red.T @ Phi
        self.brg = [(i, b, r @ TPhi) for _, i, b, r in drive.coefficient_bearings]
        self.k = np.array([h[0] for h in harmonics])  # signed orders of shaft-1 speed
        self.F = np.array([h[1] @ TPhi for h in harmonics]).reshape(len(harmonics), modes)  # modal force per harmonic
        self.unb = np.array([h[2] for h in harmonics], dtype=bool)  # unbalance: the inertial reaction −U·d²/dt² e^{ikφ}
        self.ste = ste  # per harmonic: (mesh name, E0) of an STE, or None
        # residual flexibility of the modes left out (mode-acceleration correction): the static response
        # (K⁻¹ − Φ Λ⁻¹ Φᵀ) f of each harmonic's pattern, added quasi-statically to every output.  An STE
        # loads the stiff mesh spring, whose static deflection the lowest modes alone miss (35 % of
        # the mesh force with 10 of 53 modes in tests/test_transient.py)
        P = np.array([drive.red.T.T @ h[1] for h in harmonics]).T.reshape(-1, len(harmonics))
        resid = drive.red.T @ (np.linalg.solve(Ks, P) - Phi @ ((Phi.T @ P) / w2[:, None]))  # full coordinates
        self.rows = {nm: (R, resid_rows @ resid, f, km, mesh) for nm, (R, resid_rows, f, km, mesh) in rows.items()}

    def _bearings(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """Modal damping and stiffness of the bearings by coefficients at the (dimensionless) speed of shaft 1."""
        m, st = self.modes, self.sc.translational_stiffness
        D, K = np.zeros((m, m)), np.zeros((m, m))
        for i, b, R in self.brg:
            k, c = b.matrices_at(self.drive.journal_rpm(i, speed))
            K += R.T @ np.asarray(k) @ R / st
            D += R.T @ np.asarray(c) @ R / (st * self.sc.time)
        return D, K

    def tabulate(self, lo: float, hi: float) -> None:
        """Bearing matrices over the run's speeds [lo, hi] once: the coefficients are interpolated linearly in
        journal speed, so the modal matrices are piecewise linear in Ω with knots at the tables' speeds, and
        their values at the knots interpolated linearly are exact (no per-step table look-up)."""
        self.knots = None
        if not self.brg:
            return
        w = {lo, hi}
        for i, b, _ in self.brg:
            r = abs(float(self.drive.speed_ratios[i]))
            if b.kind == "coefficients" and r > 0:
                w |= {v * math.pi / 30 * self.sc.time / r for v in b.coefficients.speeds_rpm if lo < v * math.pi / 30 * self.sc.time / r < hi}
        self.knots = np.array(sorted(w))
        tab = [self._bearings(x) for x in self.knots]
        self.Dk, self.Kk = np.array([t[0] for t in tab]), np.array([t[1] for t in tab])

    def _segment(self, speed: float) -> tuple[int, float] | None:
        kn = getattr(self, "knots", None)
        if kn is None or kn.size < 2 or not kn[0] <= speed <= kn[-1]:
            return None
        j = int(min(max(np.searchsorted(kn, speed, side="right") - 1, 0), kn.size - 2))
        return j, (speed - kn[j]) / (kn[j + 1] - kn[j])

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """Modal damping and stiffness matrices at the (dimensionless) speed of shaft 1."""
        D, K = self.C0 + speed * self.G, self.K0 if self.Kq is None else self.K0 + speed * self.Kq
        if self.brg:
            seg = self._segment(speed)
            if seg is None:
                Db, Kb = self._bearings(speed)
            else:
                j, t = seg
                Db, Kb = self.Dk[j] + t * (self.Dk[j + 1] - self.Dk[j]), self.Kk[j] + t * (self.Kk[j + 1] - self.Kk[j])
            D, K = D + Db, K + Kb
        return D, K

    def stiffness_rate(self, speed: float) -> np.ndarray:
        """dK/dΩ of the bearings by coefficients (on a knot: the slope of the segment above it)."""
        seg = self._segment(speed)
        if seg is None:
            h = 1e-6 * max(abs(speed), 1e-3)
            return (self._bearings(speed + h)[1] - self._bearings(speed - h)[1]) / (2 * h)
        j = seg[0]
        return (self.Kk[j + 1] - self.Kk[j]) / (self.knots[j + 1] - self.knots[j])

    def factors(self, phi, dphi, ddphi) -> np.ndarray:
        """Time factor of each harmonic's force pattern: e^{ikφ}, times k²φ̇² − ikφ̈ for an unbalance (harmonics × times)."""
        phi, dphi, ddphi = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=float)) for v in (phi, dphi, ddphi)))
        k, unb = self.k[:, None], self.unb[:, None]
        return np.exp(1j * k * phi[None, :]) * np.where(unb, k**2 * dphi[None, :] ** 2 - 1j * k * ddphi[None, :], 1.0)

    def force(self, phi: float, dphi: float, ddphi: float) -> np.ndarray:
        return (self.factors(phi, dphi, ddphi)[:, 0] @ self.F).real

    def mesh_error(self, mesh: str, phi: np.ndarray) -> np.ndarray:
        """The STE e(t) of a mesh (dimensionless), summed over its harmonics."""
        e = np.zeros_like(phi)
        for h, s in enumerate(self.ste):
            if s is not None and s[0] == mesh:
                e += s[1] * np.cos(self.k[h] * phi)
        return e

    def value(self, name: str, eta: np.ndarray, phi: np.ndarray, dphi: np.ndarray, ddphi: float) -> np.ndarray:
        """A station's (2, nt) displacement or an output's (nt,) time history in SI."""
        R, Rres, factor, km, mesh = self.rows[name]
        x = R @ eta + (Rres @ self.factors(phi, dphi, ddphi)).real
        if km is not None:  # mesh force: the spring carries the deflection less the transmission error
            x = km * (x - self.mesh_error(mesh, phi))
        return x[0] * factor if R.shape[0] == 1 else x * factor

    def steady(self, name: str, rpm: np.ndarray) -> np.ndarray:
        R, Rres, factor, km, mesh = self.rows[name]
        T0 = self.sc.time
        kmax = float(np.abs(self.k).max())
        phi = np.linspace(0.0, 2 * math.pi, max(int(_STEADY_SAMPLES * max(kmax, 1.0)), _STEADY_SAMPLES), endpoint=False)
        out = np.zeros(rpm.size)
        for j, n in enumerate(rpm):
            w = n * math.pi / 30 * T0
            D, K = self.matrices(w)
            x = np.zeros((R.shape[0], phi.size))
            for h, k in enumerate(self.k):
                p = k * w
                amp = self.F[h] * (k**2 * w**2 if self.unb[h] else 1.0)
                X = R @ np.linalg.solve(K - p**2 * np.eye(K.shape[0]) + 1j * p * D, amp) + Rres[:, h] * (k**2 * w**2 if self.unb[h] else 1.0)
                if km is not None:
                    s = self.ste[h]
                    X = km * (X - (s[1] if s is not None and s[0] == mesh else 0.0))
                x += (X[:, None] * np.exp(1j * k * phi)[None, :]).real
            out[j] = float(np.sqrt((x**2).sum(axis=0)).max()) * factor
        return out


def runup_transient(
    drive,
    unbalances: Unbalance | Sequence[Unbalance],
    start_rpm: float,
    stop_rpm: float,
    acceleration_rpm_per_s: float,
    stations: Sequence[str] | None = None,
    modes: int = 20,
    samples_per_revolution: int = 32,
    rtol: float = 1e-9,
    *,
    excitations: Sequence[tuple] = (),
    damping: float = 0.0,
) -> RunupTransient:
    """Integrate a run-up of shaft 1 from ``start_rpm`` to ``stop_rpm`` at a constant rate (rpm/s).

    ``unbalances``: :class:`~drivedyn.unbalance.Unbalance` (one or several, ``[]`` for none); ``excitations``: pairs
    (excitation, order) of an :class:`~drivedyn.analysis.STE`, ``ShaftTorque`` or ``ShaftForce`` and its
    order of shaft-1 speed (the mesh order N1 for STE), its phase k·φ(t) integrated from the speed.
    ``modes``: undamped modes at the start speed kept in the modal model (rigid-body modes are
    deflated); ``damping``: modal damping ratio ζ on each of them that the drive's own damping leaves
    undamped, as :meth:`Drive.response` (0: the drive's own damping only).
    ``stations``: disks, bearings (SHAFT.left/right) or SHAFT@X (default: every disk, or the bearings);
    ``samples_per_revolution``: samples per period of the highest order at the top speed.
    The drive starts at rest in its static position (zero displacement and velocity).
    """
    from scipy.integrate import solve_ivp

    from .analysis import STE
    from .assemble import coupling_categories
    from .model import GearMesh
    from .results import SI_UNITS

    if drive.formulation != "inertial":
        raise InputError("formulation", drive.formulation, "'inertial' for a run-up transient (a fixed-frame model)")
    a_rpm = require_positive("acceleration", acceleration_rpm_per_s)
    if not (math.isfinite(start_rpm) and math.isfinite(stop_rpm) and 0 <= start_rpm < stop_rpm):
        raise InputError("speeds", (start_rpm, stop_rpm), "0 <= start < stop (rpm)")
    if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) or not 1 <= modes <= drive.dof:
        raise InputError("modes", modes, f"an integer within 1..{drive.dof}")
    modes = int(modes)
    if not (isinstance(damping, (int, float)) and math.isfinite(damping) and 0 <= damping < 1):
        raise InputError("damping", damping, "a modal damping ratio within [0, 1)")
    ubs = [unbalances] if isinstance(unbalances, Unbalance) else list(unbalances)
    excs = list(excitations)
    if not ubs and not excs:
        raise InputError("excitation", "none", "at least one unbalance or (excitation, order)")
    sc = drive.scales
    T0 = sc.time
    Ks = drive.stiffness_at(start_rpm * math.pi / 30 * T0)
    w2, Phi = symmetric_modes(drive.M, 0.5 * (Ks + Ks.T), modes)  # mass-normalised, at the start speed
    ratios = drive.speed_ratios
    # harmonics (signed order k, force pattern on the full coordinates, unbalance?) and the STE of each
    harmonics, ste, described = [], [], []
    for u in ubs:
        ru, rv, i = _station_rows(drive, u.disk) if u.disk is not None else _shaft_rows(drive, u.shaft, u.x, "unbalance.x")
        r = float(ratios[i])
        if r == 0.0:
            raise InputError("unbalance", u.disk or u.shaft, "on a shaft that spins")
        harmonics.append((r, u.amount / (sc.force * T0**2) * np.exp(1j * math.radians(u.phase_deg)) * (ru - 1j * rv), True))
        ste.append(None)
        described.append(f"unbalance {_describe(u)}")
    for item in excs:
        if not (isinstance(item, tuple) and len(item) == 2):
            raise InputError("excitations", item, "pairs (excitation, order), e.g. (STE('mesh', '1 um'), 23)")
        exc, order = item
        f, what = _excitation_harmonic(drive, exc, order)
        harmonics.append((float(order), f, False))
        ste.append((exc.mesh, exc.amplitude(sc)) if isinstance(exc, STE) else None)
        described.append(what)
    # output rows: stations (y, z) and the mesh, torsion outputs of Drive.output_rows, in SI
    TPhi = drive.red.T @ Phi
    names = list(stations) if stations is not None else [d.name for d in drive.system.disks] or [nm for nm, *_ in drive.mats.supports]  # fmt: skip
    sup = {nm: rows for nm, _, _, rows in drive.mats.supports}
    rows = {}
    for nm in names:
        ru, rv = (sup[nm][0], sup[nm][1]) if nm in sup else _station_rows(drive, nm)[:2]
        rows[nm] = (np.array([ru, rv]) @ TPhi, np.array([ru, rv]), sc.length, None, None)
    station_names = list(rows)
    out_rows, units = drive.output_rows()
    for nm, row in out_rows.items():
        if nm.startswith("mesh_deflection") or nm.endswith("_torsion"):
            si, attr = SI_UNITS[units[nm]]
            rows[f"{nm}_{si}"] = (row[None, :] @ TPhi, row[None, :], getattr(sc, attr) if attr else 1.0, None, None)
    for c in drive.system.couplings:
        if isinstance(c, GearMesh):
            suffix = coupling_categories(drive.system, c)["delta"].removeprefix("mesh")
            row = out_rows["mesh_deflection" + suffix][None, :]
            rows[f"mesh_force{suffix}_N"] = (row @ TPhi, row, sc.force,
                                             c.stiffness / sc.translational_stiffness, c.name)  # fmt: skip
    # modal damping only on the modes the drive leaves undamped (Drive.response: |Re λ| <= 1e-8·|λ|)
    w0 = start_rpm * math.pi / 30 * T0
    own = np.diag(Phi.T @ drive.damping_at(w0) @ Phi) / (2.0 * np.sqrt(np.maximum(w2, 1e-300)))
    zeta = np.where(np.abs(own) <= 1e-8, float(damping), 0.0)
    model = _Model(drive, Phi, w2, zeta, harmonics, rows, ste, modes, described, 0.5 * (Ks + Ks.T))
    # dimensionless speed and acceleration of shaft 1 (time unit T0)
    acc = a_rpm * math.pi / 30 * T0**2
    t_end = (stop_rpm - start_rpm) * math.pi / 30 * T0 / acc
    m = modes
    model.tabulate(w0, w0 + acc * t_end)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        eta, deta = x[:m], x[m : 2 * m]
        speed = w0 + acc * t
        D, K = model.matrices(speed)
        f = model.force(w0 * t + 0.5 * acc * t**2, speed, acc)
        # energy: d/dt(½η̇ᵀη̇ + ½ηᵀK_sym η) = fᵀη̇ − η̇ᵀD_sym η̇ − η̇ᵀK_skew η + ½ηᵀ(dK_sym/dt)η; the skew
        # part of D (gyroscopic) does no work, the skew part of K (circulatory) does
        loss = deta @ D @ deta + deta @ (0.5 * (K - K.T)) @ eta
        if model.brg:
            dK = model.stiffness_rate(speed) * acc
            loss -= 0.5 * eta @ (0.5 * (dK + dK.T)) @ eta
        return np.concatenate([deta, f - D @ deta - K @ eta, [f @ deta, loss]])

    # samples: a fixed count per period of the highest order at the top speed
    kmax = max(float(np.abs(model.k).max()), 1.0)
    revs = (w0 * t_end + 0.5 * acc * t_end**2) / (2 * math.pi)
    nt = int(min(max(revs * kmax * samples_per_revolution, 200), 2_000_000))
    t_eval = np.linspace(0.0, t_end, nt)
    top = (w0 + acc * t_end) * float(np.abs(model.k).max())  # highest forcing frequency
    # absolute tolerances from the size of the response: the largest force over the lowest stiffness
    ts = np.linspace(0.0, t_end, 64)
    fmax = max(float(np.abs(model.force(w0 * t + 0.5 * acc * t**2, w0 + acc * t, acc)).max()) for t in ts)
    disp = max(fmax / float(w2.min()), 1e-300)
    atol = np.concatenate([np.full(m, disp), np.full(m, disp * top), [fmax * disp, fmax * disp]]) * rtol * 1e-3
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * m + 2), method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol,
                    max_step=2 * math.pi / top / 8)  # fmt: skip
    if not sol.success:
        raise InputError("run-up", sol.message, "an integrable run-up (try fewer modes or a slower rate)")
    eta, deta = sol.y[:m], sol.y[m : 2 * m]
    if model.brg or model.Kq is not None:
        Ksym = [model.matrices(w0 + acc * t)[1] for t in sol.t]
        strain = np.array([0.5 * eta[:, j] @ (0.5 * (K + K.T)) @ eta[:, j] for j, K in enumerate(Ksym)])
    else:
        strain = 0.5 * np.einsum("it,ij,jt->t", eta, 0.5 * (model.K0 + model.K0.T), eta)
    energy = (0.5 * np.sum(deta**2, axis=0) + strain) * sc.force * sc.length
    phi = w0 * sol.t + 0.5 * acc * sol.t**2
    st = {nm: model.value(nm, eta, phi, w0 + acc * sol.t, acc) for nm in station_names}
    outs = {nm: model.value(nm, eta, phi, w0 + acc * sol.t, acc) for nm in rows if nm not in st}
    speed = (w0 + acc * sol.t) / T0 * 30 / math.pi
    return RunupTransient(sol.t * T0, speed, st, energy, sol.y[2 * m] * sc.force * sc.length, sol.y[2 * m + 1] * sc.force * sc.length,
                          phi / (2 * math.pi), outs, float(a_rpm), float(damping), drive.system.name, model)  # fmt: skip


def parse_acceleration(text: str, name: str = "--acceleration") -> float:
    """``"500 rpm/s"`` (or any angular acceleration pint converts, ``"50 rad/s^2"``) in rpm/s; a bare number is rpm/s."""
    from .config import quantity
    from .units import is_strict

    t = str(text).strip()
    try:
        float(t)
        bare = True
    except ValueError:
        bare = False
    if bare and is_strict():
        raise InputError(name, text, "given with a unit (--strict-units), e.g. '500 rpm/s'")
    try:
        value = quantity(t, "rpm/s")
    except ValueError as e:
        raise InputError(name, text, f"an angular acceleration such as '500 rpm/s' ({e})") from None
    if not (math.isfinite(value) and value > 0):
        raise InputError(name, text, "> 0, e.g. '500 rpm/s'")
    return value


def transient_command(setup, drive, rpm, acceleration_text, excitations, orders, disks, amounts, phases, stations, modes, damping, as_json, plot):
    """``drivedyn runup --acceleration``: the run-up in time from the first to the last speed, printed or as JSON, and its figure."""
    import click

    from .cli import echo_json
    from .unbalance import unbalances_from_options

    rate = parse_acceleration(acceleration_text)
    if (amounts or phases) and not disks:
        raise InputError("--amount" if amounts else "--phase", list(amounts or phases), "with --disk (the unbalance's disk or SHAFT@X)")
    if disks and not amounts:
        raise InputError("--amount", [], "given with --disk, e.g. '50 g*mm'")
    ubs = unbalances_from_options(drive, disks, amounts, phases, None, float(rpm.max())) if disks else []
    if modes is not None and modes > drive.dof:
        raise InputError("--modes", modes, f"<= {drive.dof} (the drive's coordinates; increase the basis sizes for more)")
    count = modes if modes is not None else min(20, drive.dof)
    for st in stations:  # one line naming the option, before the integration
        if st not in {nm for nm, *_ in drive.mats.supports}:
            try:
                _station_rows(drive, st)
            except InputError as e:
                raise InputError("--station", st, e.rule) from None
    res = runup_transient(drive, ubs, float(rpm[0]), float(rpm[-1]), rate, list(stations) or None, count,
                          excitations=[(e, k) for e in excitations for k in orders], damping=float(damping))  # fmt: skip
    res.system = setup.label
    fine = rpm if rpm.size > 2 else None  # START:STOP:N: the steady state at those N speeds (default 401)
    if plot:
        res.plot(plot, steady_speeds_rpm=fine)
    if as_json:
        echo_json(res.to_dict(fine))
    else:
        click.echo(res.table(fine))
        if plot:
            click.echo(f"figure written to {plot}")
