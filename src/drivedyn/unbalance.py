"""Unbalance response: steady-state orbits, bearing and mesh loads over speed, peaks and API 684 margins.

An unbalance U = m·e (kg·m) at a disk or a shaft station, at angle φ from the drive's y axis at
t = 0, spins with its shaft: in the fixed frame it is the rotating force
F = U·Ω²·(cos(sΩt + φ), sin(sΩt + φ)) in (y, z), s the shaft's sense of rotation (+1: from y
towards z).  At every speed the inertial-frame equations (K + Kb(Ω) − Ω²M + iΩ(ΩG + C + Cb(Ω))) q = f
are solved directly (exact for the discretised model: no modal truncation, any damping,
speed-dependent and cross-coupled bearings included).

Orbit of a station with complex amplitudes Y, Z (y = Re Y e^{iΩt}, z = Re Z e^{iΩt}): the sum of a
forward circle of radius |Y + iZ|/2 and a backward one |Y − iZ|/2 (senses relative to the spin
of the shaft the station is on); major semi-axis = their sum, minor = their difference, the
orbit is forward when the forward circle is the larger.  ``phase_deg`` is the time phase of the
forward circle relative to the (first) unbalance force: 0° well below a critical speed, −90° at
a lightly damped one, −180° above it (a lag, as a Bode plot shows it).

Peaks (API 684 / API 617): the amplification factor by the half-power method,
AF = N_c/(N_2 − N_1) with N_1, N_2 where the amplitude is the peak/√2; the separation margin of
N_c from the operating range [N_min, N_max], 100·(N_min − N_c)/N_min below it and
100·(N_c − N_max)/N_max above (negative inside); required margin: none when AF < 2.5, otherwise
17·(1 − 1/(AF − 1.5)) % below the range and 10 + 17·(1 − 1/(AF − 1.5)) % above it.

ISO 21940-11: a balance quality grade G (mm/s) is the permissible e·Ω; at service speed Ω the
permissible residual unbalance of a rotor of mass m is U = m·G/Ω.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .assemble import coupling_rows
from .errors import InputError, require_finite, require_nonnegative, require_positive
from .model import GearMesh

__all__ = ["Peak", "Unbalance", "UnbalanceResponse", "iso_unbalance", "unbalance_response"]


@dataclass(frozen=True)
class Unbalance:
    """Unbalance ``amount`` U = m·e (kg·m) at a disk, or at station ``x`` (m) of ``shaft``."""

    amount: float
    disk: str | None = None
    shaft: str | None = None
    x: float | None = None
    phase_deg: float = 0.0

    def __post_init__(self) -> None:
        require_positive("unbalance.amount", self.amount)
        require_finite("unbalance.phase_deg", self.phase_deg)
        if (self.disk is None) == (self.shaft is None):
            raise InputError("unbalance.disk", self.disk, "a disk name, or else a shaft and a station x (one of the two)")
        if self.shaft is not None:
            require_nonnegative("unbalance.x", self.x if self.x is not None else -1.0)


def iso_unbalance(grade: str | float, mass: float, service_rpm: float) -> float:
    """Permissible residual unbalance U = m·G/Ω (kg·m) of ISO 21940-11 grade ``grade``
    ("G 2.5", "G6.3" or 2.5, in mm/s) for a rotor of ``mass`` kg at ``service_rpm``."""
    text = str(grade).strip()
    m = re.fullmatch(r"[Gg]?\s*([0-9]*\.?[0-9]+)(\s*mm/s)?", text)
    if m is None:
        raise InputError("grade", grade, "an ISO 21940-11 balance grade such as 'G 2.5' (mm/s)")
    g = float(m.group(1)) * 1e-3
    require_positive("grade", g)
    require_positive("unbalance mass", mass)
    omega = require_positive("service speed (rpm)", service_rpm) * math.pi / 30.0
    return mass * g / omega


@dataclass
class Peak:
    """A resonance peak of one station's major semi-axis."""

    station: str
    speed_rpm: float
    amplitude_m: float
    amplification_factor: float  # nan when a half-power point lies outside the speeds
    separation_margin_percent: float | None  # None without an operating range
    required_margin_percent: float | None

    @property
    def meets_api684(self) -> bool | None:
        """SM ≥ required SM (None without an operating range or an amplification factor)."""
        if self.separation_margin_percent is None or self.required_margin_percent is None:
            return None
        return self.separation_margin_percent >= self.required_margin_percent


