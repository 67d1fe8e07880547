"""Reference scales and the dissertation's dimensionless groups (eqs. 2.1, 3.1, 4.1).

Lengths by L1, mass by ρs1·L1 (ρs1 = mass per length of shaft 1), inertias by ρs1·L1³, time by
sqrt(ρs1·L1⁴/(E1·Isy1)), translational springs by E1·Isy1/L1³, rotational springs by E1·Isy1/L1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .model import BeltSpan, DriveSystem, GearMesh

__all__ = ["Scales", "dimensionless_groups"]


@dataclass(frozen=True)
class Scales:
    length: float  # m
    mass_per_length: float  # kg/m
    bending_rigidity: float  # N m²

    @classmethod
    def of(cls, system: DriveSystem) -> Scales:
        if not isinstance(system, DriveSystem):
            from .errors import InputError

            raise InputError("system", type(system).__name__, "a drivedyn.DriveSystem")
        s = system.shafts[0]
        return cls(s.length, s.mass_per_length, s.bending_rigidity_coupled)

    @property
    def mass(self) -> float:
        return self.mass_per_length * self.length

    @property
    def inertia(self) -> float:
        return self.mass_per_length * self.length**3

    @property
    def time(self) -> float:
        return math.sqrt(self.mass_per_length * self.length**4 / self.bending_rigidity)

    @property
    def translational_stiffness(self) -> float:
        return self.bending_rigidity / self.length**3

    @property
    def rotational_stiffness(self) -> float:
        return self.bending_rigidity / self.length

    @property
    def force(self) -> float:
        return self.bending_rigidity / self.length**2

    def frequency_hz(self, omega_dimensionless):
        """Dimensionless circular frequency → Hz."""
        return omega_dimensionless / self.time / (2 * math.pi)

    def speed_dimensionless(self, rad_per_s):
        return rad_per_s * self.time

    def speed_rad_s(self, dimensionless):
        return dimensionless / self.time


def dimensionless_groups(system: DriveSystem) -> dict[str, float]:
    """K1…K8 for the first two shafts, and the disk and coupling groups, exactly as eq. 2.1."""
    sc = Scales.of(system)
    out: dict[str, float] = {}
    sh = system.shafts
    s1 = sh[0]
    out["K1"] = s1.torsional_rigidity / sc.bending_rigidity
    out["K3"] = s1.polar_inertia_per_length / (sc.mass_per_length * sc.length**2)
    out["K6"] = s1.bending_rigidity_uncoupled / sc.bending_rigidity
    if len(sh) > 1:
        s2 = sh[1]
        out["K2"] = s2.torsional_rigidity / sc.bending_rigidity
        out["K4"] = s2.polar_inertia_per_length / (sc.mass_per_length * sc.length**2)
        out["K5"] = s2.mass_per_length / sc.mass_per_length
        out["K7"] = s2.bending_rigidity_uncoupled / sc.bending_rigidity
        out["K8"] = s2.bending_rigidity_coupled / sc.bending_rigidity
        out["L2"] = s2.length / sc.length
    for i, s in enumerate(sh, start=1):
        for d in system.disks_on(s.name):
            out[f"m{i}"] = d.mass / sc.mass
            out[f"Im{i}"] = d.polar_inertia / sc.inertia
            out[f"Icy{i}"] = d.diametral_inertia_coupled / sc.inertia
            out[f"Icz{i}"] = d.diametral_inertia_uncoupled / sc.inertia
            out[f"R{i}"] = d.radius / sc.length
            out[f"h{i}"] = d.thickness / sc.length
            out[f"hc{i}"] = d.com_offset / sc.length
            out["a" if i == 1 else "b" if i == 2 else f"s{i}"] = d.position / sc.length
            break
    for c in system.couplings:
        if isinstance(c, GearMesh):
            out["km"] = c.stiffness / sc.translational_stiffness
            if c.tilt_stiffness:
                out["KT"] = c.tilt_stiffness / sc.rotational_stiffness
        elif isinstance(c, BeltSpan):
            out["kb"] = c.stiffness / sc.translational_stiffness
            out["KTz"] = c.twist_stiffness / sc.rotational_stiffness
            if c.center_distance:
                out["C"] = c.center_distance / sc.length
        break
    return out
