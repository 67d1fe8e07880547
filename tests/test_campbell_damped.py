"""Campbell diagrams of damped drives whose matrices change with speed (bearings by coefficients,
internal shaft damping): the same roots as Drive.modes at every speed, and 1× critical speeds on
the damped branches refined to round-off."""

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