def required_margin(af: float, below: bool) -> float | None:
    """API 684 / API 617 separation margin required of a critical speed with amplification factor ``af``."""
    if not math.isfinite(af):
        return None
    if af < 2.5:
        return 0.0
    return (0.0 if below else 10.0) + 17.0 * (1.0 - 1.0 / (af - 1.5))


def separation_margin(nc: float, operating: tuple[float, float]) -> tuple[float, bool]:
    """(margin %, whether the critical is below the range's middle) of a critical speed ``nc``."""
    lo, hi = operating
    if nc < lo:
        return 100.0 * (lo - nc) / lo, True
    if nc > hi:
        return 100.0 * (nc - hi) / hi, False
    below = (nc - lo) / lo <= (hi - nc) / hi if lo > 0 else False
    return (-100.0 * (nc - lo) / lo if below else -100.0 * (hi - nc) / hi), below


def half_power_af(speeds: np.ndarray, amp: np.ndarray, k: int) -> float:
    """Amplification factor N_c/(N_2 − N_1) of the peak at index k (half-power points interpolated)."""
    level = amp[k] / math.sqrt(2.0)
    left = np.flatnonzero(amp[:k] <= level)
    right = np.flatnonzero(amp[k + 1 :] <= level)
    if not left.size or not right.size:
        return math.nan
    i, j = left[-1], k + 1 + right[0]
    n1 = np.interp(level, [amp[i], amp[i + 1]], [speeds[i], speeds[i + 1]]) if amp[i + 1] != amp[i] else speeds[i]
    n2 = np.interp(level, [amp[j], amp[j - 1]], [speeds[j], speeds[j - 1]]) if amp[j - 1] != amp[j] else speeds[j]
    return float(speeds[k] / (n2 - n1)) if n2 > n1 else math.nan


def orbit(Y: np.ndarray, Z: np.ndarray, sense: float = 1.0) -> dict[str, np.ndarray]:
    """Ellipse of y = Re Y e^{iΩt}, z = Re Z e^{iΩt}: semi-axes, forward phase, whirl sense."""
    fwd, bwd = (Y - 1j * Z) / 2, (Y + 1j * Z) / 2  # coefficients of e^{iΩt} in y − iz … for sense −1
    if sense > 0:
        fwd, bwd = (Y + 1j * Z) / 2, (Y - 1j * Z) / 2
    a, b = np.abs(fwd), np.abs(bwd)
    return {
        "major_m": a + b,
        "minor_m": np.abs(a - b),
        "forward_phase": np.angle(fwd),
        "forward": a >= b,
    }


