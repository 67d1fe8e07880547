"""Run-up transient: time integration of the modal model through critical speeds.

Shaft 1 accelerates at a constant rate, Ω(t) = Ω0 + a·t, the angle turned is φ(t) = Ω0·t + a·t²/2.
An unbalance U at angle φu on a shaft of signed speed ratio r (sense s = sign r, |r| = ρ) loads the
shaft with the inertial reaction of its mass point,

    F(t) = U·[ρ²φ̇²·(cos ψ, sin ψ) − s·ρ·φ̈·(−sin ψ, cos ψ)],   ψ = s·ρ·φ + φu   (in y, z),

the centrifugal term and the tangential one of the angular acceleration.  The reduced equations
M q̈ + D(Ω) q̇ + K(Ω) q = f(t), D = ΩG + C (+ bearings by coefficients), K = K (+ bearings), are
projected on the lowest ``modes`` undamped modes at rest (mass-normalised, q = Φη): the modal
model η̈ + Φᵀ D Φ η̇ + Φᵀ K Φ η = Φᵀ f, integrated by an explicit Runge–Kutta method of order 8
(scipy's DOP853) with the work of the force and the dissipated energy carried as two more states,
so that the energy balance E(t) = W_in(t) − W_diss(t) is checkable (:attr:`RunupTransient.energy_error`).

The envelope of a station's orbit is the largest radius √(y² + z²) within each revolution of
shaft 1, plotted at that revolution's mean speed.  A fast run-up peaks later (at a higher speed)
and lower than the steady-state response; a slow one follows it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError, require_positive
from .solve import symmetric_modes
from .unbalance import Unbalance, _shaft_rows, _station_rows

__all__ = ["RunupTransient", "runup_transient"]


@dataclass
class RunupTransient:
    """Time history of a run-up (SI): time, shaft-1 speed, station displacements, energies."""

    time_s: np.ndarray
    speed_rpm: np.ndarray
    stations: dict[str, np.ndarray]  # name -> (2, nt) y, z displacement (m)
    energy_J: np.ndarray  # kinetic + strain energy of the modal model
    work_in_J: np.ndarray  # work done by the unbalance forces
    dissipated_J: np.ndarray  # energy dissipated by the damping
    revolutions: np.ndarray  # revolutions of shaft 1 (φ/2π)

    @property
    def energy_error(self) -> float:
        """max |E − (W_in − W_diss)| / max W_in over the run (round-off and integration error)."""
        scale = max(float(np.abs(self.work_in_J).max()), 1e-300)
        return float(np.abs(self.energy_J - (self.work_in_J - self.dissipated_J)).max() / scale)

    def envelope(self, station: str) -> tuple[np.ndarray, np.ndarray]:
        """(speed in rpm, largest orbit radius in m) per revolution of shaft 1."""
        if station not in self.stations:
            raise InputError("station", station, f"one of {sorted(self.stations)}")
        y, z = self.stations[station]
        r = np.hypot(y, z)
        rev = np.floor(self.revolutions).astype(int)
        edges = np.flatnonzero(np.diff(rev)) + 1
        groups = np.split(np.arange(r.size), edges)
        groups = [g for g in groups if g.size]
        return np.array([self.speed_rpm[g].mean() for g in groups]), np.array([r[g].max() for g in groups])

    def peak(self, station: str) -> tuple[float, float]:
        """(speed in rpm, radius in m) of the envelope's maximum."""
        sp, env = self.envelope(station)
        k = int(np.argmax(env))
        return float(sp[k]), float(env[k])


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
) -> RunupTransient:
    """Integrate a run-up of shaft 1 from ``start_rpm`` to ``stop_rpm`` at a constant rate.

    ``modes``: undamped modes at rest kept in the modal model (rigid-body modes are deflated).
    The drive starts at rest in its static position (zero displacement and velocity).
    """
    from scipy.integrate import solve_ivp

    if drive.formulation != "inertial":
        raise InputError("formulation", drive.formulation, "'inertial' for a run-up transient (a fixed-frame model)")
    a_rpm = require_positive("acceleration", acceleration_rpm_per_s)
    if not (math.isfinite(start_rpm) and math.isfinite(stop_rpm) and 0 <= start_rpm < stop_rpm):
        raise InputError("speeds", (start_rpm, stop_rpm), "0 <= start < stop (rpm)")
    if not isinstance(modes, int) or not 1 <= modes <= drive.dof:
        raise InputError("modes", modes, f"an integer within 1..{drive.dof}")
    ubs = [unbalances] if isinstance(unbalances, Unbalance) else list(unbalances)
    sc = drive.scales
    T0 = sc.time
    Ks = drive.stiffness_at(start_rpm * math.pi / 30 * T0)
    w2, Phi = symmetric_modes(drive.M, 0.5 * (Ks + Ks.T), modes)  # mass-normalised, at the start speed
    TPhi = drive.red.T @ Phi  # full coordinates of the modes
    ratios = drive.speed_ratios
    # force pattern of each unbalance in modal coordinates: (ρ, s, φu, U/sc.force, modal rows of y and z)
    loads = []
    for u in ubs:
        ru, rv, i = _station_rows(drive, u.disk) if u.disk is not None else _shaft_rows(drive, u.shaft, u.x, "unbalance.x")
        r = float(ratios[i])
        if r == 0.0:
            raise InputError("unbalance", u.disk or u.shaft, "on a shaft that spins")
        loads.append((abs(r), math.copysign(1.0, r), math.radians(u.phase_deg), u.amount / (sc.force * T0**2), ru @ TPhi, rv @ TPhi))
    names = list(stations) if stations is not None else [d.name for d in drive.system.disks] or [nm for nm, *_ in drive.mats.supports]
    sup = {nm: rows for nm, _, _, rows in drive.mats.supports}
    out_rows = {nm: (sup[nm][0], sup[nm][1]) if nm in sup else _station_rows(drive, nm)[:2] for nm in names}
    # dimensionless speed and acceleration of shaft 1 (time unit T0)
    w0 = start_rpm * math.pi / 30 * T0
    acc = a_rpm * math.pi / 30 * T0**2
    t_end = (stop_rpm - start_rpm) * math.pi / 30 * T0 / acc
    # modal matrices: constant parts projected once; bearings by coefficients through their
    # modal rows (2 × modes), so that a right-hand side costs O(modes²)
    G = Phi.T @ drive.G @ Phi
    C0 = Phi.T @ drive.C @ Phi
    K0 = Phi.T @ drive.K @ Phi
    Kq = None if drive.Kq is None else Phi.T @ drive.Kq @ Phi  # internal damping: circulatory, ∝ speed
    brg = [(i, b, rows @ TPhi) for _, i, b, rows in drive.coefficient_bearings]
    m = modes

    def matrices(speed: float) -> tuple[np.ndarray, np.ndarray]:
        D, K = C0 + speed * G, K0 if Kq is None else K0 + speed * Kq
        for i, b, R in brg:
            k, c = b.matrices_at(drive.journal_rpm(i, speed))
            K = K + R.T @ np.asarray(k) @ R / sc.translational_stiffness
            D = D + R.T @ np.asarray(c) @ R / (sc.translational_stiffness * T0)
        return D, K

    def force(t: float) -> np.ndarray:
        phi = w0 * t + 0.5 * acc * t**2
        dphi = w0 + acc * t
        f = np.zeros(m)
        for rho, s, phu, U, fy, fz in loads:
            psi = s * rho * phi + phu
            cen = U * rho**2 * dphi**2  # centrifugal, along (cos ψ, sin ψ)
            tan = -s * U * rho * acc  # reaction to the tangential acceleration, along (−sin ψ, cos ψ)
            f += (cen * math.cos(psi) - tan * math.sin(psi)) * fy + (cen * math.sin(psi) + tan * math.cos(psi)) * fz
        return f

    h = 1e-6 * max(w0 + acc * t_end, 1e-3)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        eta, deta = x[:m], x[m : 2 * m]
        speed = w0 + acc * t
        D, K = matrices(speed)
        f = force(t)
        # energy: d/dt(½η̇ᵀη̇ + ½ηᵀK_sym η) = fᵀη̇ − η̇ᵀD_sym η̇ − η̇ᵀK_skew η + ½ηᵀ(dK_sym/dt)η; the skew
        # part of D (gyroscopic) does no work, the skew part of K (circulatory) does
        loss = deta @ D @ deta + deta @ (0.5 * (K - K.T)) @ eta
        if brg:
            dK = (matrices(speed + h)[1] - matrices(speed - h)[1]) / (2 * h) * acc
            loss -= 0.5 * eta @ (0.5 * (dK + dK.T)) @ eta
        return np.concatenate([deta, f - D @ deta - K @ eta, [f @ deta, loss]])

    # samples: a fixed count per revolution of shaft 1 at the top speed
    revs = (w0 * t_end + 0.5 * acc * t_end**2) / (2 * math.pi)
    nt = int(min(max(revs * samples_per_revolution, 200), 2_000_000))
    t_eval = np.linspace(0.0, t_end, nt)
    top = stop_rpm * math.pi / 30 * T0 * max(abs(float(r)) for r in ratios)  # highest forcing frequency
    # absolute tolerances from the size of the response: the largest force over the lowest stiffness
    fmax = max(float(np.abs(force(t)).max()) for t in np.linspace(0.0, t_end, 64))
    disp = max(fmax / float(w2.min()), 1e-300)
    atol = np.concatenate([np.full(m, disp), np.full(m, disp * top), [fmax * disp, fmax * disp]]) * rtol * 1e-3
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * m + 2), method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol,
                    max_step=2 * math.pi / top / 8)  # fmt: skip
    if not sol.success:
        raise InputError("run-up", sol.message, "an integrable run-up (try fewer modes or a slower rate)")
    eta, deta = sol.y[:m], sol.y[m : 2 * m]
    Ksym = [matrices(w0 + acc * t)[1] for t in sol.t] if (brg or Kq is not None) else None
    if Ksym is None:
        strain = 0.5 * np.einsum("it,ij,jt->t", eta, 0.5 * (K0 + K0.T), eta)
    else:
        strain = np.array([0.5 * eta[:, j] @ (0.5 * (K + K.T)) @ eta[:, j] for j, K in enumerate(Ksym)])
    energy = (0.5 * np.sum(deta**2, axis=0) + strain) * sc.force * sc.length
    q = TPhi @ eta
    st = {nm: np.array([ru @ q, rv @ q]) * sc.length for nm, (ru, rv) in out_rows.items()}
    speed = (w0 + acc * sol.t) / T0 * 30 / math.pi
    phi = w0 * sol.t + 0.5 * acc * sol.t**2
    return RunupTransient(sol.t * T0, speed, st, energy, sol.y[2 * m] * sc.force * sc.length, sol.y[2 * m + 1] * sc.force * sc.length,
                          phi / (2 * math.pi))  # fmt: skip
