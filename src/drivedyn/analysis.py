"""The public analysis object: a discretised drive, its modes and its forced response."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from pathlib import Path
from typing import Literal

import numpy as np

from .assemble import BasisSizes, Discretization, Matrices, assemble, coupling_categories, coupling_rows
from .errors import InputError, require_finite
from .guards import check_memory, check_speed
from .model import COEFFICIENT_NAMES, Bearing, BeltSpan, DriveSystem, GearMesh
from .scales import Scales
from .solve import (
    Reduction,
    canonical_degenerate,
    gyroscopic_eig,
    normalise_modes,
    reduce,
    reduced_stiffness,
    split_pairs,
    strain_energies,
    symmetric_modes,
)
from .whirl import orbit_momenta, whirl_labels

__all__ = ["FORMULATIONS", "STE", "Drive", "Mode", "Modes", "Response", "ShaftForce", "ShaftTorque"]

FORMULATIONS = ("inertial", "dissertation")


def _check_count(count) -> int:
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError("count", count, "an integer >= 1")
    return int(count)


# Beyond this p²·M swamps K and p² overflows long before 1e308 (the speed limit is
# guards.MAX_SPEED_DIMENSIONLESS, one rule for every command)
MAX_FREQUENCY_DIMENSIONLESS = 1e12


def _check_speed(speed) -> float:
    """A dimensionless shaft-1 speed: finite, >= 0 and of a physical magnitude (:func:`drivedyn.guards.check_speed`)."""
    return check_speed(speed, "speed")


# reference scale of every dimensional field of the parts (eq. 2.1: shaft 1's L1, ρs1, E1·Isy1);
# angles and flags are not scaled
_FIELD_SCALE = {
    "length": "length", "position": "length", "thickness": "length", "com_offset": "length", "radius": "length",
    "center_distance": "length", "free_length": "length", "mass_coupled": "mass", "tension": "force", "mass_per_length": "mass_per_length", "bending_rigidity_coupled": "bending_rigidity",
    "bending_rigidity_uncoupled": "bending_rigidity", "torsional_rigidity": "bending_rigidity",
    "polar_inertia_per_length": "inertia_per_length", "rotary_inertia_per_length": "inertia_per_length",
    "shear_rigidity": "force", "mass": "mass", "polar_inertia": "inertia", "diametral_inertia_coupled": "inertia",
    "diametral_inertia_uncoupled": "inertia", "stiffness": "translational_stiffness", "stiffness_coupled": "translational_stiffness",
    "stiffness_uncoupled": "translational_stiffness", "tilt_stiffness": "rotational_stiffness",
    "tilt_stiffness_coupled": "rotational_stiffness", "tilt_stiffness_uncoupled": "rotational_stiffness",
    "twist_stiffness": "rotational_stiffness", "damping_coupled": "damping", "damping_uncoupled": "damping",
    "axial_stiffness": "translational_stiffness", "axial_damping": "damping", "axial_rigidity": "force",
    "internal_damping": "time", "rayleigh_beta": "time", "rayleigh_alpha": "rate",
} | {k: "translational_stiffness" if k[0] == "k" else "damping" for k in COEFFICIENT_NAMES}  # fmt: skip
SCALE_RANGE = (1e-15, 1e15)
_SCALE_UNIT = {"length": "m", "mass_per_length": "kg/m", "bending_rigidity": "N·m²", "inertia_per_length": "kg·m", "force": "N",
               "mass": "kg", "inertia": "kg·m²", "translational_stiffness": "N/m", "rotational_stiffness": "N·m/rad", "time": "s",
               "damping": "N·s/m", "rate": "1/s"}  # fmt: skip
# a bearing spring may be stiffer, to pin a shaft end: stiff springs are solved exactly (kept apart
# from the rest, solve.stiff_springs), so this only bounds the gyroscopic solver's round-off
# ε·sqrt(k) (1e-8 of the frequencies at 1e16).  Below BEARING_SPRING_MIN a bearing spring is
# round-off beside the shaft: the rigid motion it holds has no resolvable stiffness.
BEARING_SPRING_MAX = 1e16
BEARING_SPRING_MIN = 1e-12
# a mesh or belt spring far stiffer than its shafts is solved exactly the same way (its factor
# kept apart, solve.stiff_springs): frequencies converge as 1/k to the rigid-coupling limit up
# to 1e16 × the reference stiffness on spur-ch2, helical-ch3 and belt-ch4 (tests/test_faults_numerics),
# so couplings stop where bearings do
COUPLING_SPRING_MAX = BEARING_SPRING_MAX


def check_scales(system: DriveSystem) -> None:
    """Refuse a drive with any part property outside ``SCALE_RANGE`` times its reference scale.

    Finite inputs can still combine into matrices that no double-precision eigen-solver can
    take (a disk 1e20 times heavier than the shaft, a mesh 1e-20 times softer than it); naming
    the property beats a NaN.  Zero is allowed where the part allows it.
    """
    from dataclasses import fields as dc_fields

    sc = Scales.of(system)
    lo, hi = SCALE_RANGE
    names = ("length", "mass_per_length", "bending_rigidity", "mass", "inertia", "time", "translational_stiffness",
             "rotational_stiffness", "force")  # fmt: skip
    try:
        refs = {n: float(getattr(sc, n)) for n in names} | {
            "inertia_per_length": sc.mass_per_length * sc.length**2,
            "damping": sc.translational_stiffness * sc.time,
            "rate": 1.0 / sc.time,
        }
    except ArithmeticError:
        refs = {"time": math.nan}
    for n, ref in refs.items():  # the scales themselves must leave room for the parts' ratios
        if not (math.isfinite(ref) and 1e-100 <= ref <= 1e100):
            s1 = system.shafts[0]
            raise InputError(f"shafts.{s1.name}", s1.length,
                             f"a reference shaft whose scales are of a physical size (its {n} scale is {ref:.3g} {_SCALE_UNIT.get(n, '')})")  # fmt: skip
    parts = [(f"shafts.{s.name}", s) for s in system.shafts] + [(f"disks.{d.name}", d) for d in system.disks]
    parts += [(f"{'meshes' if isinstance(c, GearMesh) else 'belts'}.{c.name}", c) for c in system.couplings]
    parts += [(f"shafts.{s.name}.{side}", getattr(s, side)) for s in system.shafts for side in ("left_bearing", "right_bearing")
              if getattr(s, side) is not None and "flexible" in (getattr(s, side).kind, getattr(s, side).axial)]  # fmt: skip
    parts += [(f"shafts.{s.name}.{side}", getattr(s, side).coefficients) for s in system.shafts for side in ("left_bearing", "right_bearing")
              if getattr(s, side) is not None and getattr(s, side).kind == "coefficients"]  # fmt: skip
    for where, part in parts:
        top = BEARING_SPRING_MAX if isinstance(part, Bearing) else COUPLING_SPRING_MAX if isinstance(part, (GearMesh, BeltSpan)) else hi
        for f in dc_fields(part):
            attr = _FIELD_SCALE.get(f.name)
            for value in np.atleast_1d(getattr(part, f.name)).tolist() if attr is not None else ():  # (tabulated coefficients: each)
                if value is None or value == 0:
                    continue
                ratio = abs(value) / refs[attr]
                low = BEARING_SPRING_MIN if isinstance(part, Bearing) and attr.endswith("_stiffness") else lo
                high = BEARING_SPRING_MAX if attr in ("translational_stiffness", "damping") and top == hi and where.startswith("shafts.") else top
                if not (math.isfinite(ratio) and low <= ratio <= high):
                    raise InputError(f"{where}.{f.name}", value, f"within [{low:g}, {high:g}] × its reference scale {refs[attr]:.4g} "
                                     f"{_SCALE_UNIT[attr]} (from shaft 1; inputs this extreme cannot be solved)")  # fmt: skip


def _as_floats(name: str, value, rule: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, value, rule) from None


def energy_fractions(energies: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-category fractions of each mode's strain energy (zero where a mode has none)."""
    tot = sum(np.abs(v) for v in energies.values())
    safe = np.where(tot > 0, tot, 1.0)
    return {c: np.where(tot > 0, np.abs(v) / safe, 0.0) for c, v in energies.items()}