@dataclass
class UnbalanceResponse:
    """Steady-state unbalance response over speed (SI): orbits, bearing loads, coupling loads."""

    system: str
    speeds_rpm: np.ndarray
    stations: dict[str, np.ndarray]  # name -> (2, S) complex y, z amplitudes (m)
    senses: dict[str, float]  # spin sense of each station's shaft
    bearing_forces_N: dict[str, np.ndarray]  # name -> (2, S) complex y, z force on the bearing (N)
    coupling_loads: dict[str, np.ndarray]  # "mesh_force_N" / "belt_tension_N" (+ name) -> (S,) complex
    unbalances: list[Unbalance]
    reference_phase_deg: float
    operating_rpm: tuple[float, float] | None = None
    _orbits: dict = field(default_factory=dict, repr=False)
    # name -> (S,) complex axial force on each axially supporting bearing (N, along +x; shafts with an axial field)
    axial_loads_N: dict[str, np.ndarray] = field(default_factory=dict)
    # name -> (2, S) complex moments (N m) on each clamping (rigid) bearing, in the u and v planes
    bearing_moments_Nm: dict[str, np.ndarray] = field(default_factory=dict)

    def orbit(self, station: str) -> dict[str, np.ndarray]:
        """``major_m``, ``minor_m``, ``phase_deg`` (forward circle vs the unbalance), ``whirl``."""
        if station not in self.stations:
            raise InputError("station", station, f"one of {sorted(self.stations)}")
        if station not in self._orbits:
            Y, Z = self.stations[station]
            o = orbit(Y, Z, self.senses[station])
            # the phase of a zero response (at rest) is undefined: take its neighbour's
            live = np.flatnonzero(o["major_m"] > 0)
            raw = o["forward_phase"] if live.size == 0 else o["forward_phase"][live[np.clip(np.searchsorted(live, np.arange(Y.size)), 0, live.size - 1)]]
            phase = np.degrees(np.unwrap(raw)) - self.reference_phase_deg
            phase -= 360.0 * np.round(phase[0] / 360.0)  # start within ±180°
            self._orbits[station] = {
                "major_m": o["major_m"],
                "minor_m": o["minor_m"],
                "phase_deg": phase,
                "whirl": np.where(o["forward"], "forward", "backward"),
            }
        return self._orbits[station]

    def bearing_loads_N(self) -> dict[str, np.ndarray]:
        """Peak dynamic load of each bearing (major semi-axis of its force ellipse, N): flexible and
        coefficient bearings (K + iΩC)·w, rigid and pinned ones their reaction (drivedyn.reactions)."""
        return {n: orbit(F[0], F[1])["major_m"] for n, F in self.bearing_forces_N.items()}

    def bearing_moments_peak_Nm(self) -> dict[str, np.ndarray]:
        """Peak dynamic moment of each clamping bearing (major semi-axis of its moment ellipse, N m)."""
        return {n: orbit(Mo[0], Mo[1])["major_m"] for n, Mo in self.bearing_moments_Nm.items()}

    def peaks(self, operating_rpm: tuple[float, float] | None = None, prominence: float = 0.05) -> list[Peak]:
        """Resonance peaks, one per critical speed (the station with the largest response there)."""
        from scipy.signal import find_peaks

        operating = operating_rpm if operating_rpm is not None else self.operating_rpm
        sp = self.speeds_rpm
        found = []
        for name in self.stations:
            amp = self.orbit(name)["major_m"]
            if not np.any(amp > 0):
                continue
            idx, _ = find_peaks(amp, prominence=prominence * amp.max())
            found += [(int(k), name, float(amp[k])) for k in idx]
        found.sort(key=lambda t: -t[2])
        taken: list[int] = []
        out = []
        step = max(2, sp.size // 100)
        for k, name, a in found:
            if any(abs(k - j) <= step for j in taken):
                continue
            taken.append(k)
            af = half_power_af(sp, self.orbit(name)["major_m"], k)
            sm = req = None
            if operating is not None:
                sm, below = separation_margin(float(sp[k]), operating)
                req = required_margin(af, below)
            out.append(Peak(name, float(sp[k]), a, af, sm, req))
        return sorted(out, key=lambda p: p.speed_rpm)

    def to_dict(self) -> dict:
        """The JSON of ``drivedyn unbalance --json`` (SI, speeds in rpm)."""

        def num(x):
            return None if x is None or not math.isfinite(x) else float(x)

        stations = {}
        for n in self.stations:
            o = self.orbit(n)
            stations[n] = {
                "major_m": o["major_m"].tolist(),
                "minor_m": o["minor_m"].tolist(),
                "phase_deg": o["phase_deg"].tolist(),
            }
        peaks = [{"speed_rpm": p.speed_rpm, "amplification_factor": num(p.amplification_factor),
                  "separation_margin_percent": num(p.separation_margin_percent)} for p in self.peaks()]  # fmt: skip
        return {
            "speeds_rpm": self.speeds_rpm.tolist(),
            "stations": stations,
            "bearing_loads_N": {n: v.tolist() for n, v in self.bearing_loads_N().items()},
            "peaks": peaks,
        } | ({"axial_bearing_loads_N": {n: np.abs(v).tolist() for n, v in self.axial_loads_N.items()}} if self.axial_loads_N else {}) | (
            {"bearing_moments_Nm": {n: v.tolist() for n, v in self.bearing_moments_peak_Nm().items()}} if self.bearing_moments_Nm else {})

    def table(self) -> str:
        """Peaks with amplification factors and API 684 separation margins (the sign-off lines)."""
        lines = [f"Unbalance response of {self.system!r}: " + ", ".join(_describe(u) for u in self.unbalances)]
        if self.operating_rpm:
            lines.append(f"operating range {self.operating_rpm[0]:g}-{self.operating_rpm[1]:g} rpm")
        lines.append(
            f"{'peak rpm':>10} {'station':>14} {'major (um)':>11} {'AF':>7} {'SM (%)':>8} {'req. SM (%)':>11} {'API 684':>8}"
        )
        for p in self.peaks():
            ok = p.meets_api684
            lines.append(
                f"{p.speed_rpm:>10.6g} {p.station:>14} {p.amplitude_m * 1e6:>11.4g} {p.amplification_factor:>7.3g} "
                + (f"{p.separation_margin_percent:>8.3g}" if p.separation_margin_percent is not None else f"{'-':>8}")
                + (f" {p.required_margin_percent:>11.3g}" if p.required_margin_percent is not None else f" {'-':>11}")
                + f" {'-' if ok is None else ('pass' if ok else 'FAIL'):>8}"
            )
        loads = self.bearing_loads_N()
        if loads:
            lines.append("max dynamic bearing loads (N, peak): " + ", ".join(f"{n} {v.max():.4g}" for n, v in loads.items()))
        if self.bearing_moments_Nm:
            lines.append("max dynamic bearing moments (N m, peak): " + ", ".join(f"{n} {v.max():.4g}" for n, v in self.bearing_moments_peak_Nm().items()))
        if self.axial_loads_N:
            lines.append("max dynamic axial bearing loads (N, peak): " + ", ".join(f"{n.removeprefix('bearing_').removesuffix('_force_axial')} {np.abs(v).max():.4g}"
                                                                             for n, v in self.axial_loads_N.items()))  # fmt: skip
        for n, v in self.coupling_loads.items():
            lines.append(f"max {n}: {np.abs(v).max():.4g}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.table()

    def plot(self, target=None, stations: Sequence[str] | None = None):
        """Bode (major semi-axis in µm and phase vs rpm) and polar plot of the forward response."""
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        names = list(stations) if stations is not None else list(self.stations)
        fig = plt.figure(figsize=(11, 5.6), layout="constrained")
        gs = fig.add_gridspec(2, 2, width_ratios=(1.6, 1))
        ax_a, ax_p = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0])
        ax_pol = fig.add_subplot(gs[:, 1], projection="polar")
        sp = self.speeds_rpm
        for n in names:
            o = self.orbit(n)
            (line,) = ax_a.plot(sp, o["major_m"] * 1e6, label=n)
            ax_p.plot(sp, o["phase_deg"], color=line.get_color())
            r = o["major_m"] * 1e6
            ax_pol.plot(np.radians(o["phase_deg"]), r, color=line.get_color())
        for p in self.peaks():
            ax_a.axvline(p.speed_rpm, color="0.6", lw=0.8, ls=":")
            label = (
                f"{p.speed_rpm:.0f} rpm, AF {p.amplification_factor:.3g}"
                if math.isfinite(p.amplification_factor)
                else f"{p.speed_rpm:.0f} rpm"
            )
            ax_a.annotate(label, (p.speed_rpm, p.amplitude_m * 1e6), textcoords="offset points", xytext=(4, 4), fontsize=8)
        if self.operating_rpm:
            for ax in (ax_a, ax_p):
                ax.axvspan(
                    *self.operating_rpm, color="tab:green", alpha=0.12, lw=0, label="operating range" if ax is ax_a else None
                )
        ax_a.set_ylabel("orbit major semi-axis (µm, peak)")
        ax_a.legend(fontsize=8, loc="upper left")
        ax_p.set_ylabel("phase of forward whirl (deg)")
        ax_p.set_xlabel("speed of shaft 1 (rpm)")
        ax_a.set_title(f"{self.system}: unbalance response")
        ax_pol.set_title("polar plot (µm, phase)", fontsize=10)
        if target is None:
            return fig
        from .guards import save_figure

        save_figure(fig, target, dpi=120)
        plt.close(fig)
        return None


