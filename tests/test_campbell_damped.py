"""Campbell diagrams of damped drives whose matrices change with speed (bearings by coefficients,
internal shaft damping): the same roots as Drive.modes at every speed, and 1× critical speeds on
the damped branches refined to round-off."""

import dataclasses
import math

import numpy as np

from drivedyn import Bearing, Disk, Drive, DriveSystem, Shaft
from drivedyn.model import BearingCoefficients
from drivedyn.study.campbell import campbell


def rotor() -> Drive:
    brg = Bearing.by_coefficients(
        BearingCoefficients((0.0, 6000.0), (5e6, 8e6), (1e6, 2e6), (-1e6, -2e6), (4e6, 6e6), (2e3,), (0.0,), (0.0,), (2e3,))
    )
    sh = Shaft.circular("s", 1.0, 0.05, 211e9, 81.2e9, 7810.0, left_bearing=brg, right_bearing=brg).with_(internal_damping=2e-6)
    return Drive(DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.5, 0.0, 0.0, 20.0, 0.2, 0.1, 0.1, 0.15),), ()))


def test_campbell_of_a_drive_on_coefficient_bearings_matches_drive_modes():
    drive = rotor()
    rpm = np.linspace(0.0, 6000.0, 7)
    res = campbell(drive, rpm * math.pi / 30 * drive.scales.time, 6)
    for j, n in enumerate(rpm):
        lam = drive.modes(6, rpm=n).eigenvalues
        np.testing.assert_allclose(res.eigenvalues[j, :6], lam, rtol=0, atol=1e-12 * np.abs(lam).max())
    crit = [c for c in res.critical_speeds if c.kind == "1x"]
    assert crit
    for c in crit:  # the damped frequency of the mode equals the speed there
        lam = drive.modes(c.mode + 1, speed=c.speed_dimensionless).eigenvalues
        assert np.min(np.abs(np.abs(lam.imag) - c.speed_dimensionless)) <= 1e-9 * c.speed_dimensionless


def rotor_of(mass: float = 20.0) -> DriveSystem:
    system = rotor().system
    return system.with_(disks=(dataclasses.replace(system.disks[0], mass=mass),))


def test_sensitivities_of_a_drive_on_coefficient_bearings_match_finite_differences():
    """The disk mass (not a reference scale: the bearing tables' dimensionless values stay put)."""
    from drivedyn.study.batch import SystemSpec
    from drivedyn.study.sensitivity import frequency_sensitivities

    spec = SystemSpec(preset=None, builder=rotor_of, nominal_values=(("mass", 20.0),))
    s = frequency_sensitivities(spec, ("mass",), modes=[2, 3, 4, 5], speed=3.0)
    h = 1e-4
    lo, hi = (Drive(rotor_of(20.0 + d)).modes(5, speed=3.0).eigenvalues[1:] for d in (-h, h))
    fd = (hi - lo) / (2 * h)
    np.testing.assert_allclose(
        s.d_eigenvalue["mass"], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max()
    )  # modes 4, 5: a node at the disk