class EigenvalueView:
    """Derived views shared by every result that holds ``eigenvalues`` λ = σ + iω and ``energies``."""

    eigenvalues: np.ndarray
    energies: dict[str, np.ndarray]

    @property
    def frequencies_dimensionless(self) -> np.ndarray:
        return np.abs(self.eigenvalues.imag)

    @property
    def growth_rates_dimensionless(self) -> np.ndarray:
        return self.eigenvalues.real

    @property
    def damping_ratios(self) -> np.ndarray:
        """ζ = −σ/|λ| per mode (λ = σ ± iω_d; 0 for rigid-body modes, negative for growing ones)."""
        mag = np.abs(self.eigenvalues)
        return np.where(mag > 0, -self.eigenvalues.real / np.where(mag > 0, mag, 1.0), 0.0)

    @property
    def log_decrements(self) -> np.ndarray:
        """Logarithmic decrement δ = −2πσ/ω_d = 2πζ/√(1 − ζ²) per mode: ln of the ratio of
        successive peaks of the free decay (negative: unstable; ±inf for a non-oscillating root,
        0 for rigid-body modes)."""
        lam = self.eigenvalues
        w = np.abs(lam.imag)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, -2 * np.pi * lam.real / np.where(w > 0, w, 1.0), np.where(lam.real == 0, 0.0, -np.sign(lam.real) * np.inf))

    def energy_fractions(self) -> dict[str, np.ndarray]:
        """Fractions of the modal strain energy per category (zero for rigid-body modes)."""
        return energy_fractions(self.energies)


_SHORT = {"uncoupled": "u", "coupled": "c", "bending": "b", "torsion": "t", "longitudinal": "long", "belt": "belt"}


def _short(cat: str) -> str:
    """Column header of an energy category: ``bending_1_uncoupled`` -> ``b1u`` (the table's legend line spells it out)."""
    return "".join(_SHORT.get(w, w) for w in cat.split("_")) if cat.startswith(("bending", "torsion")) else cat


@dataclass(frozen=True)
class Mode:
    """One mode of a :class:`Modes` result, by its 1-based number (``modes[20]``)."""

    number: int
    frequency_hz: float
    frequency_dimensionless: float
    growth_rate_dimensionless: float
    whirl: str | None
    rigid_body: bool
    energy_fractions: dict[str, float]
    shape: np.ndarray = dc_field(repr=False)  # full coordinates, mass-normalised


@dataclass
class Modes(EigenvalueView):
    """Natural modes of a drive at one speed, in ascending frequency (rigid-body modes first).

    ``shapes[:, k]`` are full coordinates (real for non-spinning drives, complex otherwise).
    ``energies[category][k]`` is the time-averaged strain energy of mode k in that category;
    :meth:`energy_fractions` normalises them to sum to one.
    """

    drive: Drive
    speed_dimensionless: float
    eigenvalues: np.ndarray  # λ = σ + iω, dimensionless
    shapes: np.ndarray
    energies: dict[str, np.ndarray]
    rigid: np.ndarray  # bool per mode
    whirl: list[str | None]

    @property
    def count(self) -> int:
        return self.eigenvalues.size

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.drive.scales.frequency_hz(self.frequencies_dimensionless)

    @property
    def categories(self) -> list[str]:
        return list(self.energies)

    def _number(self, n, name: str = "mode") -> int:
        """Check a 1-based mode number (mode 1 is the rigid-body rotation where there is one)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= self.count:
            raise InputError(name, n, f"a mode number within 1..{self.count} (modes are numbered from 1)")
        return int(n)

    def energy_fractions(self, n: int | None = None) -> dict[str, np.ndarray] | dict[str, float]:
        """Fractions of the modal strain energy per category (zero for rigid-body modes); of mode n (1-based) if given."""
        fr = energy_fractions(self.energies)
        if n is None:
            return fr
        k = self._number(n) - 1
        return {c: float(v[k]) for c, v in fr.items()}

    def __getitem__(self, n: int) -> Mode:
        """Mode ``n`` (1-based, as in the CLI table: ``modes[1]`` is the rigid-body rotation where there is one)."""
        k = self._number(n) - 1
        return Mode(n, float(self.frequencies_hz[k]), float(self.frequencies_dimensionless[k]), float(self.growth_rates_dimensionless[k]),
                    self.whirl[k], bool(self.rigid[k]), self.energy_fractions(n), self.shapes[:, k])  # fmt: skip

    def __len__(self) -> int:
        return self.count

    def __iter__(self):
        return (self[n] for n in range(1, self.count + 1))

    def field(self, n: int, shaft: int, fld: str, x, deriv: int = 0, *, dimensionless: bool = False) -> np.ndarray:
        """Mode n's (1-based) field ('u', 'v', 'theta', or 'axial' on a shaft with an axial field) on shaft
        ``shaft`` (1-based) at stations x (m).

        In SI: deflections u, v (and the axial displacement) in m, the twist θ in rad, their ``deriv``-th
        derivatives per m^deriv (slope in m/m, curvature in 1/m, ...), for the mass-normalised mode (unit
        modal coordinate).  ``dimensionless=True``: the dissertation's fields, x and displacements in units of L1.
        Real for a real mode (a drive at rest without dampers), complex for a whirling or damped one.
        """
        k = self._number(n) - 1
        nshafts = len(self.drive.system.shafts)
        if isinstance(shaft, bool) or not isinstance(shaft, (int, np.integer)) or not 1 <= shaft <= nshafts:
            raise InputError("shaft", shaft, f"a shaft number within 1..{nshafts}")
        if fld not in ("u", "v", "theta", "axial"):
            raise InputError("field", fld, "'u', 'v', 'theta' or 'axial'")
        if fld == "axial" and not self.drive.disc.has_axial(int(shaft) - 1):
            raise InputError("field", fld, f"'u', 'v' or 'theta' (shaft {shaft} has no axial field: give it axial_rigidity)")
        if deriv not in (0, 1, 2, 3):
            raise InputError("deriv", deriv, "0, 1, 2 or 3")
        L = self.drive.scales.length
        xs = _as_floats("x", x, "stations (numbers)" if dimensionless else "stations in m (numbers)") / (1.0 if dimensionless else L)
        q = self.shapes[:, k]
        if not np.any(q.imag):  # a real mode (non-spinning, undamped): real fields, not +0j
            q = q.real
        val = self.drive.disc.field_values(q, int(shaft) - 1, fld, xs, deriv)
        if dimensionless:
            return val
        # d^k/dx^k in 1/m^k: the dimensionless derivative over L^k; a deflection in L1 is L metres
        return val * ((L if fld != "theta" else 1.0) / L**deriv)

    @property
    def speed_rpm(self) -> float:
        return float(self.drive.scales.speed_rad_s(self.speed_dimensionless) * 60 / (2 * math.pi))

    def to_dict(self) -> dict:
        fr = self.energy_fractions()
        modes = []
        for k in range(self.count):
            d = {
                "index": k + 1,
                "frequency_dimensionless": float(self.frequencies_dimensionless[k]),
                "frequency_hz": float(self.frequencies_hz[k]),
                "energy_fractions": {c: float(v[k]) for c, v in fr.items()},
            }
            if self.drive.first_order:
                d["growth_rate_dimensionless"] = float(self.growth_rates_dimensionless[k])
                d["growth_rate_per_s"] = float(self.drive.scales.speed_rad_s(self.growth_rates_dimensionless[k]))
                d["damping_ratio"] = float(self.damping_ratios[k])
                d["log_decrement"] = float(self.log_decrements[k])
                d["whirl"] = self.whirl[k]
            if self.rigid[k]:
                d["rigid_body"] = True
            modes.append(d)
        return {"system": self.drive.system.name, "speed_rpm": self.speed_rpm, "modes": modes}

    def table(self, dimensionless: bool = False) -> str:
        """The table ``drivedyn modes`` prints (``print(modes)`` shows the same): frequencies in Hz,
        growth rates in 1/s; ``dimensionless=True`` (``--dimensionless``) adds the dimensionless ω
        and gives the growth rates in the dissertation's time unit."""
        d = self.drive
        cats = self.categories
        spin = d.first_order and (self.speed_dimensionless > 0 or d.damped)
        growth = self.growth_rates_dimensionless if dimensionless else d.scales.speed_rad_s(self.growth_rates_dimensionless)
        head = f"{'mode':>4}" + (f" {'omega':>13}" if dimensionless else "") + f" {'f [Hz]':>12}"
        head += (f" {'growth':>10} {'whirl':>8}" if dimensionless else f" {'growth [1/s]':>12} {'whirl':>8}") if spin else ""
        head += "".join(f" {_short(c):>10}" for c in cats)
        what = "omega: dimensionless frequency; columns after f" if dimensionless else "columns after f"
        lines = [
            (f"{d.system.name}: {self.count} modes, formulation {d.formulation}, Ω = {self.speed_dimensionless:g}"
             f" ({self.speed_rpm:.6g} rpm), basis {d.basis.bending}/{d.basis.torsion}"),
            (f"{what}: fractions of modal strain energy"
             f" ({', '.join(f'{_short(c)}={c}' for c in cats if _short(c) != c) or 'as named'})"),
            head,
        ]
        fr = self.energy_fractions()
        for k in range(self.count):
            row = f"{k + 1:>4}" + (f" {self.frequencies_dimensionless[k]:>13.6f}" if dimensionless else "") + f" {self.frequencies_hz[k]:>12.6g}"
            if spin:
                row += f" {growth[k]:>{10 if dimensionless else 12}.3g} {self.whirl[k] or '-':>8}"
            row += "".join(f" {fr[c][k]:>10.4f}" for c in cats)
            if self.rigid[k]:
                row += "  rigid-body rotation"
            lines.append(row)
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def __repr__(self) -> str:
        return self.table()

    # -- tables and plots (drivedyn.results) --------------------------------------------------------
    def to_dataframe(self):
        """A pandas DataFrame, one row per mode (index ``mode``, 1-based): frequencies, growth
        rate, whirl and the energy fractions (``energy_fraction_<category>``); options in ``attrs``."""
        from .results import modes_dataframe

        return modes_dataframe(self)

    def to_xarray(self):
        """An xarray Dataset over ``mode`` and ``category`` (frequencies, energies, fractions)."""
        from .results import modes_dataset

        return modes_dataset(self)

    def plot(self, target=None, *, kind: str = "energies", modes: Sequence[int] | None = None):
        """Plot the modes: ``kind="energies"`` stacked energy-fraction bars (on an Axes, to a file
        or a new figure), ``kind="shapes"`` the mode shapes of ``modes`` (to a file or a new figure).

        ``modes`` are 1-based mode numbers (default: every elastic mode; for shapes the first four).
        Returns the figure when ``target`` is None.
        """
        from .plot.energy import draw_energy_fractions
        from .results import finish, phase_aligned, plot_target

        if kind == "shapes":
            from matplotlib.axes import Axes

            from .plot.modeshape import plot_mode_shapes

            if isinstance(target, Axes):
                raise InputError("target", "Axes", "a file path or None for kind='shapes' (one panel per mode and shaft)")
            numbers = list(modes) if modes is not None else [n for n in range(1, self.count + 1) if not self.rigid[n - 1]][:4]
            return plot_mode_shapes(phase_aligned(self), numbers, path=target)
        if kind != "energies":
            raise InputError("kind", kind, "'energies' or 'shapes'")
        fig, ax, path = plot_target(target, width=7.4, height=3.4)
        draw_energy_fractions(ax, self, modes)
        ax.set_title(f"{self.drive.system.name}: modal strain energy, Ω = {self.speed_dimensionless:g}")
        return finish(fig, path)