def _describe(u: Unbalance) -> str:
    where = u.disk if u.disk is not None else f"{u.shaft} at x = {u.x:g} m"
    return f"{u.amount * 1e6:g} g·mm at {where}, {u.phase_deg:g}°"


def _station_rows(drive, name: str, disc=None) -> tuple[np.ndarray, np.ndarray, int]:
    """(u row, v row, shaft index) of a disk centre or a shaft station "shaft@x" (x in m), on the
    drive's coordinates or those of ``disc`` (another discretisation of it)."""
    system = drive.system
    disc = drive.disc if disc is None else disc
    names = [d.name for d in system.disks]
    if "@" in name:
        shaft, _, x = name.partition("@")
        return _shaft_rows(drive, shaft, x, name, disc)
    if name not in names:
        raise InputError("disk", name, f"one of the disks {names} (or a station 'SHAFT@X' with X in m)")
    d = system.disk(name)
    r = disc.disk_rows(d)
    return r["uc"], r["vc"], system.shaft_index(d.shaft)


def _shaft_rows(drive, shaft: str, x, where: str, disc=None) -> tuple[np.ndarray, np.ndarray, int]:
    system = drive.system
    disc = drive.disc if disc is None else disc
    names = [s.name for s in system.shafts]
    if shaft not in names:
        raise InputError(where, shaft, f"a shaft name, one of {names}")
    try:
        xv = float(x)
    except (TypeError, ValueError):
        raise InputError(where, x, "a station in m within the shaft") from None
    i = system.shaft_index(shaft)
    s = system.shafts[i]
    if not (math.isfinite(xv) and 0.0 <= xv <= s.length):
        raise InputError(where, x, f"within [0, {s.length:g}] m")
    for d in system.disks_on(shaft):
        if d.position < xv < d.position + d.thickness and not drive.disc.is_tip(d):
            raise InputError(where, x, f"outside disk {d.name!r} (rigid from {d.position:g} to {d.position + d.thickness:g} m)")
    L = drive.scales.length
    return disc.row(i, "u", xv / L), disc.row(i, "v", xv / L), i


def unbalance_response(
    drive,
    unbalances: Unbalance | Sequence[Unbalance],
    speeds_rpm: Sequence[float] | np.ndarray,
    stations: Sequence[str] | None = None,
    operating_rpm: tuple[float, float] | None = None,
) -> UnbalanceResponse:
    """Steady-state response to one or several unbalances at the speeds (rpm of shaft 1).

    ``stations``: disk names or "SHAFT@X" (X in m); by default every disk and every bearing journal.
    Bearing loads are reported for every bearing (rigid and pinned ones: their reactions, with a
    clamp's moments in ``bearing_moments_Nm``), mesh forces and belt
    tensions for every coupling.  Unbalances on shafts that turn at different speeds excite
    different frequencies and are refused together (run them one at a time).
    """
    if drive.formulation != "inertial":
        raise InputError("formulation", drive.formulation, "'inertial' for an unbalance response (a fixed-frame model)")
    ubs = [unbalances] if isinstance(unbalances, Unbalance) else list(unbalances)
    if not ubs:
        raise InputError("unbalances", ubs, "at least one unbalance")
    sp = np.asarray(speeds_rpm, dtype=float)
    if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp < 0):
        raise InputError("speeds", speeds_rpm, "a non-empty list of finite speeds >= 0 rpm")
    from .guards import check_speeds

    check_speeds(sp, "speeds", drive.scales.speed_rad_s(1.0) * 60 / (2 * math.pi), in_rpm=True)  # (rpm shown as given)
    if operating_rpm is not None:
        lo, hi = (float(v) for v in operating_rpm)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise InputError("operating", operating_rpm, "a speed range MIN:MAX in rpm with 0 < MIN <= MAX")
        operating_rpm = (lo, hi)
    sc = drive.scales
    ratios = drive.speed_ratios
    n = drive.disc.n
    f0 = np.zeros(n, dtype=complex)
    react = drive.constraint_reactions  # rigid and pinned bearings: their loads by virtual work
    f0_released = np.zeros(react.disc.n if react is not None else 0, dtype=complex)
    ratio = None
    for u in ubs:
        ru, rv, i = _station_rows(drive, u.disk) if u.disk is not None else _shaft_rows(drive, u.shaft, u.x, "unbalance.x")
        if react is not None:
            ru_r, rv_r, _ = _station_rows(drive, u.disk, react.disc) if u.disk is not None else _shaft_rows(drive, u.shaft, u.x, "unbalance.x", react.disc)
        r = float(ratios[i])
        if r == 0.0:
            raise InputError("unbalance", u.disk or u.shaft, "on a shaft that spins (this one is not driven from shaft 1)")
        if ratio is not None and not math.isclose(abs(r), ratio, rel_tol=1e-12):
            raise InputError(
                "unbalance", u.disk or u.shaft, "on shafts turning at one speed (different speeds excite different frequencies)"
            )
        ratio = abs(r)
        s = math.copysign(1.0, r)
        e = u.amount * np.exp(1j * s * math.radians(u.phase_deg))  # force per unit (shaft speed)² (rad/s)²
        f0 += e * (ru - 1j * s * rv)
        if react is not None:
            f0_released += e * (ru_r - 1j * s * rv_r)
    if stations is None:  # every disk, the unbalance stations and the bearings
        here = [f"{u.shaft}@{u.x:g}" for u in ubs if u.disk is None]
        names = list(dict.fromkeys([d.name for d in drive.system.disks] + here + [nm for nm, *_ in drive.mats.supports]))
    else:
        names = list(stations)
    rows = {}
    for nm in names:
        sup = next((t for t in drive.mats.supports if t[0] == nm), None)
        if sup is not None:
            rows[nm] = (sup[3][0], sup[3][1], sup[1])
        else:
            rows[nm] = _station_rows(drive, nm)
    T = drive.red.T
    R = np.vstack([np.array([ru, rv]) for ru, rv, _ in rows.values()]) if rows else np.zeros((0, n))
    S = np.vstack([t[3] for t in drive.mats.supports]) if drive.mats.supports else np.zeros((0, n))
    crow, cnames = [], []
    for c in drive.system.couplings:
        cr = coupling_rows(drive.disc, c.name)
        kind = "mesh_force_N" if isinstance(c, GearMesh) else "belt_tension_N"
        cnames.append((kind if len(drive.system.couplings) == 1 else f"{kind}_{c.name}", c.stiffness))
        crow.append(cr["delta"])
    Cr = np.array(crow) if crow else np.zeros((0, n))
    from .analysis import axial_load_rows

    arows, _ = axial_load_rows(drive.disc, with_deflections=True)
    Ar = np.array(list(arows.values())) if arows else np.zeros((0, n))
    out_ax = np.zeros((Ar.shape[0], sp.size), dtype=complex)
    out_st = np.zeros((R.shape[0], sp.size), dtype=complex)
    out_sup = np.zeros((S.shape[0], sp.size), dtype=complex)
    out_c = np.zeros((Cr.shape[0], sp.size), dtype=complex)
    out_r = np.zeros((len(react.names) if react is not None else 0, sp.size), dtype=complex)
    work = react.load_work(f0_released, f0) if react is not None else None
    fr = T.T @ f0
    for j, rpm in enumerate(sp):
        omega = rpm * math.pi / 30.0  # rad/s of shaft 1
        speed = omega * sc.time
        p = ratio * speed  # dimensionless excitation frequency
        force = fr * (ratio * omega) ** 2 / sc.force
        q = T @ np.linalg.solve(drive.stiffness_at(speed) - p**2 * drive.M + 1j * p * drive.damping_at(speed), force)
        out_st[:, j] = R @ q * sc.length
        out_sup[:, j] = S @ q * sc.length
        out_c[:, j] = Cr @ q * sc.length
        out_ax[:, j] = Ar @ q
        if react is not None:  # force (N) and moment (N m) on each rigid or pinned bearing
            F = react.loads(q[:, None], [p], speed, work * (ratio * omega) ** 2 / sc.force)[:, 0]
            out_r[:, j] = F * np.where(np.array(react.units) == "E1·Isy1/L1", sc.rotational_stiffness, sc.force)
    stations_out = {nm: out_st[2 * k : 2 * k + 2] for k, nm in enumerate(rows)}
    senses = {nm: math.copysign(1.0, float(ratios[t[2]])) if ratios[t[2]] else 1.0 for nm, t in rows.items()}
    forces = {}
    for k, (nm, i, b, _) in enumerate(drive.mats.supports):
        w = out_sup[2 * k : 2 * k + 2]
        F = np.zeros_like(w)
        for j, rpm in enumerate(sp):
            kk, cc = (np.asarray(a) for a in b.matrices_at(drive.journal_rpm(i, rpm * math.pi / 30.0 * sc.time)))
            F[:, j] = (kk + 1j * ratio * rpm * math.pi / 30.0 * cc) @ w[:, j]
        forces[nm] = F
    moments = {}
    if react is not None:
        for where in dict.fromkeys(react.bearings):
            k = [j for j, b in enumerate(react.bearings) if b == where]
            forces[where] = out_r[k[:2]]
            if len(k) == 4:  # a clamp: its moments in the two planes (u, v)
                moments[where] = out_r[k[2:]]
    loads = {nm: k * out_c[j] for j, (nm, k) in enumerate(cnames)}
    ax = dict(zip(arows, out_ax))
    axial = {}
    for i, shaft in enumerate(drive.system.shafts):
        for side, b in (("left", shaft.left_bearing), ("right", shaft.right_bearing)):
            name = f"bearing_{shaft.name}_{side}_force_axial"
            if name in ax:  # thrust damper: c·ȧ beside the spring (the excitation frequency is ratio·Ω)
                damper = 0.0 if not b.axial_damping else (1j * ratio * sp * math.pi / 30.0 * b.axial_damping
                                                          * ax[f"axial_deflection_{shaft.name}_{side}"] * sc.length)  # fmt: skip
                axial[name] = ax[name] * sc.force + damper
    # phase reference: the time phase of the first unbalance's force (s·φ in y − i s z terms)
    first = ubs[0]
    i0 = drive.system.shaft_index(first.shaft if first.disk is None else drive.system.disk(first.disk).shaft)
    ref = math.copysign(1.0, float(ratios[i0])) * first.phase_deg
    return UnbalanceResponse(drive.system.name, sp, stations_out, senses, forces, loads, ubs, ref, operating_rpm, axial_loads_N=axial,
                             bearing_moments_Nm=moments)  # fmt: skip