@dataclass(frozen=True)
class STE:
    """Loaded static transmission error e = E0·e^{ipt} of a gear mesh.

    The mesh spring carries the deflection less the error, so its energy is ½·km·(δ − e)² and the
    mesh force is km·(δ − e): gears that turn freely (δ = e) carry none.  (The dissertation writes
    e inside δ with the opposite sign; only phases differ.)  E0 is ``amplitude_dimensionless`` (in
    units of L1, as in the dissertation) unless ``amplitude_m`` (metres) is given; the amplitude may
    also be a quantity with its unit, ``STE("mesh", "1 um")``, as ``--amplitude`` takes it.
    """

    mesh: str = "mesh"
    amplitude_dimensionless: float = 1.0
    amplitude_m: float | None = None

    def amplitude(self, scales) -> float:
        if self.amplitude_m is not None:
            return require_finite("amplitude_m", self.amplitude_m) / scales.length
        return _amplitude(self.amplitude_dimensionless, "length", scales)


@dataclass(frozen=True)
class ShaftForce:
    """Harmonic force on a shaft at station ``x`` (m) in plane 'coupled' (v) or 'uncoupled' (u), or
    along the shaft axis ('axial', on a shaft with an axial field).

    The amplitude is ``amplitude_dimensionless`` (in units of E1·Isy1/L1², the dissertation's
    E0) unless ``amplitude_newton`` is given, or a quantity with its unit (``"100 N"``); ``x`` may
    be a length with its unit (``"200 mm"``).
    """

    shaft: int = 1  # 1-based
    plane: Literal["coupled", "uncoupled", "axial"] = "coupled"
    x: float = 0.0  # m from the bearing end
    amplitude_dimensionless: float = 1.0
    phase_deg: float = 0.0
    amplitude_newton: float | None = None

    def amplitude(self, scales) -> float:
        if self.amplitude_newton is not None:
            return require_finite("amplitude_newton", self.amplitude_newton) / scales.force
        return _amplitude(self.amplitude_dimensionless, "force", scales)


@dataclass(frozen=True)
class ShaftTorque:
    """Harmonic torque about a shaft's axis at station ``x`` (m): e.g. crankshaft torque fluctuation.

    The amplitude is ``amplitude_dimensionless`` (in units of E1·Isy1/L1) unless
    ``amplitude_newton_metre`` is given, or a quantity with its unit (``"20 N m"``); ``x`` may be a
    length with its unit.
    """

    shaft: int = 1  # 1-based
    x: float = 0.0  # m from the bearing end
    amplitude_dimensionless: float = 1.0
    phase_deg: float = 0.0
    amplitude_newton_metre: float | None = None

    def amplitude(self, scales) -> float:
        if self.amplitude_newton_metre is not None:
            return require_finite("amplitude_newton_metre", self.amplitude_newton_metre) / scales.rotational_stiffness
        return _amplitude(self.amplitude_dimensionless, "torque", scales)


def _amplitude(value, kind: str, scales) -> float:
    """An excitation's E0: a number as it is (dimensionless), a quantity string (``"1 um"``) by the drive's scales."""
    if isinstance(value, str):
        from .units import dimensionless

        return require_finite("amplitude", dimensionless(value, kind, scales, "amplitude"))
    return require_finite("amplitude_dimensionless", value)


Excitation = STE | ShaftForce | ShaftTorque


def _excitations(excitation) -> list:
    """One excitation or a non-empty list of them."""
    if isinstance(excitation, (STE, ShaftForce, ShaftTorque)):
        return [excitation]
    try:
        exc = list(excitation)
    except TypeError:
        raise InputError("excitation", type(excitation).__name__, "an STE, ShaftForce or ShaftTorque, or a list of them") from None
    if not exc or not all(isinstance(e, (STE, ShaftForce, ShaftTorque)) for e in exc):
        raise InputError("excitation", excitation if not exc else [type(e).__name__ for e in exc],
                         "an STE, ShaftForce or ShaftTorque, or a non-empty list of them")  # fmt: skip
    return exc