def parse_speeds_rpm(text: str, name: str = "--speeds") -> np.ndarray:
    """``"0:9000:181 rpm"`` or ``"1000,2000 rpm"`` (rpm without a unit; ``rad/s`` converted)."""
    from .cli import parse_range
    from .units import KINDS, is_strict

    body, _, unit = text.strip().rpartition(" ")
    if not body or not re.fullmatch(r"[A-Za-z/]+", unit):
        if is_strict():
            raise InputError(name, text, f"given with a unit (--strict-units), e.g. {KINDS['speed'][1]}")
        body, unit = text.strip(), "rpm"
    scale = {"rpm": 1.0, "rad/s": 30.0 / math.pi}.get(unit)  # rpm exactly: no round trip through rad/s
    if scale is None:
        raise InputError(name, text, "speeds in rpm or rad/s, e.g. '0:9000:181 rpm'")
    return np.asarray(parse_range(body.strip(), name), dtype=float) * scale


def parse_operating_rpm(text: str | None, name: str = "--operating-speed") -> tuple[float, float] | None:
    """``--operating-speed``: one speed or a range ``MIN,MAX`` (or ``MIN:MAX``) with a unit, as (min, max) rpm."""
    if text is None:
        return None
    ov = parse_speeds_rpm(text.replace(":", ","), name)
    if ov.size not in (1, 2) or ov[-1] < ov[0] or ov.max() <= 0:
        raise InputError(name, text, "one speed > 0 or a range 'MIN,MAX' with a unit, '3000 rpm' or '3000,3600 rpm'")
    return float(ov[0]), float(ov[-1])


def unbalances_from_options(drive, disks, amounts, phases, grade: str | None, service_rpm: float) -> list[Unbalance]:
    """The unbalances of ``--disk``/``--amount``/``--phase`` (or ``--grade`` at ``service_rpm``), as the commands take them."""
    from .config import quantity

    if (grade is None) == (not amounts):
        raise InputError("--amount", list(amounts), "given, or else --grade (one of the two)")
    for opt, vals in (("--amount", amounts), ("--phase", phases)):
        if len(vals) not in (0, 1, len(disks)):
            raise InputError(opt, list(vals), f"one value or one per --disk ({len(disks)})")
    ubs = []
    for j, d in enumerate(disks):
        phase = phases[j if len(phases) > 1 else 0] if phases else 0.0
        if grade is not None:
            mass = drive.system.disk(d).mass if d in [x.name for x in drive.system.disks] else None
            if mass is None:
                raise InputError("--grade", grade, "used with disks (a station has no mass of its own: give --amount)")
            amount = iso_unbalance(grade, mass, service_rpm)
        else:
            text = amounts[j if len(amounts) > 1 else 0]
            try:
                amount = quantity(text, "kg*m")
            except ValueError as e:
                raise InputError("--amount", text, str(e)) from None
            if not (math.isfinite(amount) and amount > 0):
                raise InputError("--amount", text, "> 0 (mass × eccentricity, e.g. '50 g*mm')")
        if "@" in d:
            shaft, _, x = d.partition("@")
            try:
                xv = float(x)
            except ValueError:
                raise InputError("--disk", d, "a disk name or SHAFT@X with X in m") from None
            ubs.append(Unbalance(amount, shaft=shaft, x=xv, phase_deg=phase))
        else:
            ubs.append(Unbalance(amount, disk=d, phase_deg=phase))
    return ubs