@dataclass
class Response:
    """Complex amplitudes of named outputs over excitation frequencies (dimensionless)."""

    frequencies_dimensionless: np.ndarray
    outputs: dict[str, np.ndarray]  # name -> complex (nfreq,)
    units: dict[str, str]
    damping: float
    modes_used: list[int] | None = None
    hz_per_unit: float | None = None  # Hz per unit of dimensionless frequency (1/(2π·T0)), when known
    scales: Scales | None = None  # the drive's reference scales (SI outputs), when known
    system: str = "drive"  # the drive's name, for the table
    speed_dimensionless: float = 0.0  # shaft-1 speed Ω of the response

    def amplitude(self, name: str) -> np.ndarray:
        if name not in self.outputs:
            raise InputError("output", name, f"one of {sorted(self.outputs)}")
        return np.abs(self.outputs[name])

    def db(self, name: str) -> np.ndarray:
        return 20 * np.log10(np.maximum(self.amplitude(name), 1e-300))

    def si(self) -> tuple[dict[str, np.ndarray], dict[str, str]]:
        """The outputs in SI, each named with its unit: ``mesh_deflection_m``, ``mesh_force_N``,
        ``disk1_torsion_rad``, ``belt_tension_N`` (complex amplitudes, as :attr:`outputs`)."""
        from .results import response_si

        if self.scales is None:
            raise InputError("response", "without scales", "a response computed by Drive.response (it knows the drive's scales)")
        vals, units = response_si(self, self.scales)
        name = {n: f"{n}_{units[n].replace('·', '')}" for n in vals}  # a moment: ..._Nm, in N·m
        return ({name[n]: v for n, v in vals.items()}, {name[n]: units[n] for n in vals})

    def to_dict(self, dimensionless: bool = False) -> dict:
        """What ``drivedyn response --json`` prints: outputs in SI named with their unit
        (``mesh_force_N``), or the dissertation's dimensionless outputs with ``dimensionless=True``."""
        vals, units = (self.outputs, self.units) if dimensionless or self.scales is None else self.si()
        out = {"frequencies_dimensionless": self.frequencies_dimensionless.tolist()}
        if self.hz_per_unit is not None:
            out["frequency_hz"] = self.frequencies_hz.tolist()
        return out | {
            "damping_ratio": self.damping,
            "modes_used": self.modes_used,
            "outputs": {k: {"amplitude": np.abs(v).tolist(), "phase_deg": np.degrees(np.angle(v)).tolist(), "unit": units[k]} for k, v in vals.items()},
        }

    @property
    def frequencies_hz(self) -> np.ndarray | None:
        """Excitation frequencies in Hz (None when the response was built without the drive's scales)."""
        return None if self.hz_per_unit is None else self.frequencies_dimensionless * self.hz_per_unit

    def table(self, dimensionless: bool = False) -> str:
        """The table ``drivedyn response`` prints: |amplitude| of every output at every frequency,
        in SI named with the units (``dimensionless=True``: the dissertation's units, as ``--dimensionless``)."""
        dimensionless = dimensionless or self.scales is None
        vals, units = (self.outputs, self.units) if dimensionless else self.si()
        names = list(vals)
        width = {n: max(12, len(n)) for n in names}
        hz = self.frequencies_hz
        head = (f"{'p':>11} " if dimensionless or hz is None else "") + (f"{'f [Hz]':>11}" if hz is not None else "")
        head += "".join(f" {n:>{width[n]}}" for n in names)
        reading = "dimensionless (the dissertation's units)" if dimensionless else "SI, each output named with its unit"
        speed = f"Ω = {self.speed_dimensionless:g}"
        if self.scales is not None:
            speed += f" ({self.scales.speed_rad_s(self.speed_dimensionless) * 60 / (2 * math.pi):.6g} rpm)"
        lines = [f"{self.system}: |amplitude| per output ({reading}), damping ratio {self.damping:g}, {speed}", head]
        for i, p in enumerate(self.frequencies_dimensionless):
            row = (f"{p:>11.6g} " if dimensionless or hz is None else "") + (f"{hz[i]:>11.6g}" if hz is not None else "")
            lines.append(row + "".join(f" {abs(vals[n][i]):>{width[n]}.6g}" for n in names))
        lines.append("units: " + ", ".join(f"{n} [{units[n]}]" for n in names))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def __repr__(self) -> str:  # a readable summary: the peak of every output
        p = self.frequencies_dimensionless
        hz = self.frequencies_hz
        span = f"p = {p.min():g} … {p.max():g}" + (f" ({hz.min():.4g} … {hz.max():.4g} Hz)" if hz is not None else "")
        used = "all modes" if self.modes_used is None else f"modes {self.modes_used}"
        lines = [f"Response at {p.size} frequencies, {span}, damping ratio {self.damping:g}, {used}",
                 f"{'output':<34} {'unit':>12} {'peak |amplitude|':>17} {'at p':>11}" + (f" {'at f (Hz)':>11}" if hz is not None else "")]  # fmt: skip
        for name, v in self.outputs.items():
            j = int(np.argmax(np.abs(v)))
            row = f"{name:<34} {self.units[name]:>12} {abs(v[j]):>17.6g} {p[j]:>11.6g}"
            lines.append(row + (f" {hz[j]:>11.6g}" if hz is not None else ""))
        return "\n".join(lines)

    # -- tables and plots (drivedyn.results) --------------------------------------------------------
    def to_dataframe(self):
        """A pandas DataFrame, one row per frequency: ``<output>_amplitude`` and ``<output>_phase_deg``."""
        from .results import response_dataframe

        return response_dataframe(self)

    def to_xarray(self):
        """An xarray Dataset over ``frequency`` with one complex variable per output (``units`` attribute)."""
        from .results import response_dataset

        return response_dataset(self)

    def plot(self, target=None, *, outputs: Sequence[str] | None = None, db: bool = True, phase: bool = True):
        """The FRF of ``outputs`` (default: every output the excitation reaches).

        ``target``: a file path (.png/.pdf/.svg) or None (returns the figure): one magnitude axis per unit and
        a phase axis (:func:`drivedyn.plot.response.plot_frf`); or a matplotlib Axes: the magnitudes of
        outputs that share one unit. dB re 1 unit unless ``db=False``; the abscissa is in Hz when the
        response knows the drive's time scale.
        """
        from matplotlib.axes import Axes

        from .plot.response import draw_magnitude, plot_frf, reached_outputs
        from .results import check_target, finish

        for n in outputs or ():
            if n not in self.outputs:
                raise InputError("outputs", n, f"one of {sorted(self.outputs)}")
        if not isinstance(target, Axes):
            check_target(target)
            fig = plot_frf(self, None, outputs=outputs, db=db, phase=phase, title=f"forced response, damping ratio {self.damping:g}")
            return finish(fig, target)
        names = list(outputs) if outputs is not None else reached_outputs(self.outputs)
        units = {self.units[n] for n in names}
        if len(units) > 1:
            raise InputError("outputs", names, "outputs of one unit on one Axes (or a file path / None for one axis per unit)")
        hz = self.frequencies_hz
        x, label = (hz, "excitation frequency (Hz)") if hz is not None else (self.frequencies_dimensionless, "excitation frequency p (dimensionless)")
        draw_magnitude(target, x, {n: self.outputs[n] for n in names}, units.pop(), db=db)
        target.set_xlabel(label)
        target.legend(fontsize=7)
        return None