def make_command():

    import click

    from .cli import _check_plot_path, echo_result, system_options

    @click.command("unbalance")
    @system_options(speed=False)
    @click.option("--disk", "disks", multiple=True, required=True, metavar="NAME",
                  help="Disk carrying the unbalance, or a shaft station SHAFT@X (X in m); repeat for several.")
    @click.option("--amount", "amounts", multiple=True, metavar="U",
                  help="Unbalance mass × eccentricity, e.g. '50 g*mm' (one, or one per --disk).")
    @click.option("--grade", default=None, metavar="G",
                  help="ISO 21940-11 grade instead of --amount, e.g. 'G 2.5': U = m·G/Ω with m the disk's mass, Ω the top operating (or swept) speed.")
    @click.option("--phase", "phases", multiple=True, type=float, metavar="DEG", help="Angle of each unbalance from the y axis (deg, default 0).")
    @click.option("--speeds", "speeds_text", required=True, metavar="START:STOP:N UNIT", help="Speeds of shaft 1, e.g. '0:9000:181 rpm'.")
    @click.option("--operating-speed", "operating_text", default=None, metavar="SPEED[,MAX] UNIT",
                  help="Operating speed (or range) of shaft 1 for the API 684 separation margins, e.g. '3000,3600 rpm'.")
    @click.option("--station", "stations", multiple=True, metavar="NAME",
                  help="Output station: a disk, a bearing (SHAFT.left/right) or SHAFT@X (default: every disk and bearing).")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object (SI; speeds in rpm).")
    @click.option("--plot", default=None, metavar="FILE", help="Bode and polar plots (.png/.pdf/.svg).")
    def unbalance_command(setup, disks, amounts, grade, phases, speeds_text, operating_text, stations, as_json, plot):
        """Steady-state unbalance response of SYSTEM over speed: orbits, bearing loads, peaks with
        amplification factors and API 684 separation margins."""
        _check_plot_path(plot)
        sp = parse_speeds_rpm(speeds_text)
        operating = parse_operating_rpm(operating_text)
        drive = setup.drive()
        service = operating[1] if operating else float(sp.max())
        ubs = unbalances_from_options(drive, disks, amounts, phases, grade, service)
        echo_result(unbalance_response(drive, ubs, sp, list(stations) or None, operating), as_json, plot)

    return unbalance_command