def axial_load_rows(disc: Discretization, with_deflections: bool = False) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Rows of the dynamic axial load on each axially supporting bearing:
    ``bearing_<shaft>_<side>_force_axial`` (beside the radial ``..._force_uncoupled``/``_coupled``).

    The force the shaft end puts on the bearing along +x: a thrust spring's k·a(end) (a damper's
    c·ȧ is added by :meth:`Drive.response`, from the rows ``axial_deflection_<shaft>_<side>`` that
    ``with_deflections`` adds for damped thrust bearings), a rigid axial support's reaction, the
    bar's end force ±EA·a'(end) (+ at the left end, − at the right), taken from the strain of the
    bar (it converges more slowly than the displacement, see tests/test_axial.py).
    """
    rows: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    sc = disc.scales
    for i, shaft in enumerate(disc.system.shafts):
        if not disc.has_axial(i):
            continue
        for side, b, x in (("left", shaft.left_bearing, 0.0), ("right", shaft.right_bearing, shaft.length / sc.length)):
            if b is None or b.axial == "free":
                continue
            if b.axial == "flexible":
                if b.axial_damping and with_deflections:
                    rows[f"axial_deflection_{shaft.name}_{side}"] = disc.row(i, "axial", x)
                    units[f"axial_deflection_{shaft.name}_{side}"] = "L1"
                row = b.axial_stiffness / sc.translational_stiffness * disc.row(i, "axial", x)
            else:
                ea = shaft.axial_rigidity * sc.length**2 / sc.bending_rigidity
                row = (1.0 if side == "left" else -1.0) * ea * disc.row(i, "axial", x, 1)
            rows[f"bearing_{shaft.name}_{side}_force_axial"] = row
            units[f"bearing_{shaft.name}_{side}_force_axial"] = "E1·Isy1/L1²"
    return rows, units


class Drive:
    """A drive discretised with global bases, ready for modal and response analysis.

    Parameters
    ----------
    system:
        The parts (see :mod:`drivedyn.model` and :mod:`drivedyn.presets`), a preset name
        (``"spur-ch2"``), or a TOML system file (a path, or a loaded
        :class:`~drivedyn.config.SystemFile`): the file's speed, basis and formulation are kept
        unless given here.
    basis:
        Basis sizes per field and segment; the defaults converge the first 40 frequencies of the
        Chapter 2 drive to a relative 1e-8.
    formulation:
        ``"inertial"`` (default, physically consistent fixed-frame model) or ``"dissertation"``
        (the rotating-frame equations printed in Chapters 3–4).  Identical for drives that do not
        spin.
    speed:
        The drive's default shaft-1 speed for :meth:`modes` and :meth:`response`: a quantity
        (``"1500 rpm"``, ``"157 rad/s"``) or the dimensionless Ω (default: the file's, else 0).
    disk_lever:
        Dissertation formulation only: ``"printed"`` lever ℓ = L + hc on tip-disk velocities (as
        printed; reproduces the figures) or ``"rigid"`` (ℓ = 0).
    """

    def __init__(
        self,
        system: DriveSystem | str | Path,
        basis: BasisSizes | None = None,
        formulation: str | None = None,
        disk_lever: str = "printed",
        speed: float | str | None = None,
    ):
        file_speed = None
        if isinstance(system, (str, Path)):  # a system file, or a preset name as on the command line
            from .config import load_system_file
            from .presets import PRESETS, get_preset

            name = {"spur": "spur-ch2", "helical": "helical-ch3", "belt": "belt-ch4"}.get(str(system), str(system))
            if name in PRESETS:
                system = PRESETS[name].build()
            elif str(system).endswith(".toml") or Path(system).is_file():
                system = load_system_file(system)
            else:
                get_preset(name)  # raises with a did-you-mean hint
        if type(system).__name__ == "SystemFile":  # (config is imported only for files)
            basis = basis if basis is not None else system.basis
            formulation = formulation or system.formulation
            file_speed, system = system.speed(), system.system
        formulation = formulation or "inertial"
        if formulation not in FORMULATIONS:
            raise InputError("formulation", formulation, f"one of {list(FORMULATIONS)}")
        if disk_lever not in ("printed", "rigid"):
            raise InputError("disk_lever", disk_lever, "'printed' or 'rigid'")
        if not isinstance(system, DriveSystem):
            raise InputError("system", type(system).__name__, "a drivedyn.DriveSystem or the path of a TOML system file")
        if basis is not None and not isinstance(basis, BasisSizes):
            raise InputError("basis", type(basis).__name__, "a drivedyn.BasisSizes or None")
        check_scales(system)
        self.system = system
        self.formulation = formulation
        self.disk_lever = disk_lever
        self.disc = Discretization(system, basis)
        self.scales = self.disc.scales
        # assembly keeps M, G, Kc, C, the whirl couplings and one K per energy category, all n × n
        n, cats = self.disc.n, 4 * len(system.shafts) + 2 * len(system.couplings)
        check_memory("system", f"{system.name!r}: {len(system.shafts)} shafts, {n} coordinates", 8.0 * n * n * (4 + 2 * len(system.shafts) + cats),
                     "the matrices of its discretisation")  # fmt: skip
        self.mats: Matrices = assemble(self.disc, formulation, disk_lever)
        self.red: Reduction = reduce(self.mats)
        T = self.red.T
        self.spinning = bool(np.any(self.mats.G) or np.any(self.mats.Kc))
        self._gyro_cache: tuple | None = None
        self.M = T.T @ self.mats.M @ T
        self.K = reduced_stiffness(self.mats, self.red)
        zero = np.zeros_like(self.M)
        self.G = T.T @ self.mats.G @ T if self.spinning else zero
        self.Kc = T.T @ self.mats.Kc @ T if self.spinning else zero
        # bearings by coefficients (speed-dependent, cross-coupled: K may be unsymmetric) enter at
        # each speed through the journal rows, see bearing_matrices
        self.speed_ratios = np.asarray(system.speed_ratios(), dtype=float)
        self.coefficient_bearings = [(name, i, b, rows) for name, i, b, rows in self.mats.supports if b.kind == "coefficients"]
        # bearing dampers (and coefficient bearings) make every solve first order (at rest too);
        # their modes decay (σ < 0) or, with cross-coupling, may grow
        self.damped = (self.mats.C is not None and bool(np.any(self.mats.C))) or bool(self.coefficient_bearings)
        self.C = T.T @ self.mats.C @ T if self.mats.C is not None else zero
        # internal (rotating) shaft damping: circulatory stiffness Ω·Kq (see assemble._shaft_damping)
        self.Kq = T.T @ self.mats.Kq @ T if self.mats.Kq is not None else None
        # matrices that change with speed other than through Ω·G and Ω²·Kc (see speed_terms)
        self.speed_dependent = bool(self.coefficient_bearings) or self.Kq is not None
        self.first_order = self.spinning or self.damped
        if not all(np.all(np.isfinite(A)) for A in (self.M, self.K, self.G, self.Kc)):  # a backstop behind check_scales
            raise InputError("system", system.name, "a drive whose dimensionless matrices are finite (the inputs are too extreme)")
        self.speed_dimensionless = file_speed or 0.0
        if speed is not None:
            self.speed_dimensionless = self.speed_of(speed)

    @functools.cached_property
    def constraint_reactions(self):
        """Virtual-work rows of the loads at rigid and pinned bearings
        (:class:`drivedyn.reactions.ConstraintReactions`; None without such bearings)."""
        from .reactions import ConstraintReactions

        return ConstraintReactions.of(self)

    def speed_of(self, speed=None, rpm: float | None = None) -> float:
        """A shaft-1 speed as the dimensionless Ω: ``speed`` a quantity (``"1500 rpm"``) or Ω itself,
        or ``rpm`` a number in rpm; neither: the drive's default speed (the file's, else 0)."""
        if speed is not None and rpm is not None:
            raise InputError("rpm", rpm, "given without speed (they set the same speed)")
        if rpm is not None:
            return _check_speed(self.scales.speed_dimensionless(require_finite("rpm", rpm) * 2 * math.pi / 60))
        if speed is None:
            return self.speed_dimensionless
        from .units import dimensionless

        return _check_speed(dimensionless(speed, "speed", self.scales, "speed") if isinstance(speed, str) else speed)

    def frequencies_of(self, frequencies) -> np.ndarray:
        """Excitation frequencies as the dimensionless p: numbers as they are, or a string with a unit
        (``"100:2000:400 Hz"``, ``"50,60 Hz"``, ``"0:3000:31 rpm"``)."""
        if not isinstance(frequencies, str):
            return frequencies
        from .units import from_si, parse_values

        values, si = parse_values(frequencies, "frequency", "frequencies")
        return np.asarray(from_si(values, "frequency", self.scales) if si else values, dtype=float)

    @property
    def basis(self) -> BasisSizes:
        return self.disc.sizes

    @property
    def dof(self) -> int:
        return self.M.shape[0]

    # -- modes ------------------------------------------------------------------------------------
    def modes(self, count: int = 30, speed: float | str | None = None, *, rpm: float | None = None) -> Modes:
        """The lowest ``count`` modes (mode 1 first: rigid-body modes, then ascending frequency).

        ``speed`` of shaft 1: a quantity (``"1500 rpm"``) or the dimensionless Ω; or ``rpm=``;
        default: the drive's speed (the file's, else 0).
        """
        count = _check_count(count)
        speed = self.speed_of(speed, rpm)
        if self.disc.spans:  # a moving-string span diverges where its belt speed reaches its wave speed
            from .moving_belt import check_subcritical

            check_subcritical(self, speed)
        r = self.red.rigid_count
        n_el = max(count - r, 0)
        reduced = None
        if n_el > self.dof:
            raise InputError("count", count, f"<= {self.dof + r} for this basis (increase the basis sizes)")
        if n_el == 0 or not self._first_order_at(speed):  # (no elastic mode asked for: nothing to solve)
            w2, reduced = symmetric_modes(self.M, self.K, n_el) if n_el else (np.zeros(0), np.zeros((self.dof, 0)))
            if n_el:  # degenerate pairs in one deterministic basis (a u/v pair reads 1.0/0.0)
                reduced = canonical_degenerate(w2, reduced, self._plane_projection)
            lam = np.concatenate([np.zeros(r), 1j * np.sqrt(np.maximum(w2, 0.0))])
        else:
            lam, reduced, top = self._gyroscopic_modes(speed, n_el)
            self._warn_accuracy(speed, lam, r, top=top)
            lam = np.concatenate([np.zeros(r), lam])
        lam = lam[:count]
        reduced = reduced[:, : max(count - r, 0)]
        shapes = np.hstack([self.red.rigid, self.red.T @ reduced])
        if self.first_order:
            shapes = shapes.astype(complex)
        rigid = np.arange(lam.size) < r
        # strain energy per category (rigid-body modes carry none)
        elastic = shapes[:, min(r, count):]
        energies = {c: np.concatenate([np.zeros(min(r, count)), e]) for c, e in strain_energies(self.mats, self.red, elastic).items()}
        for name, i, b, rows in self.coefficient_bearings:  # their direct (symmetric) stiffness at this speed
            k = np.asarray(b.matrices_at(self.journal_rpm(i, speed))[0])
            kb = rows.T @ (0.5 * (k + k.T)) @ rows / self.scales.translational_stiffness
            energies[f"bearing_{i + 1}_{name.rsplit('.', 1)[1]}"] = np.concatenate([np.zeros(min(r, count)), self._strain_energy(kb, elastic)])
        # whirl direction is a fixed-frame notion: labelled in the inertial formulation only
        labelled = (self.spinning or self.Kq is not None) and self.formulation == "inertial" and speed > 0
        whirl = self._whirl_labels(shapes, lam) if labelled else [None] * lam.size
        whirl = [None if rigid[k] else w for k, w in enumerate(whirl)]
        return Modes(self, float(speed), lam, shapes, energies, rigid, whirl)

    def check_accuracy(self, speed: float | None = None, lowest: np.ndarray | None = None) -> None:
        """Warn (:class:`~drivedyn.errors.AccuracyWarning`, with the estimated error) where modes
        at ``speed`` are resolved to fewer than four digits; every solve path calls it (modes,
        response, Campbell diagrams, sweeps and studies at their highest speed)."""
        speed = self.speed_of(speed, None)
        if self._first_order_at(speed):
            lam = self._lowest_roots(speed) if lowest is None else np.asarray(lowest)
            self._warn_accuracy(speed, lam, self.red.rigid_count, stacklevel=4, top=self._largest_root(speed))

    def _lowest_roots(self, speed: float, count: int = 40) -> np.ndarray:
        """The lowest ``count`` elastic roots at a speed (for the accuracy estimate): from the cached
        full solve, else by the Campbell solver (a Ritz subspace, every pair checked on the full matrices)."""
        if self._gyro_cache is not None and self._gyro_cache[0] == float(speed):
            lam, _, _, keep = self._gyro_cache[1]
            return lam[keep]
        from .study.batch import SpinSolver

        return SpinSolver(self, min(count, self.dof), 1e-8, exact=False).eigenvalues(np.array([float(speed)]))[0]

    def _largest_root(self, speed: float) -> float:
        """max |λ| of the first-order problem at a speed, without a full eigen-solve.

        Arnoldi (ARPACK) on x ↦ −A⁻¹Bx of the pencil λA + B of :func:`drivedyn.solve.gyroscopic_eig`
        (A = diag(K, M), solves by an LU of K and a Cholesky factor of M: the largest roots are
        insensitive to M's conditioning) to 1e-6: the estimate is an order of magnitude (an 8-shaft
        train's call took 2.8-24 s at 1e-10, 2.3-2.8 s at 1e-6; at 1e-3 ARPACK returned 1.8× the
        largest root).  The full eigenvalues where that cannot be used (K singular, no convergence).  Only the accuracy estimate of :meth:`_warn_accuracy` needs it."""
        if self._gyro_cache is not None and self._gyro_cache[0] == float(speed):
            return float(np.abs(self._gyro_cache[1][0]).max())
        import scipy.linalg as sla

        from .solve import first_order_eigenvalues

        K, D, m = self.stiffness_at(speed), self.damping_at(speed), self.dof
        try:
            if 2 * m < 40:
                raise ValueError("small: solved in full")
            import scipy.sparse.linalg as spla

            lu = sla.lu_factor(K, check_finite=False)
            if np.min(np.abs(np.diag(lu[0]))) <= 1e-12 * np.abs(lu[0]).max():
                raise ValueError("K singular")
            cM = sla.cho_factor(self.M, check_finite=False)

            def op(x):
                x = np.asarray(x).ravel()
                q, v = x[:m], x[m:]
                return np.concatenate([v, -sla.cho_solve(cM, K @ q + D @ v, check_finite=False)])  # ẋ = −A⁻¹B x

            L = spla.LinearOperator((2 * m, 2 * m), matvec=op, dtype=float)
            ncv = min(2 * m - 1, 40)
            return float(np.abs(spla.eigs(L, k=4, which="LM", ncv=ncv, tol=1e-6, maxiter=50 * m, return_eigenvectors=False)).max())
        except (ValueError, RuntimeError, sla.LinAlgError, np.linalg.LinAlgError, ArithmeticError):  # (ARPACK errors are RuntimeErrors)
            return float(np.abs(first_order_eigenvalues(self.M, D, K)).max())

    def _warn_accuracy(self, speed: float, lam: np.ndarray, r: int, stacklevel: int = 3, top: float | None = None) -> None:
        """Speed against the drive's frequencies: the eigen-solver resolves every eigenvalue to about
        ε·max|λ| (the fastest ones grow with Ω), so slow modes beside fast ones lose digits."""
        top = float(np.abs(self._gyroscopic_system(speed)[0]).max()) if top is None else top
        f = np.abs(lam)
        if not f.size or not np.all(f > 0):
            return
        est = np.finfo(float).eps * top / f
        k = int(np.argmax(est))
        if est[k] > 1e-4:
            import warnings

            from .errors import AccuracyWarning

            warnings.warn(AccuracyWarning(f"speed Ω = {speed:g}: mode {k + 1 + r} (ω = {f[k]:.4g}) is resolved to about {est[k]:.0e} "
                                          f"relative only, beside eigenvalues of {top:.3g} (lower the speed)"), stacklevel=stacklevel)  # fmt: skip

    @functools.cached_property
    def _plane_projection(self) -> np.ndarray:
        """Stiffness of the uncoupled-plane bending (reduced coordinates): the projection that names
        the members of a degenerate pair (see :func:`drivedyn.solve.canonical_degenerate`)."""
        T = self.red.T
        Ku = sum((k for c, k in self.mats.K_parts.items() if c.endswith("_uncoupled")), np.zeros_like(self.mats.K))
        return T.T @ Ku @ T

    def journal_rpm(self, shaft: int, speed: float) -> float:
        """Spin speed (rpm, absolute) of shaft index ``shaft`` at dimensionless speed Ω of shaft 1."""
        return abs(float(self.speed_ratios[shaft]) * speed) / self.scales.time * 30.0 / math.pi

    def bearing_matrices(self, speed: float, full: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and damping of the bearings by coefficients at dimensionless speed Ω
        (dimensionless, reduced coordinates; full coordinates with ``full``)."""
        n = self.disc.n if full else self.dof
        if not self.coefficient_bearings:
            return np.zeros((n, n)), np.zeros((n, n))
        sc = self.scales
        B = len(self.coefficient_bearings)
        k, c = np.zeros((2 * B, 2 * B)), np.zeros((2 * B, 2 * B))
        for a, (_, i, b, _) in enumerate(self.coefficient_bearings):
            kk, cc = b.matrices_at(self.journal_rpm(i, speed))
            k[2 * a : 2 * a + 2, 2 * a : 2 * a + 2], c[2 * a : 2 * a + 2, 2 * a : 2 * a + 2] = kk, cc
        R = self._journal_rows[1 if full else 0]  # all journals' rows at once (2B × n): Σ Rᵀ k R = R̃ᵀ k̃ R̃
        return R.T @ (k / sc.translational_stiffness) @ R, R.T @ (c / (sc.translational_stiffness * sc.time)) @ R

    @functools.cached_property
    def _journal_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Journal rows (u, v) of the bearings by coefficients, stacked: (reduced, full) coordinates."""
        full = np.vstack([rows for *_, rows in self.coefficient_bearings])
        return full @ self.red.T, full

    def stiffness_at(self, speed: float) -> np.ndarray:
        """Reduced stiffness at speed Ω: K − Ω²Kc + Ω·Kq plus the bearings by coefficients (may be unsymmetric)."""
        K = self.K - speed**2 * self.Kc
        if self.Kq is not None:
            K = K + speed * self.Kq
        return K + self.bearing_matrices(speed)[0] if self.coefficient_bearings else K

    def speed_terms(self, speeds) -> tuple[np.ndarray, np.ndarray]:
        """(ΔK, ΔC) at each speed (S, dof, dof): what stiffness_at and damping_at add to
        K − Ω²Kc and ΩG + C (bearings by coefficients, internal-damping circulation)."""
        sp = np.atleast_1d(np.asarray(speeds, dtype=float))
        dK = np.zeros((sp.size, self.dof, self.dof))
        dC = np.zeros_like(dK)
        for j, w in enumerate(sp):
            if self.coefficient_bearings:
                dK[j], dC[j] = self.bearing_matrices(float(w))
            if self.Kq is not None:
                dK[j] += w * self.Kq
        return dK, dC

    def damping_at(self, speed: float) -> np.ndarray:
        """Reduced velocity matrix at speed Ω: ΩG + C plus the bearings by coefficients."""
        D = speed * self.G + self.C
        return D + self.bearing_matrices(speed)[1] if self.coefficient_bearings else D

    def _first_order_at(self, speed: float) -> bool:
        """Whether the modes at this speed need the first-order solver (spin or dampers)."""
        return self.damped or (self.spinning and speed != 0.0)

    def _gyroscopic_system(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(λ, V, P, keep) of the first-order problem at one speed (P: force → modal participation,
        see :func:`drivedyn.solve.gyroscopic_eig`); the last one is cached."""
        key = float(speed)
        if self._gyro_cache is not None and self._gyro_cache[0] == key:
            return self._gyro_cache[1]
        lam, V, _, P = gyroscopic_eig(self.M, self.damping_at(speed), self.stiffness_at(speed), participation=True)
        out = (lam, V, P, split_pairs(lam))
        self._gyro_cache = (key, out)
        return out

    def _gyroscopic_modes(self, speed: float, count: int) -> tuple[np.ndarray, np.ndarray, float]:
        """(λ, q, max |λ|) of the lowest ``count`` first-order modes at a speed."""
        K = self.stiffness_at(speed)
        if self.damped and not (self._gyro_cache is not None and self._gyro_cache[0] == float(speed)):
            # a damped drive is solved by QZ whatever the speed: right eigenvectors only (the left
            # ones, for a response's participations, are computed where a response asks)
            from .solve import first_order_eig

            lam, V = first_order_eig(self.M, self.damping_at(speed), K)
        else:
            lam, V, _, _ = self._gyroscopic_system(speed)
        keep = split_pairs(lam)[:count]
        q = normalise_modes(self.M, K, V[: self.dof, keep], lam[keep])
        return lam[keep], q, float(np.abs(lam).max())

    @staticmethod
    def _strain_energy(K: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        return 0.5 * np.sum((shapes.conj() * (K @ shapes)).real, axis=0)

    def _whirl_labels(self, shapes: np.ndarray, lam: np.ndarray) -> list[str | None]:
        """'forward', 'backward' or None per mode (see :mod:`drivedyn.whirl`)."""
        orbits = orbit_momenta(self.mats.whirl, shapes, lam)
        mass = np.real(np.sum(shapes.conj() * (self.mats.M @ shapes), axis=0))
        return list(whirl_labels(orbits, self.system.speed_ratios(), mass))

    # -- forced response ----------------------------------------------------------------------------
    def load_vector(self, excitation: Excitation, disc: Discretization | None = None) -> np.ndarray:
        """Generalised force on the full coordinates for unit time dependence (of ``disc``: another
        discretisation of the same drive, e.g. the released one of the bearing reactions)."""
        sc = self.scales
        disc = self.disc if disc is None else disc
        if isinstance(excitation, STE):
            mesh = next((c for c in self.system.couplings if c.name == excitation.mesh and isinstance(c, GearMesh)), None)
            if mesh is None:
                names = [c.name for c in self.system.couplings if isinstance(c, GearMesh)]
                raise InputError("excitation.mesh", excitation.mesh, f"one of the gear meshes {names}")
            km = mesh.stiffness / sc.translational_stiffness
            # mesh energy ½·km·(δ − e)²: the generalised force is +km·e·∂δ/∂q (δ = e without load)
            return km * excitation.amplitude(sc) * coupling_rows(disc, mesh.name)["delta"]
        if isinstance(excitation, (ShaftForce, ShaftTorque)):
            key = "force" if isinstance(excitation, ShaftForce) else "torque"
            nshafts = len(self.system.shafts)
            if excitation.shaft not in range(1, nshafts + 1):
                raise InputError(f"{key}.shaft", excitation.shaft, f"in 1..{nshafts}")
            shaft = self.system.shafts[excitation.shaft - 1]
            x = excitation.x
            if isinstance(x, str):  # a position with its unit, "200 mm"
                from .units import to_si

                x, with_unit = to_si(x, "length", f"{key}.x")
                if not with_unit:
                    raise InputError(f"{key}.x", excitation.x, "a position in m or with a unit ('200 mm')")
            x = require_finite(f"{key}.x", x)
            if not 0 <= x <= shaft.length:
                raise InputError(f"{key}.x", x, f"within [0, {shaft.length:g}] m")
            if isinstance(excitation, ShaftForce):
                if excitation.plane not in ("coupled", "uncoupled", "axial"):
                    raise InputError("force.plane", excitation.plane, "'coupled', 'uncoupled' or 'axial'")
                if excitation.plane == "axial" and not self.disc.has_axial(excitation.shaft - 1):
                    raise InputError("force.plane", "axial", f"'coupled' or 'uncoupled' (shaft {excitation.shaft} has no axial field: give it axial_rigidity)")
                fld = {"coupled": "v", "uncoupled": "u", "axial": "axial"}[excitation.plane]
            else:
                fld = "theta"
            amp = excitation.amplitude(sc) * np.exp(1j * math.radians(require_finite(f"{key}.phase_deg", excitation.phase_deg)))
            return amp * disc.row(excitation.shaft - 1, fld, x / sc.length)
        raise InputError("excitation", type(excitation).__name__, "an STE, ShaftForce or ShaftTorque")

    def output_rows(self) -> tuple[dict[str, np.ndarray], dict[str, str]]:
        """Rows of the standard outputs: disk centre deflections, twists, coupling deflections.

        Names follow the dissertation's single-coupling drives (``disk1_torsion``,
        ``mesh_deflection``, ``belt_stretch``); a shaft with several disks names them by disk, and
        several couplings of a kind are suffixed with the coupling's name.
        """
        rows: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for i, shaft in enumerate(self.system.shafts, start=1):
            disks = self.system.disks_on(shaft.name)
            for d in disks:
                stem = f"disk{i}" if len(disks) == 1 else d.name
                r = self.disc.disk_rows(d)
                items = [("deflection_uncoupled", r["uc"], "L1"), ("deflection_coupled", r["vc"], "L1"), ("torsion", r["theta"], "rad")]
                if self.disc.has_axial(i - 1):
                    items.append(("axial", r["axial"], "L1"))
                for key, row, unit in items:
                    rows[f"{stem}_{key}"] = row
                    units[f"{stem}_{key}"] = unit
        rows_ax, units_ax = axial_load_rows(self.disc, with_deflections=True)
        rows |= rows_ax
        units |= units_ax
        for c in self.system.couplings:
            cr = coupling_rows(self.disc, c.name)
            suffix = coupling_categories(self.system, c)["delta"].removeprefix("mesh").removeprefix("belt_longitudinal")
            if isinstance(c, GearMesh):
                rows["mesh_deflection" + suffix] = cr["delta"]
                units["mesh_deflection" + suffix] = "L1"
                if c.tilt_stiffness:
                    rows["mesh_tilt_deflection" + suffix] = cr["tilt"]
                    units["mesh_tilt_deflection" + suffix] = "rad"
            elif isinstance(c, BeltSpan):
                rows["belt_stretch" + suffix] = cr["delta"]
                rows["belt_twist" + suffix] = cr["tilt"]
                units |= {"belt_stretch" + suffix: "L1", "belt_twist" + suffix: "rad"}
                if c.name in self.disc.spans:  # a moving-string span: its transverse motion at mid-span
                    from .moving_belt import span_row

                    rows["belt_transverse_midspan" + suffix] = span_row(self.disc, c.name, 0.5)
                    units["belt_transverse_midspan" + suffix] = "L1"
        return rows, units

    def response(
        self,
        excitation: Excitation | Sequence[Excitation],
        frequencies: Sequence[float] | np.ndarray,
        damping: float | Sequence[float] = 0.02,
        speed: float | str | None = None,
        modes: Sequence[int] | None = None,
        count: int | None = None,
        *,
        rpm: float | None = None,
    ) -> Response:
        """Steady harmonic response by modal superposition with modal damping ratios.

        ``frequencies`` are dimensionless excitation frequencies p, or a string with a unit
        (``"100:2000:400 Hz"``); ``speed``/``rpm`` as in :meth:`modes`; ``modes`` (1-based, as
        reported by :meth:`modes`) restricts the superposition to those modes (one-, two-,
        three-mode approximations); by default all elastic modes of the basis are used.
        """
        frequencies = self.frequencies_of(frequencies)
        rule = "a non-empty list of finite values >= 0"
        p = _as_floats("frequencies", frequencies, rule)
        if p.ndim != 1 or p.size == 0 or not np.all(np.isfinite(p)) or np.any(p < 0):
            raise InputError("frequencies", frequencies, rule)
        if np.any(p > MAX_FREQUENCY_DIMENSIONLESS):
            raise InputError("frequencies", float(p.max()), f"<= {MAX_FREQUENCY_DIMENSIONLESS:g} (dimensionless)")
        zeta_in = np.atleast_1d(_as_floats("damping", damping, "within [0, 1)"))
        if not np.all(np.isfinite(zeta_in)) or np.any(zeta_in < 0) or np.any(zeta_in >= 1):
            raise InputError("damping", damping, "within [0, 1)")
        speed = self.speed_of(speed, rpm)
        if self.disc.spans:
            from .moving_belt import check_subcritical

            check_subcritical(self, speed)
        exc = _excitations(excitation)
        f = sum(self.load_vector(e) for e in exc)
        r = self.red.rigid_count
        total = r + self.dof if count is None else _check_count(count)
        if total > r + self.dof:
            raise InputError("count", count, f"<= {self.dof + r} for this basis (increase the basis sizes)")
        idx = np.arange(r, total)
        if modes is not None:
            numbers = list(np.atleast_1d(modes)) if not isinstance(modes, (str, bytes)) else [modes]
            if not numbers or any(isinstance(m, bool) or not isinstance(m, (int, np.integer)) for m in numbers):
                raise InputError("modes", modes, "a non-empty list of integer mode numbers")
            idx = np.asarray(numbers, dtype=int) - 1
            if np.any(idx < 0) or np.any(idx >= total):
                raise InputError("modes", list(modes), f"mode numbers within 1..{total}")
            idx = idx[idx >= r]  # rigid-body modes take no part in the response
        if zeta_in.size not in (1, total):
            raise InputError("damping", damping, f"one value or {total} values")
        zeta = np.broadcast_to(zeta_in, (total,))
        rows, units = self.output_rows()
        # the outputs (and the forces of every coupling) at every frequency are what is kept;
        # the work arrays below are bounded by a block of frequencies
        n_react = len(self.constraint_reactions.names) if self.constraint_reactions is not None else 0
        check_memory("frequencies", p.size, 16.0 * p.size * (len(rows) + 2 * len(self.system.couplings) + 2 + 2 * len(self.mats.supports) + n_react),
                     "the outputs at every frequency")  # fmt: skip
        R = np.array(list(rows.values())) if rows else np.zeros((0, self.disc.n))  # outputs × full coords
        # journal deflections (u, v) of every flexible or coefficient bearing: their dynamic loads
        supports = self.mats.supports
        n_out = R.shape[0]
        if supports:
            R = np.vstack([R, *(rws for _, _, _, rws in supports)])
        # rigid and pinned bearings: the virtual-work rows of their reactions (drivedyn.reactions)
        react, n_sup = self.constraint_reactions, R.shape[0]
        if react is not None:
            R = np.vstack([R, *react.matrices_at(speed)])
        if react is not None:
            m = len(react.names)
            work = react.load_work(sum(self.load_vector(e, react.disc) for e in exc), f)

        def kept(block: np.ndarray, ps: np.ndarray) -> np.ndarray:
            """The block's outputs, the reactions' three rows per component combined (force on the bearing)."""
            if react is None:
                return block
            oK, oM, oD = (block[n_sup + j * m : n_sup + (j + 1) * m] for j in range(3))
            return np.vstack([block[:n_sup], -(oK - ps**2 * oM + 1j * ps * oD - work[:, None])])

        out = np.empty((n_sup + (m if react is not None else 0), p.size), dtype=complex)
        if not self._first_order_at(speed):
            w2, Y = symmetric_modes(self.M, self.K, total - r)
            sel = idx - r
            phi = self.red.T @ Y[:, sel]  # mass-normalised
            w = np.sqrt(w2[sel])
            modal_force = phi.T @ f
            Rphi, z = R @ phi, zeta[idx][None, :]
            for s in range(0, p.size, 4096):  # frequency blocks: memory independent of their number
                ps = p[s : s + 4096, None]
                out[:, s : s + 4096] = kept(Rphi @ (modal_force[:, None] / (w[None, :] ** 2 - ps**2 + 2j * z * w[None, :] * ps).T), ps[:, 0])
        else:
            for s in range(0, p.size, 4096):  # frequency blocks, as above
                block = self._gyroscopic_response(R, f, p[s : s + 4096], speed, idx, zeta, complete=modes is None and count is None)
                out[:, s : s + 4096] = kept(block, p[s : s + 4096])
        outputs = {k: out[j] for j, k in enumerate(rows)}
        for j, (name, i, b, _) in enumerate(supports):
            # force on the bearing (K + i·p·C)·w, the coefficients at the journal's speed
            k, c = (np.asarray(a, dtype=float) for a in b.matrices_at(self.journal_rpm(i, speed)))
            kd, cd = k / self.scales.translational_stiffness, c / (self.scales.translational_stiffness * self.scales.time)
            w = out[n_out + 2 * j : n_out + 2 * j + 2]
            F = np.einsum("ab,bs->as", kd, w) + 1j * p[None, :] * np.einsum("ab,bs->as", cd, w)
            stem = "bearing_" + name.replace(".", "_")
            for plane, row in (("uncoupled", 0), ("coupled", 1)):
                outputs[f"{stem}_force_{plane}"] = F[row]
                units[f"{stem}_force_{plane}"] = "E1·Isy1/L1²"
        if react is not None:
            for name, unit, v in zip(react.names, react.units, out[n_sup:], strict=True):
                outputs[name] = v
                units[name] = unit
        for i, shaft in enumerate(self.system.shafts):  # thrust dampers: c·ȧ on top of the spring's k·a
            for side, b in (("left", shaft.left_bearing), ("right", shaft.right_bearing)):
                if b is not None and b.axial == "flexible" and b.axial_damping and self.disc.has_axial(i):
                    c = b.axial_damping / (self.scales.translational_stiffness * self.scales.time)
                    outputs[f"bearing_{shaft.name}_{side}_force_axial"] = outputs[f"bearing_{shaft.name}_{side}_force_axial"] + 1j * p * c * outputs[f"axial_deflection_{shaft.name}_{side}"]
        for c in self.system.couplings:
            suffix = coupling_categories(self.system, c)["delta"].removeprefix("mesh").removeprefix("belt_longitudinal")
            k = c.stiffness / self.scales.translational_stiffness
            if isinstance(c, GearMesh):
                # the spring carries the deflection less the transmission error: km·(δ − e), zero for
                # gears that turn freely to absorb e (a rigid-body rotation at p = 0)
                e = sum(x.amplitude(self.scales) for x in exc if isinstance(x, STE) and x.mesh == c.name)
                outputs["mesh_force" + suffix] = k * (outputs["mesh_deflection" + suffix] - e)
                units["mesh_force" + suffix] = "E1·Isy1/L1²"
            else:
                outputs["belt_tension" + suffix] = k * outputs["belt_stretch" + suffix]
                units["belt_tension" + suffix] = "E1·Isy1/L1²"
                # dimensional dynamic belt tension kb × stretch, for the excitation as given
                outputs["belt_tension_newton" + suffix] = outputs["belt_tension" + suffix] * self.scales.force
                units["belt_tension_newton" + suffix] = "N"
        return Response(p, outputs, units, float(zeta_in[0]), None if modes is None else [int(i) for i in modes],
                        hz_per_unit=float(self.scales.frequency_hz(1.0)), scales=self.scales, system=self.system.name,
                        speed_dimensionless=speed)  # fmt: skip

    def _gyroscopic_response(self, R, f, p, speed, idx, zeta, complete: bool) -> np.ndarray:
        """Modal superposition in first-order form with the left eigenvectors (flutter-safe).

        A stable pair ±iω is summed as a damped oscillator, [φc(ip + iω) + φ̄c̄(ip − iω)]/(ω² − p² +
        2iζωp), which is the §3.5 modal equation and reduces to the classical formula at Ω = 0;
        a mode with non-zero growth rate (flutter, divergence, bearing dampers) is summed without
        modal damping in first-order form, v c/(ip − λ), together with its complex conjugate.  The
        conjugate of an eigenvector of the real first-order matrix is the eigenvector of λ̄, so
        partners are formed by conjugation, never searched for (equal eigenvalues of u/v pairs
        would be ambiguous).  ``complete`` sums every eigenvalue (exact, the default response);
        otherwise only the modes ``idx``.
        """
        lam, V, P, keep = self._gyroscopic_system(speed)
        self._warn_accuracy(speed, lam[keep], self.red.rigid_count, stacklevel=4)
        m = self.dof
        fr = self.red.T.T @ f
        c = P @ fr  # participation of each eigenvector (state x = [q; q̇])
        c_bar = P.conj() @ fr  # … of its complex conjugate (M is real)
        phis = (R @ self.red.T) @ V[:m]
        r = self.red.rigid_count
        stable = np.abs(lam.real) <= 1e-8 * np.maximum(np.abs(lam), 1e-300)
        mode_of = {int(j): r + pos for pos, j in enumerate(keep)}
        out = np.zeros((R.shape[0], p.size), dtype=complex)

        def oscillator(j: int, z: float) -> None:
            w = lam[j].imag
            num = phis[:, j, None] * c[j] * (1j * p + 1j * w)[None, :] + phis[:, j, None].conj() * c_bar[j] * (1j * p - 1j * w)[None, :]
            out[...] += num / (w**2 - p**2 + 2j * z * w * p)[None, :]

        def first_order(j: int, with_conjugate: bool) -> None:
            out[...] += phis[:, j, None] * c[j] / (1j * p - lam[j])[None, :]
            if with_conjugate:
                out[...] += phis[:, j, None].conj() * c_bar[j] / (1j * p - lam[j].conj())[None, :]

        if complete:
            for j in range(lam.size):
                if stable[j]:
                    if lam[j].imag > 0:
                        oscillator(j, zeta[mode_of[j]] if j in mode_of else 0.0)
                else:
                    first_order(j, with_conjugate=False)  # every eigenvalue is its own term
            return out
        for k in idx:
            j = int(keep[k - r])
            if stable[j] and lam[j].imag > 0:
                oscillator(j, zeta[k])
            else:
                first_order(j, with_conjugate=lam[j].imag != 0)
        return out

    def direct_response(self, excitation, frequencies, speed: float = 0.0) -> dict[str, np.ndarray]:
        """Response by a direct solve of (K − Ω²Kc − p²M + ip(ΩG + C)) q = f, without modal damping (for checks)."""
        exc = _excitations(excitation)
        p = _as_floats("frequencies", frequencies, "a non-empty list of finite values >= 0")
        if p.ndim != 1 or p.size == 0 or not np.all(np.isfinite(p)):
            raise InputError("frequencies", frequencies, "a non-empty list of finite values >= 0")
        speed = _check_speed(speed)
        f = self.red.T.T @ sum(self.load_vector(e) for e in exc)
        rows, _ = self.output_rows()
        R = (np.array(list(rows.values())) if rows else np.zeros((0, self.disc.n))) @ self.red.T
        K, D = self.stiffness_at(speed), self.damping_at(speed)
        out = []
        for pk in p:
            q = np.linalg.solve(K - pk**2 * self.M + 1j * pk * D, f)
            out.append(R @ q)
        out = np.array(out).T
        return {k: out[j] for j, k in enumerate(rows)}

